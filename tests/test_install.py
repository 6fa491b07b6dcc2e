"""A lean install (issue 20): core dependencies for models, loads and planning, the rest as
extras; SPDX licence metadata; a first-run setup that prints one line per step; a clean top
level; and, slow, a real non-editable install into a fresh virtual environment."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from helpers import ROOT, copy_sources

from fictload.extras import EXTRAS

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]
# What only an optional part needs, and what those parts pull in (meshcat: IPython, jedi,
# pyngrok): none of it in the core.
NOT_CORE = {"meshcat", "dask", "distributed", "ipython", "jedi", "pyngrok", "casadi",
            "mkdocs", "mkdocs-material", "mkdocstrings", "opensim", "playwright", "pytest"}
TOP_LEVEL = {".ci", ".gitignore", "LICENSE", "README.md", "benchmarks", "docs", "examples",
             "fictload", "mkdocs.yml", "pyproject.toml", "scripts", "tests", "urdf"}
"""Every entry the repository may track at its top level (mkdocs.yml: the docs site)."""


def requirement_name(text: str) -> str:
    for stop in "<>=[;! ":
        text = text.split(stop)[0]
    return text.strip().lower()


def test_core_dependencies_are_only_for_models_loads_and_planning():
    core = {requirement_name(r) for r in PROJECT["dependencies"]}
    assert {"pin", "proxsuite", "numpy", "scipy", "pyyaml"} <= core
    assert not core & NOT_CORE, core & NOT_CORE


def test_every_extra_is_declared_and_the_test_extra_holds_them_all():
    extras = PROJECT["optional-dependencies"]
    # 'mutation' (mutmut, scripts/mutation) is a developer's tool, deliberately outside 'test'.
    assert set(EXTRAS) | {"test", "mutation"} == set(extras)
    for extra, modules in EXTRAS.items():
        names = {requirement_name(r) for r in extras[extra]}
        # The import name of each module is what the extra installs (dask[distributed] too).
        wanted = {"mkdocs": "mkdocs-material"}
        assert {wanted.get(m, m) for m in modules} - {"distributed"} <= names, extra
    assert "dask[distributed]" in " ".join(extras["sweep"])
    mine = extras["test"][0]
    assert mine.startswith("fictload[") and \
        set(mine[len("fictload["):-1].split(",")) == set(EXTRAS)


def test_licence_metadata_is_the_spdx_form():
    assert PROJECT["license"] == "BSD-3-Clause"
    assert all((ROOT / f).is_file() for f in PROJECT["license-files"])
    assert "BSD 3-Clause" in (ROOT / "LICENSE").read_text()
    # setuptools >= 77 reads the SPDX string; older ones warn or fail.
    assert any(r.replace(" ", "").startswith("setuptools>=") and
               tuple(map(int, r.split(">=")[1].split(".")[:1])) >= (77,)
               for r in PYPROJECT["build-system"]["requires"])


def tracked_top_level() -> set[str]:
    if not (ROOT / ".git").exists() or shutil.which("git") is None:
        pytest.skip("not a git checkout")
    names = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True,
                           text=True, check=True).stdout.splitlines()
    return {name.split("/")[0] for name in names}


def test_the_top_level_tracks_only_the_expected_entries():
    stray = tracked_top_level() - TOP_LEVEL
    assert not stray, f"unexpected top-level files tracked: {sorted(stray)}"


def test_gitignore_keeps_stray_outputs_out():
    tracked_top_level()
    probes = ["contmaj_f3.log", "site/index.html", "dist/fictload-0.1.0.whl", "out/x.csv"]
    ignored = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", *probes],
                             capture_output=True, text=True, check=False).stdout.split()
    assert set(ignored) == set(probes)


# ---------------------------------------------------------------- scripts/_env.sh

FAKE_PYTHON = """#!/usr/bin/env bash
# A stand-in interpreter: `-m venv DIR` makes DIR/bin/python (this script); `-m pip ...`
# prints pip-like noise, and fails if FAKE_PIP_FAILS is set.
if [ "$1 $2" = "-m venv" ]; then mkdir -p "$3/bin" && cp "$0" "$3/bin/python"; exit 0; fi
for i in $(seq 40); do echo "WARNING: Location 'file:///x/$i' is ignored"; done
echo "        ********  Please use a simple string containing a SPDX expression  ********" >&2
[ -z "${FAKE_PIP_FAILS:-}" ] || { echo "ERROR: no matching distribution" >&2; exit 1; }
"""


def setup(tree: Path, extras: str, **env: str) -> subprocess.CompletedProcess:
    environment = {**os.environ, "PYTHON": str(tree / "fake-python"),
                   "FICTLOAD_EXTRAS": extras, **env}
    return subprocess.run(["bash", "-c", f'source "{tree}/scripts/_env.sh"'], cwd=tree,
                          env=environment, capture_output=True, text=True, check=False,
                          timeout=60)


@pytest.fixture()
def tree(tmp_path) -> Path:
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "_env.sh", tmp_path / "scripts")
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    fake = tmp_path / "fake-python"
    fake.write_text(FAKE_PYTHON)
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    return tmp_path


def test_first_run_setup_prints_one_line_per_step(tree):
    first = setup(tree, "")
    assert first.returncode == 0, first.stderr
    lines = first.stderr.splitlines()
    assert len(lines) == 3 and not first.stdout, first.stderr
    assert lines[0].startswith("setup: creating ") and lines[0].endswith("s)")
    assert lines[1].startswith("setup: updating pip ... done (")
    assert lines[2].startswith("setup: installing fictload and its dependencies")
    assert "WARNING: Location" in (tree / ".venv" / "install.log").read_text()
    again = setup(tree, "")
    assert again.returncode == 0 and again.stderr == ""  # installed: nothing to say
    tests = setup(tree, "test")  # more extras: install again, still one line a step
    assert tests.returncode == 0 and len(tests.stderr.splitlines()) == 2
    assert "fictload[test]" in tests.stderr
    assert setup(tree, "").stderr == ""  # the test install serves the demo


def test_a_failed_setup_step_shows_the_log_tail(tree):
    failed = setup(tree, "", FAKE_PIP_FAILS="1")
    assert failed.returncode == 1
    assert "FAILED; the last lines of" in failed.stderr
    assert "ERROR: no matching distribution" in failed.stderr


# ---------------------------------------------------------------- a real fresh install


def run(argv: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return subprocess.run([str(a) for a in argv], cwd=cwd, env=env, capture_output=True,
                          text=True, check=False, timeout=timeout)


@pytest.mark.slow
def test_a_fresh_venv_without_extras_plans_by_name_and_hints_at_the_view(tmp_path):
    """The issue's "done when": ``pip install <checkout>`` (no extras, not editable) into a
    fresh venv, used from another folder.

    Choice: a plain ``pip install`` from the package index, no ``--system-site-packages``
    and no ``.pth`` into this environment (either would make meshcat importable and hide a
    missing extra). The wheels come from pip's cache, which the suite's own install just
    filled, so on CI this downloads little or nothing and takes about a minute.
    """
    source = copy_sources(tmp_path / "checkout")
    venv = tmp_path / "venv"
    assert run([sys.executable, "-m", "venv", venv], tmp_path).returncode == 0
    python, fictload = venv / "bin" / "python", venv / "bin" / "fictload"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    # Today's pip, as a new user has it: older ones hide the build backend's warnings.
    assert run([python, "-m", "pip", "install", "--upgrade", "pip"], elsewhere).returncode == 0
    installed = run([python, "-m", "pip", "install", source], elsewhere)
    assert installed.returncode == 0, installed.stdout[-3000:] + installed.stderr[-3000:]
    noise = installed.stdout + installed.stderr
    assert "project.license" not in noise and "SPDX" not in noise, "setuptools' licence box"
    listed = run([python, "-m", "pip", "list", "--format=json"], elsewhere)
    packages = {p["name"].lower() for p in json.loads(listed.stdout)}
    assert "fictload" in packages and not packages & NOT_CORE, packages & NOT_CORE

    planned = run([fictload, "plan", "planar3r_pull_1N", "-o", "out"], elsewhere)
    assert planned.returncode == 0, planned.stderr
    assert planned.stdout.startswith("optimal:") and (elsewhere / "out" / "summary.json").is_file()
    snippet = ("import fictload\nresult = fictload.plan('planar3r_pull_1N_fict')\n"
               "print(result.status, result.cost)")
    api = run([python, "-c", snippet], elsewhere)
    assert api.returncode == 0 and api.stdout.startswith("optimal "), api.stderr

    hint = run([fictload, "view", "out"], elsewhere)
    assert hint.returncode == 2 and hint.stdout == ""
    assert hint.stderr.count("\n") == 1 and "pip install 'fictload[view]'" in hint.stderr

    with_view = run([python, "-m", "pip", "install", f"{source}[view]"], elsewhere)
    assert with_view.returncode == 0, with_view.stderr[-3000:]
    viewed = run([fictload, "view", "out"], elsewhere)
    assert viewed.returncode == 0, viewed.stderr
    page = (elsewhere / "out" / "view.html").read_text()
    assert "<html" in page.lower() and len(page) > 100_000  # meshcat's viewer is inlined
