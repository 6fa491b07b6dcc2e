"""Fuzzing the readers and the CLI: mutated DH tables, task files and URDFs either load or
raise a FictloadError (the CLI: exit 2 with one line) - never another exception.

The default suite draws a few dozen examples per test; ``-m slow`` runs the long version.
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import pytest
import yaml
from fuzz import damaged_bytes, dump, mutated_mapping, mutated_urdf
from helpers import ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fictload import FictloadError, load_models, load_table, load_task
from fictload.cli import main

MODEL = ROOT / "fictload" / "models" / "planar3r.yaml"
URDF = ROOT / "urdf" / "planar3r_fict_j3.urdf"
TASK = ROOT / "fictload" / "tasks" / "planar3r_pull_1N_fict.yaml"

TABLE = yaml.safe_load(MODEL.read_text())
TASK_DATA = {**yaml.safe_load(TASK.read_text()), "model": str(MODEL)}
URDF_TEXT = URDF.read_text().split("?>", 1)[1]  # without the XML declaration

FAST = settings(max_examples=25, deadline=None, derandomize=True,
                suppress_health_check=list(HealthCheck))
LONG = settings(max_examples=100, deadline=None, derandomize=True,
                suppress_health_check=list(HealthCheck))


def _write(folder: str, name: str, data: bytes | str) -> Path:
    path = Path(folder) / name
    if isinstance(data, str):
        path.write_text(data, encoding="utf-8")
    else:
        path.write_bytes(data)
    return path


def _clean(call) -> None:
    """``call()`` succeeds or raises a FictloadError whose message is one line."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            call()
        except FictloadError as exc:
            assert str(exc).strip() and "Traceback" not in str(exc)


def _cli(argv: list[str], capsys, allowed: tuple[int, ...] = (0, 2)) -> None:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err
    assert code in allowed, err
    if code == 2:
        errors = [line for line in err.splitlines() if line.startswith("fictload: error:")]
        assert len(errors) == 1, err


def _plan_checks(path: Path) -> None:
    """What plan() validates before it solves (task file, model, names, transcription)."""
    from fictload.planning.planner import check_task, effort_limits
    from fictload.planning.task import task_models
    from fictload.planning.transcription import Transcription

    task = load_task(path)
    robot, _ = task_models(task)
    check_task(task, robot)
    Transcription(task, robot, effort_limits(task, robot))


# ------------------------------------------------------------------ DH tables


def check_table(data: bytes | str, suffix: str, capsys) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = _write(folder, f"t.{suffix}", data)
        _clean(lambda: load_table(path))
        _clean(lambda: load_models(path, ()))
        _cli(["show", str(path)], capsys)
        _cli(["dh2urdf", str(path), "-f", "j3", "-o", str(Path(folder) / "o.urdf")], capsys)


@FAST
@given(data=mutated_mapping(TABLE), fmt=st.sampled_from(("yaml", "json")))
def test_mutated_dh_tables(data, fmt, capsys):
    check_table(dump(data, fmt), fmt, capsys)


@FAST
@given(data=damaged_bytes(MODEL.read_text()))
def test_damaged_dh_table_files(data, capsys):
    check_table(data, "yaml", capsys)


# ------------------------------------------------------------------ tasks


def check_task(data: bytes | str, capsys) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = _write(folder, "task.yaml", data)
        _clean(lambda: _plan_checks(path))
        # 1 is a verdict, not a crash: absurd but finite loads (1e308 N) overflow the
        # checks, which then fail.
        _cli(["verify", str(path), "--samples", "3"], capsys, allowed=(0, 1, 2))


@FAST
@given(data=mutated_mapping(TASK_DATA))
def test_mutated_tasks(data, capsys):
    check_task(dump(data, "yaml"), capsys)


@FAST
@given(data=damaged_bytes(dump(TASK_DATA, "yaml")))
def test_damaged_task_files(data, capsys):
    check_task(data, capsys)


# ------------------------------------------------------------------ URDFs


def check_urdf(data: bytes | str, capsys) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = _write(folder, "robot.urdf", data)
        _clean(lambda: load_models(path, ()))
        _cli(["add-fictitious", str(path), "-f", "j2", "-o", str(Path(folder) / "o.urdf")],
             capsys)
        _cli(["show", str(path)], capsys)


@FAST
@given(text=mutated_urdf(URDF_TEXT))
def test_mutated_urdfs(text, capsys):
    check_urdf(text, capsys)


@FAST
@given(data=damaged_bytes(URDF_TEXT))
def test_damaged_urdf_files(data, capsys):
    check_urdf(data, capsys)


# ------------------------------------------------------------------ the long run


@pytest.mark.slow
@LONG
@given(kind=st.sampled_from(("table", "task", "urdf")), data=st.data())
def test_fuzz_long(kind, data, capsys):
    if kind == "table":
        check_table(dump(data.draw(mutated_mapping(TABLE, 6)), "yaml"), "yaml", capsys)
    elif kind == "task":
        check_task(dump(data.draw(mutated_mapping(TASK_DATA, 6)), "yaml"), capsys)
    else:
        check_urdf(data.draw(mutated_urdf(URDF_TEXT, 6)), capsys)


# ------------------------------------------------------------------ command-line values


SPEC_TEXT = st.one_of(
    st.text(max_size=24),
    st.from_regex(r"j[0-9x]{0,2}(:[fmxyz, ]{0,12}(:[a-z]{0,7})?)?", fullmatch=True))


@FAST
@given(spec=SPEC_TEXT)
def test_fictitious_specs(spec, capsys):
    from fictload import parse_request

    _clean(lambda: parse_request(spec))
    _cli(["extend", str(MODEL), "-f", spec], capsys)


@FAST
@given(text=st.one_of(st.text(max_size=30), st.from_regex(
    r"[a-z_.\[\]0-9]{1,16}=[-0-9.,:\[\]{} a-z]{0,20}", fullmatch=True)))
def test_sweep_set_grammar(text):
    from fictload.sweep import expand_cases

    _clean(lambda: expand_cases(TASK_DATA, [text]))
