# The documentation site: `mkdocs build --strict` (CI) or `mkdocs serve` (pip install -e '.[docs]').
site_name: fictload
site_description: Joint constraint loads of DH serial chains via fictitious joints, inside optimal motion planning
docs_dir: docs
site_dir: site
# Plain file names, so the built site also reads from the disk (file://) without a server.
use_directory_urls: false
strict: true
# Python hooks, not pages.
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/sphinx_roles.py
  - docs/hooks/api_reference.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  # No web fonts: the site reads offline and from any static host without outside requests.
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.details
  # The committed benchmark records (benchmarks/*.md) and examples/ are included, not copied.
  - pymdownx.snippets:
      base_path: [!relative $config_dir]   # the top level, wherever mkdocs runs from
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
nav:
  - Home: index.md
  - Getting started:
      - Concepts: concepts.md
      - Conventions: conventions.md
      - Command line: cli.md
      - Python API: api.md
      - Examples: examples.md
  - Guide:
      - File formats: formats.md
      - Fictitious-joint extension: fictitious.md
      - DH → URDF: urdf.md
      - Dynamics and verification: dynamics.md
      - Recorded motions: recorded.md
      - Planning and verdicts: planning.md
      - Verdicts and their evidence: planning-verdicts.md
      - Names and files: names-and-files.md
      - Parameter sweeps: sweeps.md
      - Solvers: solvers.md
      - 3-D view: view.md
      - OpenSim bridge: opensim.md
      - Bundled models: models.md
      - The human model: human.md
      - Reproducing the paper: paper.md
  - Benchmarks:
      - Overview: benchmarks/index.md
      - The generated set (zoo): benchmarks-zoo.md
      - "Record: zoo": benchmarks/zoo.md
      - "Record: zoo before": benchmarks/zoo-before.md
      - "Record: planner": benchmarks/planner.md
      - "Record: dynamics": benchmarks/dynamics.md
      - "Record: solver tuning": benchmarks/solver-tuning.md
      - "Record: sweep": benchmarks/sweep.md
      - "Record: coverage": benchmarks/coverage.md
      - "Record: mutation": benchmarks/mutation.md
  - API reference:
      - Overview: reference/index.md
      - Robot models: reference/robot.md
      - Mechanics: reference/mechanics.md
      - Planning: reference/planning.md
      - Solvers: reference/solvers.md
      - View and sweeps: reference/applications.md
      - Errors: reference/errors.md
  - Development:
      - Development: development.md
      - Testing: testing.md
  - Changelog: changelog.md
