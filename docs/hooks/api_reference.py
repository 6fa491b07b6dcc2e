"""MkDocs hook: the API reference pages list what ``fictload/__init__.py`` exports.

A reference page holds ``<!-- api-reference: PREFIX ... -->``; the hook replaces it with one
mkdocstrings block per module of ``fictload._MODULES`` whose name starts with one of the
prefixes, listing the names that module exports. ``<!-- api-reference-index -->`` becomes the
table of every page, module and name. ``_MODULES`` is read from the source (``ast``), not
imported, so the pages follow the public API with nothing to keep in step by hand:
a name exported later appears on its module's page, and a module no page claims fails the
test ``tests/test_docs.py::test_api_reference_covers_the_public_api``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

CLAIM = re.compile(r"^<!--\s*api-reference:\s*(.*?)\s*-->$", re.M)
INDEX = "<!-- api-reference-index -->"


def public_modules(root: Path) -> dict[str, tuple[str, ...]]:
    """``fictload._MODULES``: submodule (relative to ``fictload``) -> the names it exports."""
    tree = ast.parse((root / "fictload" / "__init__.py").read_text(encoding="utf-8"))
    for node in tree.body:
        target = node.target if isinstance(node, ast.AnnAssign) else (
            node.targets[0] if isinstance(node, ast.Assign) else None)
        if getattr(target, "id", "") == "_MODULES":
            return ast.literal_eval(node.value)
    raise ValueError("fictload/__init__.py has no _MODULES")


def claims(reference: Path) -> dict[str, list[str]]:
    """Each reference page (its file name) -> the module prefixes it claims."""
    out = {}
    for page in sorted(reference.glob("*.md")):
        match = CLAIM.search(page.read_text(encoding="utf-8"))
        if match:
            out[page.name] = match.group(1).split()
    return out


def claimed(module: str, prefixes: list[str]) -> bool:
    return any(module == p or module.startswith(p.rstrip(".") + ".") for p in prefixes)


def blocks(modules: dict[str, tuple[str, ...]], prefixes: list[str]) -> str:
    out = []
    for module, names in modules.items():
        if claimed(module, prefixes):
            out += [f"::: fictload.{module}", "    options:", "      members:"]
            out += [f"        - {name}" for name in names] + [""]
    return "\n".join(out)


def index(modules: dict[str, tuple[str, ...]], pages: dict[str, list[str]],
          titles: dict[str, str]) -> str:
    rows = ["| page | module | names |", "|---|---|---|"]
    for page, prefixes in pages.items():
        first = True
        for module, names in modules.items():
            if claimed(module, prefixes):
                links = ", ".join(f"[`{n}`][fictload.{module}.{n}]" for n in names)
                title = f"[{titles.get(page, page)}]({page})" if first else ""
                rows.append(f"| {title} | `fictload.{module}` | {links} |")
                first = False
    return "\n".join(rows)


def _nav_files(nav) -> list[str]:
    """The page files of a MkDocs nav, in order."""
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, dict):
        return [f for value in nav.values() for f in _nav_files(value)]
    if isinstance(nav, list):
        return [f for item in nav for f in _nav_files(item)]
    return []


def on_page_markdown(markdown: str, page, config, **kwargs) -> str:
    if "api-reference" not in markdown:
        return markdown
    root = Path(config["config_file_path"]).parent
    modules = public_modules(root)
    reference = Path(config["docs_dir"]) / "reference"
    if INDEX in markdown:
        found = claims(reference)
        order = [f.rsplit("/", 1)[-1] for f in _nav_files(config["nav"])
                 if f.startswith("reference/")]
        pages = {name: found[name] for name in sorted(found, key=lambda n: (
            order.index(n) if n in order else len(order), n))}
        titles = {}
        for name in pages:
            heading = re.search(r"^# (.+)$", (reference / name).read_text(encoding="utf-8"), re.M)
            titles[name] = heading.group(1) if heading else name
        markdown = markdown.replace(INDEX, index(modules, pages, titles))
    return CLAIM.sub(lambda m: blocks(modules, m.group(1).split()), markdown)
