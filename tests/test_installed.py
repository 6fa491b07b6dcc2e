"""Installed use: bundled models and tasks by name from any folder, example-robot-data
paths, and a real ``pip install`` into a fresh virtual environment."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from helpers import copy_sources

from fictload.cli import main


def fictload(python: str | None, *argv: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run the CLI in ``cwd``: in a subprocess of ``python``, or in this process (None)."""
    if python is None:
        here = Path.cwd()
        os.chdir(cwd)
        try:
            with contextlib.redirect_stdout(io.StringIO()) as out, \
                    contextlib.redirect_stderr(io.StringIO()) as err:
                code = main(list(argv))
        finally:
            os.chdir(here)
        return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([python, "-m", "fictload.cli", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, check=False, timeout=300)


def check_names_work(python: str | None, cwd: Path) -> None:
    shown = fictload(python, "show", "planar3r", cwd=cwd)
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout.startswith("planar3r (standard DH, 3 rows)")
    models = fictload(python, "models", cwd=cwd)
    assert models.returncode == 0 and "human21" in models.stdout
    robots = models.stdout.split("example-robot-data:<path under ")[1].split(">")[0]
    assert (Path(robots) / "human_description").is_dir()
    tasks = fictload(python, "tasks", cwd=cwd)
    assert tasks.returncode == 0 and "planar3r_pull_1N_fict " in tasks.stdout
    verified = fictload(python, "verify", "planar3r_pull_1N_fict", "--samples", "3", cwd=cwd)
    assert verified.returncode == 0, verified.stdout + verified.stderr
    assert "all checks passed (3 samples)" in verified.stdout
    urdf = fictload(python, "show", "example-robot-data:double_pendulum_description/urdf/"
                    "double_pendulum.urdf", cwd=cwd)
    assert urdf.returncode == 0, urdf.stderr
    assert "2 joints, 0 fictitious" in urdf.stdout


def test_names_work_from_another_folder(tmp_path):
    check_names_work(None, tmp_path)


def test_example_robot_data_where_a_urdf_is_expected(tmp_path):
    source = "example-robot-data:double_pendulum_description/urdf/double_pendulum.urdf"
    out = tmp_path / "ext.urdf"
    added = fictload(None, "add-fictitious", source, "-f", "joint2", "-o", str(out),
                     cwd=tmp_path)
    assert added.returncode == 0, added.stderr
    verified = fictload(None, "verify", source, "-f", "joint2:fx", "--samples", "3",
                        cwd=tmp_path)
    assert verified.returncode == 0, verified.stdout + verified.stderr
    missing = fictload(None, "show", "example-robot-data:double_pendulum.urdf", cwd=tmp_path)
    assert missing.returncode == 2 and "robots folder" in missing.stderr
    assert ("did you mean 'example-robot-data:double_pendulum_description/urdf/double_pendulum"
            in missing.stderr)


@pytest.mark.slow
def test_pip_install_into_a_fresh_venv(tmp_path):
    """``pip install .`` of a copy of the sources (as a fresh checkout), run elsewhere."""
    source = copy_sources(tmp_path / "src")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    # fictload itself is built and installed from the copy; then the dependencies come from
    # this environment (no downloads of pin etc.). In that order: with the .pth first, the
    # build would see this environment's setuptools instead of its isolated one.
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--no-deps", str(source)],
                   check=True, timeout=600)
    purelib = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()"
                              "['purelib'])"], capture_output=True, text=True,
                             check=True).stdout.strip()
    ours = sysconfig.get_paths()["purelib"]
    Path(purelib, "deps.pth").write_text(f"import site; site.addsitedir({ours!r})\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([python, "-c", "import fictload; print(fictload.__file__)"],
                           cwd=elsewhere, capture_output=True, text=True, check=True)
    assert where.stdout.startswith(str(venv)), where.stdout
    check_names_work(python, elsewhere)
    console = subprocess.run([str(venv / "bin" / "fictload"), "tasks"], cwd=elsewhere,
                             capture_output=True, text=True, check=False)
    assert console.returncode == 0 and "human_lever_pull" in console.stdout
