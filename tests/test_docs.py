"""Every command and snippet of README.md and docs/ runs, or says why it does not.

The convention (also on docs/development.md):

* A fenced block in ``python`` is run as a script; in ``bash`` (``sh``, ``shell``) as a bash
  script with ``set -e``; in ``console``, the lines that start with ``$ `` are the commands (a
  trailing backslash continues one) and the other lines are output, shown but not compared.
  Blocks in any other language (``yaml``, ``text``, ``xml``, none) are file formats, synopses
  or output: they are not commands and are not run.
* HTML comments on the lines right before the opening fence change that:
  ``<!-- not run: REASON -->`` skips the block (a reason is required);
  ``<!-- exit: N -->`` expects exit status N from a console block's last command (0 otherwise);
  ``<!-- slow -->`` runs it only with ``-m slow`` (CI runs both);
  ``<!-- output -->`` also compares a console block's output: each shown line, ``...`` standing
  for any text, must appear in what the commands print, in order;
  ``<!-- needs: FEATURE -->`` skips it with the reason while FEATURE (a key of ``NEEDS``) is
  not there yet, and runs it as soon as it is.
* Blocks run in a fresh folder that links or copies the checkout's top-level folders
  (``fictload/``, ``examples/``, ``scripts/``, ...), so paths written from the checkout's top
  level resolve and outputs land in the temporary folder; ``.venv/bin`` comes first on PATH,
  so ``fictload`` is the CLI.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers import ROOT

DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
RUN = {"python": "python", "bash": "bash", "sh": "bash", "shell": "bash", "console": "console"}
# Read from the checkout through links; copied, so that a script that finds the top level from
# its own path (scripts/*.py write benchmarks/, urdf/, ...) writes into the temporary folder.
LINKED = ("fictload", "docs")
COPIED = ("examples", "scripts", "urdf", "benchmarks")
# A feature a block needs that may not be there yet, and the probe that says it is.
NEEDS = {
    "names": "import fictload; fictload.load_task('planar3r_pull_1N_fict')",
}
COMMENT = re.compile(r"^<!--\s*(not run|exit|slow|needs|output)\s*(?::\s*(.*?))?\s*-->$")
FENCE = re.compile(r"^(\s*)```+\s*([\w+-]*)")


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page.

    Attributes:
        page: The Markdown file.
        line: Line of its opening fence (1-based).
        language: The fence's language (lower case, "" for none).
        code: The block's text, without the fences, dedented to the fence.
        marks: The HTML comments right before the fence, ``{kind: value}``.
    """

    page: Path
    line: int
    language: str
    code: str
    marks: dict

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a Markdown page."""
    lines = page.read_text(encoding="utf-8").splitlines()
    found, i = [], 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        indent, language, start = match.group(1), match.group(2).lower(), i
        body = []
        i += 1
        while i < len(lines) and not lines[i].strip().startswith("```"):
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
            i += 1
        marks, j = {}, start - 1
        while j >= 0 and COMMENT.match(lines[j].strip()):
            kind, value = COMMENT.match(lines[j].strip()).groups()
            marks[kind] = value or ""
            j -= 1
        found.append(Block(page, start + 1, language, "\n".join(body) + "\n", marks))
        i += 1
    return found


ALL = [b for page in PAGES for b in blocks(page)]
RUNNABLE = [b for b in ALL if b.language in RUN]


def console_commands(code: str) -> list[str]:
    """The ``$ `` lines of a console block, continuation lines joined."""
    commands, current = [], None
    for line in code.splitlines():
        if current is not None:
            current += "\n" + line
        elif line.startswith("$ "):
            current = line[2:]
        else:
            continue
        if not current.rstrip().endswith("\\"):
            commands.append(current)
            current = None
    return commands


def shown_output(code: str) -> list[str]:
    """The output lines of a console block (those that are not commands or continuations)."""
    shown, continued = [], False
    for line in code.splitlines():
        if line.startswith("$ ") or continued:
            continued = line.rstrip().endswith("\\")
            continue
        if line.strip():
            shown.append(line.rstrip())
    return shown


def assert_output_shown(block: Block, printed: str) -> None:
    lines = printed.splitlines()
    at = 0
    for want in shown_output(block.code):
        pattern = re.compile(".*".join(re.escape(part) for part in want.split("...")))
        while at < len(lines) and not pattern.fullmatch(lines[at].rstrip()):
            at += 1
        assert at < len(lines), f"{block.name}: the docs show {want!r}, not printed:\n{printed}"
        at += 1


def script_of(block: Block) -> tuple[list[str], str]:
    """The interpreter and the text to run for a block."""
    kind = RUN[block.language]
    if kind == "python":
        return [sys.executable, "-"], block.code
    if kind == "bash":
        return ["bash", "-e", "-o", "pipefail", "-s"], block.code
    commands = console_commands(block.code)
    assert commands, f"{block.name}: a console block without any '$ ' command"
    return ["bash", "-e", "-o", "pipefail", "-s"], "\n".join(commands) + "\n"


def workdir(tmp_path: Path) -> Path:
    for name in LINKED:
        (tmp_path / name).symlink_to(ROOT / name, target_is_directory=True)
    for name in COPIED:
        shutil.copytree(ROOT / name, tmp_path / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def _param(block: Block):
    marks = [pytest.mark.slow] if "slow" in block.marks else []
    return pytest.param(block, id=block.name, marks=marks)


def test_blocks_found() -> None:
    # The parser sees the README's blocks: a parser that found nothing would pass every page.
    readme = [b for b in ALL if b.page.name == "README.md"]
    assert len(readme) >= 5 and {"python", "bash"} <= {b.language for b in readme}


def test_not_run_says_why() -> None:
    for block in ALL:
        if "not run" in block.marks:
            assert block.marks["not run"], f"{block.name}: 'not run' needs a reason"
            assert block.language in RUN, f"{block.name}: a {block.language or 'plain'} block " \
                                          "is never run; drop the comment"
        if "needs" in block.marks:
            assert block.marks["needs"] in NEEDS, f"{block.name}: unknown need"


def test_marks_sit_on_a_fence() -> None:
    # A mark after its block, or away from any block, would silently run what it meant to stop.
    for page in PAGES:
        lines = page.read_text(encoding="utf-8").splitlines()
        for i, line in enumerate(lines):
            if COMMENT.match(line.strip()):
                j = i + 1
                while j < len(lines) and COMMENT.match(lines[j].strip()):
                    j += 1
                assert j < len(lines) and FENCE.match(lines[j]), \
                    f"{page.relative_to(ROOT)}:{i + 1}: a mark must be right before a fence"


@pytest.mark.parametrize("block", [_param(b) for b in RUNNABLE])
def test_block_runs(block: Block, tmp_path: Path) -> None:
    if "not run" in block.marks:
        pytest.skip(f"not run: {block.marks['not run']}")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
           "MPLBACKEND": "Agg"}
    need = block.marks.get("needs")
    if need and subprocess.run([sys.executable, "-c", NEEDS[need]], env=env, cwd=tmp_path,
                               capture_output=True).returncode != 0:
        pytest.skip(f"needs {need}: not in this checkout yet")
    command, text = script_of(block)
    proc = subprocess.run(command, input=text, text=True, capture_output=True, env=env,
                          cwd=workdir(tmp_path), timeout=600)
    expected = int(block.marks.get("exit") or 0)
    assert proc.returncode == expected, (
        f"{block.name} exited {proc.returncode} (expected {expected})\n--- stdout\n"
        f"{proc.stdout[-3000:]}\n--- stderr\n{proc.stderr[-3000:]}")
    if "output" in block.marks:
        assert block.language == "console", f"{block.name}: only console blocks show output"
        assert_output_shown(block, proc.stdout + proc.stderr)


def test_readme_is_a_landing_page() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    # Every relative link and image of the README points at a file of the checkout.
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if "://" not in target:
            assert (ROOT / target).exists(), f"README.md links to a missing {target}"


def test_api_reference_covers_the_public_api() -> None:
    """Every module that ``fictload/__init__.py`` exports from is on a page of docs/reference/
    (the hook lists each module's exported names there), and ``__all__`` is those names."""
    spec = importlib.util.spec_from_file_location("api_reference",
                                                  DOCS / "hooks" / "api_reference.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    modules = hook.public_modules(ROOT)
    pages = hook.claims(DOCS / "reference")
    unclaimed = [m for m in modules if not any(hook.claimed(m, p) for p in pages.values())]
    assert not unclaimed, f"modules on no page of docs/reference/ (add to a page's " \
                          f"'<!-- api-reference: ... -->'): {unclaimed}"
    tree = ast.parse((ROOT / "fictload" / "__init__.py").read_text(encoding="utf-8"))
    exports = next(ast.literal_eval(node.value) for node in tree.body
                   if isinstance(node, ast.Assign)
                   and getattr(node.targets[0], "id", "") == "__all__")
    listed = {name for names in modules.values() for name in names}
    assert set(exports) - {"__version__"} == listed
