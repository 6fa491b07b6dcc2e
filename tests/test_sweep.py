"""Parameter sweeps: --set parsing, case expansion, validation, local and Dask runs.

The sweeps use a tiny version of the paper's 3R pull (9 samples, 7 control points,
SLSQP, path tolerance 1 cm) so that each plan takes about a second.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pytest
import yaml
from helpers import TASKS, png_ink
from PIL import Image

from fictload import SweepError, TaskError
from fictload.cli import add_sweep_parser, cmd_sweep
from fictload.sweep import (
    MARKER,
    SweepParameter,
    case_folder,
    expand_cases,
    parse_path,
    parse_set,
    parse_values,
    plot_sweep,
    run_case,
    run_sweep,
    set_path,
    sweep_figure,
    validate_cases,
)

FORCES = "loads[0].force[0]=-1,-1000,-10000"


def tiny_task() -> dict[str, Any]:
    """The bundled 3R pull, shrunk to ~1 s per plan, with fictitious joints at j2."""
    src = TASKS / "planar3r_pull_1N.yaml"
    data = yaml.safe_load(src.read_text())
    data["model"] = str((src.parent / data["model"]).resolve())
    data["samples"] = 9
    data["spline"] = {"degree": 3, "control_points": 7}
    data["solver"] = {"name": "slsqp", "max_iter": 60}
    data["path"]["tolerance"] = 0.01
    data["fictitious"] = [{"at": "j2"}]
    return data


@pytest.fixture(scope="module")
def task_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("task") / "task.yaml"
    path.write_text(yaml.safe_dump(tiny_task()))
    return path


def sweep_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="fictload")
    add_sweep_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["sweep", *argv])


def read_summary(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def pool_sweep(task_file: Path, tmp_path_factory: pytest.TempPathFactory
               ) -> tuple[int, Path]:
    """-1, -1000, -10000 N on a local cluster of 2 worker processes through cmd_sweep."""
    out = tmp_path_factory.mktemp("pool") / "out"
    code = cmd_sweep(sweep_args([str(task_file), "--set", FORCES, "-o", str(out),
                                 "--workers", "2", "--no-plots", "--quiet"]))
    return code, out


# ------------------------------------------------------------------ parsing


def test_parse_values_lists_ranges_and_types() -> None:
    assert parse_values("-1,-1000, -5000") == (-1, -1000, -5000)
    assert parse_values("0.5,1e3,abc,true,null") == (0.5, 1000.0, "abc", True, None)
    assert parse_values("1:2:3") == (1.0, 1.5, 2.0)
    assert parse_values("9:21:4") == (9, 13, 17, 21)
    assert all(isinstance(v, int) for v in parse_values("9:21:4"))
    assert parse_values("0:1:2,5") == (0.0, 1.0, 5)
    assert parse_values("[-1,0,0],[-2,0,0]") == ([-1, 0, 0], [-2, 0, 0])
    assert parse_values("{j1: 100}") == ({"j1": 100},)
    with pytest.raises(TaskError, match="empty value"):
        parse_values("1,,2")
    with pytest.raises(TaskError, match="count must be an integer"):
        parse_values("0:1:2.5")


def test_parse_path_nested_and_bad() -> None:
    assert parse_path("loads[0].force[0]") == ("loads", 0, "force", 0)
    assert parse_path("torque_limits.j1") == ("torque_limits", "j1")
    assert parse_path("duration") == ("duration",)
    for bad in ("", "loads[x]", "a..b", ".a", "a[0", "loads[-1]"):
        with pytest.raises(TaskError, match="bad path"):
            parse_path(bad)
    with pytest.raises(TaskError, match="expected PATH=VALUES"):
        parse_set("duration")
    param = parse_set("loads[0].force[0]=1:3:3")
    assert param == SweepParameter("loads[0].force[0]", ("loads", 0, "force", 0),
                                   (1.0, 2.0, 3.0))
    assert param.numeric and not parse_set("cost=energy,metabolic").numeric


def test_set_path_copies_creates_and_rejects() -> None:
    data = tiny_task()
    out = set_path(data, parse_set("loads[0].force[0]=-5"), -5)
    assert out["loads"][0]["force"] == [-5, 0, 0]
    assert data["loads"][0]["force"] == [-1, 0, 0]  # the original is untouched
    assert set_path(data, parse_set("solver.max_iter=5"), 5)["solver"]["max_iter"] == 5
    assert set_path({"duration": 1}, parse_set("a.b=1"), 1)["a"] == {"b": 1}
    cases = {"loads[3].force[0]=1": "has 1 items, no index 3",
             "duration.x=1": "duration is 2.0, not a mapping",
             "torque_limits.j1=10": "torque_limits is 'model', not a mapping",
             "loads.force=1": "loads is .*, not a mapping",
             "cost[0]=1": "cost is 'energy', not a list",
             "lock[0]=j1": "lock is missing, cannot index it"}
    for text, message in cases.items():
        with pytest.raises(TaskError, match=message):
            set_path(data, parse_set(text), 1)


def test_expand_product_and_zip() -> None:
    data = tiny_task()
    cases = expand_cases(data, ["duration=1,2", "loads[0].force[0]=-1,-2,-3"])
    assert len(cases) == 6
    assert [v for v, _ in cases][:4] == [
        {"duration": 1, "loads[0].force[0]": -1}, {"duration": 1, "loads[0].force[0]": -2},
        {"duration": 1, "loads[0].force[0]": -3}, {"duration": 2, "loads[0].force[0]": -1}]
    _, mapping = cases[5]
    assert mapping["duration"] == 2 and mapping["loads"][0]["force"] == [-3, 0, 0]
    zipped = expand_cases(data, ["duration=1,2", "samples=9,11"], combine="zip")
    assert [v for v, _ in zipped] == [{"duration": 1, "samples": 9},
                                      {"duration": 2, "samples": 11}]
    with pytest.raises(TaskError, match="same number of values"):
        expand_cases(data, ["duration=1,2", "samples=9"], combine="zip")
    with pytest.raises(TaskError, match="given twice"):
        expand_cases(data, ["duration=1", "duration=2"])
    with pytest.raises(TaskError, match="at least one"):
        expand_cases(data, [])
    assert case_folder(7, 10) == "case_007" and case_folder(7, 12345) == "case_00007"


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(("sets", "message"), [
    (["duration=2,-1"], r"case 1 \(duration=-1\): .*field 'duration': expected a positive"),
    (["loads[0].force[0]=-1,big"], r"case 1 .*field 'loads\[0\]\.force'"),
    (["durration=1"], r"case 0 .*field 'durration': unknown key \(did you mean 'duration'"),
    (["torque_limits=model,{j9: 10}"], r"case 1 .*torque_limits.*j9"),
    (["loads[0].link=j3_link,j3_lnk"], r"case 1 .*loads\[0\]\.link.*j3_lnk"),
    (["loads[2].force[0]=1"], r"--set loads\[2\]\.force\[0\]: loads has 1 items"),
])
def test_bad_input_names_case_and_field(task_file: Path, tmp_path: Path, sets: list[str],
                                        message: str) -> None:
    out = tmp_path / "out"
    argv = [str(task_file), "-o", str(out), "--quiet"]
    for s in sets:
        argv += ["--set", s]
    with pytest.raises(TaskError, match=message) as info:
        cmd_sweep(sweep_args(argv))
    assert "\n" not in str(info.value)
    assert not out.exists()  # validated before anything is written or run


def test_relative_model_path_stays_relative_to_task(tmp_path: Path) -> None:
    task = TASKS / "planar3r_pull_1N.yaml"  # model: ../models/planar3r.yaml
    cases = expand_cases(yaml.safe_load(task.read_text()), ["duration=1"])
    validate_cases(cases, task.parent, str(task))
    with pytest.raises(TaskError, match=r"case 0 .*file not found"):
        validate_cases(cases, tmp_path, str(task))


def test_run_case_reports_exceptions_and_returns_files(tmp_path: Path) -> None:
    """A case that raises on the worker (here: a model file that is not a DH table)
    comes back as an ``error`` row with its traceback as the one file; nothing is
    written outside the worker's temporary folder."""
    data = tiny_task()
    before = sorted(tmp_path.iterdir())
    row = run_case(4, data, ("arm.yaml", b"joints: [oops"), {"plots": False})
    assert row["case"] == 4 and row["status"] == "error"
    assert row["error"].startswith(("TableError", "FileError", "TaskError")), row["error"]
    assert "arm.yaml" in row["error"]
    assert list(row["files"]) == ["error.txt"]
    trace = row["files"]["error.txt"].decode()
    assert trace.startswith("Traceback") and "fictload" in trace
    assert sorted(tmp_path.iterdir()) == before
    # a worker of another fictload version refuses the case
    row = run_case(5, data, None, {"plots": False, "version": "0.0.0-other"})
    assert row["status"] == "error" and "the client 0.0.0-other" in row["error"]


def test_run_case_outputs_travel_as_bytes() -> None:
    row = run_case(0, tiny_task(), None, {"plots": False})
    assert row["status"] == "optimal", row["error"]
    files = row["files"]
    assert set(files) >= {"summary.json", "model.urdf", "trajectory.csv",
                          "constraint_loads.csv"}
    assert json.loads(files["summary.json"])["cost"] == pytest.approx(row["cost"], rel=1e-12)
    assert b'name="planar3r"' in files["model.urdf"] and b"j2_fict_fx" in files["model.urdf"]
    header, *lines = files["trajectory.csv"].decode().splitlines()
    assert header.startswith("t,q:j1,q:j2,") and len(lines) == 9  # the 9 samples
    assert float(lines[0].split(",")[0]) == 0 and float(lines[-1].split(",")[0]) == 2.0


# ------------------------------------------------------------------ running


def test_pool_sweep_writes_summary_cases_and_folders(pool_sweep: tuple[int, Path]) -> None:
    code, out = pool_sweep
    assert code == 1  # -10000 N is infeasible
    rows = read_summary(out / "summary.csv")
    assert [r["case"] for r in rows] == ["0", "1", "2"]
    assert [r["loads[0].force[0]"] for r in rows] == ["-1", "-1000", "-10000"]
    assert [r["status"] for r in rows] == ["optimal", "optimal", "infeasible"]
    assert set(rows[0]) >= {"cost", "iterations", "wall_time_s", "peak_tau:j1",
                            "peak_tau:j2", "peak_tau:j3", "peak_force:j2", "margin", "error"}
    for row in rows[:2]:
        assert float(row["cost"]) > 0 and row["error"] == ""
        assert float(row["margin"]) > 0
        assert float(row["peak_force:j2"]) > abs(float(row["loads[0].force[0]"]))
    assert float(rows[1]["peak_tau:j1"]) > float(rows[0]["peak_tau:j1"])
    bad = rows[2]
    assert bad["cost"] == "" and bad["peak_tau:j1"] == "" and float(bad["margin"]) < 0
    assert "infeasible: phase-1" in bad["error"] and "static screen flags" in bad["error"]
    cases = json.loads((out / "cases.json").read_text())
    assert cases["parameters"] == ["loads[0].force[0]"]
    assert [c["values"]["loads[0].force[0]"] for c in cases["cases"]] == [-1, -1000, -10000]
    assert [c["folder"] for c in cases["cases"]] == ["case_000", "case_001", "case_002"]
    for c in cases["cases"]:
        summary = json.loads((out / c["folder"] / "summary.json").read_text())
        assert summary["status"] == rows[c["case"]]["status"]
        marker = json.loads((out / c["folder"] / MARKER).read_text())
        assert marker["key"] == cases["key"] and marker["row"]["case"] == c["case"]
    with (out / "case_000" / "trajectory.csv").open(newline="") as handle:
        trajectory = list(csv.DictReader(handle))
    assert len(trajectory) == 9 and float(trajectory[-1]["t"]) == 2.0
    summary = json.loads((out / "case_000" / "summary.json").read_text())
    assert float(rows[0]["cost"]) == pytest.approx(summary["cost"], rel=1e-9)
    assert not (out / "sweep.png").exists()
    # --workers 2: a local cluster of two long-lived processes, not a process per case
    workers = {json.loads((out / c["folder"] / MARKER).read_text())["row"]["worker"]
               for c in cases["cases"]}
    assert 1 <= len(workers) <= 2 and all(not w.endswith(f":{os.getpid()}") for w in workers)


def test_serial_all_optimal_with_plots(task_file: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    result = run_sweep(task_file, ["loads[0].force[0]=-1"], tmp_path / "out", workers=1,
                       progress=False)
    assert result.exit_code == 0 and not result.failed
    assert result.plot is not None
    # 3 panels (cost, peak tau, peak constraint force) of 7 x 2.6 in at 110 dpi
    assert png_ink(result.plot, (770, 858)) > 0.01
    row = result.rows[0]
    fig = sweep_figure(result.rows, result.parameters)
    try:  # the figure plots the row's numbers: cost, peak |tau| per joint, peak force
        cost, tau, force = fig.axes
        assert [list(line.get_ydata()) for line in cost.get_lines()] == [[row["cost"]]]
        assert {line.get_label(): line.get_ydata()[0] for line in tau.get_lines()} == \
            row["peak_tau"]
        assert [list(line.get_xdata()) for line in force.get_lines()] == [[-1.0]]
        assert force.get_lines()[0].get_ydata()[0] == row["peak_force"]["j2"]
    finally:
        plt.close(fig)
    torques = tmp_path / "out" / "case_000" / "torques.png"
    assert png_ink(torques, Image.open(torques).size) > 0.01
    assert row["values"] == {"loads[0].force[0]": -1}


def test_this_process_gives_the_local_clusters_results(task_file: Path, tmp_path: Path,
                                                       pool_sweep: tuple[int, Path]) -> None:
    """--workers 1 (no Dask, in this process) and the local cluster of 2 agree to 1e-9.
    (A remote cluster's results: tests/test_sweep_cluster.py.)"""
    result = run_sweep(task_file, [FORCES], tmp_path / "out", workers=1, plots=False,
                       progress=False)
    assert result.exit_code == 1
    assert [r["case"] for r in result.failed] == [2]
    pool = read_summary(pool_sweep[1] / "summary.csv")
    serial = read_summary(result.summary_csv)
    assert len(result.folders) == 3  # counted in OUTDIR, not assumed
    for a, b in zip(pool, serial, strict=True):
        assert a["status"] == b["status"]
        for key in ("cost", "peak_tau:j1", "peak_force:j2", "margin"):
            if a[key]:
                assert math.isclose(float(a[key]), float(b[key]), rel_tol=1e-9), key
            else:
                assert b[key] == ""


def test_rerun_skips_finished_cases_and_cleans_stale_folders(
        task_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    argv = [str(task_file), "--set", "loads[0].force[0]=-1,-10", "-o", str(out),
            "--workers", "1", "--no-plots", "--quiet"]
    assert cmd_sweep(sweep_args(argv)) == 0
    capsys.readouterr()
    marks = {c: (out / c / MARKER).stat().st_mtime_ns for c in ("case_000", "case_001")}
    # the same sweep again: nothing recomputed, and a line says so
    assert cmd_sweep(sweep_args(argv)) == 0
    stdout, err = capsys.readouterr()
    assert "resuming: 2 of 2 cases already finished" in err and "nothing left to run" in err
    assert "2 case folders in" in stdout and "2 of them from an earlier run" in stdout
    assert {c: (out / c / MARKER).stat().st_mtime_ns for c in marks} == marks
    # an unfinished case folder (no marker), a stray case folder and a temporary folder
    (out / "case_001" / MARKER).unlink()
    (out / "case_007").mkdir()
    (out / ".case_001.abc.tmp").mkdir()
    (out / "notes.txt").write_text("mine")
    assert cmd_sweep(sweep_args(argv)) == 0
    _, err = capsys.readouterr()
    assert "removed 3 stale folders" in err and "case_007" in err and ".case_001.abc" in err
    assert "resuming: 1 of 2 cases already finished" in err
    assert (out / "case_000" / MARKER).stat().st_mtime_ns == marks["case_000"]
    assert (out / "case_001" / MARKER).exists() and not (out / "case_007").exists()
    assert (out / "notes.txt").read_text() == "mine"  # not ours: left alone
    assert [r["status"] for r in read_summary(out / "summary.csv")] == ["optimal"] * 2
    # another sweep into the same folder: refused, unless --force
    other = [*argv[:2], "loads[0].force[0]=-1,-20", *argv[3:]]
    with pytest.raises(SweepError, match=r"holds a different sweep .*--force"):
        cmd_sweep(sweep_args(other))
    assert (out / "case_001" / MARKER).exists()  # refused before anything changed
    assert cmd_sweep(sweep_args([*other, "--force"])) == 0
    _, err = capsys.readouterr()
    assert "--force: replaced the case folders of another sweep" in err
    rows = read_summary(out / "summary.csv")
    assert [r["loads[0].force[0]"] for r in rows] == ["-1", "-20"]
    assert (out / "case_000" / MARKER).stat().st_mtime_ns != marks["case_000"]


def test_interrupt_writes_a_partial_summary(task_file: Path, tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C after the first case (in this process): the finished case is kept, the
    summary marks the others ``not run``, and the rerun runs only those."""
    import fictload.sweep.run as sweep_run

    calls = []
    real = sweep_run.run_case

    def interrupted_after_one(*job: Any) -> dict[str, Any]:
        calls.append(job[0])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*job)

    monkeypatch.setattr(sweep_run, "run_case", interrupted_after_one)
    out = tmp_path / "out"
    sets = ["loads[0].force[0]=-1,-10,-100"]
    with pytest.raises(KeyboardInterrupt):
        run_sweep(task_file, sets, out, workers=1, plots=False, progress=False)
    rows = read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["optimal", "not run", "not run"]
    assert rows[1]["cost"] == "" and float(rows[0]["cost"]) > 0
    assert sorted(p.name for p in out.iterdir()) == ["case_000", "cases.json", "summary.csv"]
    monkeypatch.setattr(sweep_run, "run_case", real)
    result = run_sweep(task_file, sets, out, workers=1, plots=False, progress=False)
    assert result.resumed == (0,) and result.exit_code == 0
    assert [r["status"] for r in read_summary(out / "summary.csv")] == ["optimal"] * 3


def test_plot_sweep_handles_groups_and_failures(tmp_path: Path) -> None:
    params = [parse_set("loads[0].force[0]=-1,-10"), parse_set("cost=energy,metabolic")]
    rows = []
    for case, (force, cost) in enumerate([(-1, "energy"), (-10, "energy"),
                                          (-1, "metabolic"), (-10, "metabolic")]):
        ok = case != 3
        rows.append({"case": case, "values": {"loads[0].force[0]": force, "cost": cost},
                     "status": "optimal" if ok else "infeasible",
                     "cost": 10.0 * case + 1 if ok else None,
                     "peak_tau": {"j1": 3.0 * case} if ok else {},
                     "peak_force": {"j2": 2.0 * case} if ok else {}})
    path = plot_sweep(rows, params, tmp_path / "sweep.png")
    assert png_ink(path, (770, 858)) > 0.01
    fig = sweep_figure(rows, params)
    try:
        cost, tau, force = fig.axes  # three panels, one x axis: the numeric parameter
        assert [ax.get_ylabel() for ax in fig.axes] == [
            "cost", "peak |tau| [N m]", "peak constraint force [N]"]
        assert force.get_xlabel() == "loads[0].force[0]" and tau.get_xlabel() == ""
        # one line per value of the other parameter, the failed case a red cross at -10
        labels = [line.get_label() for line in cost.get_lines()]
        assert "cost=energy" in labels and "cost=metabolic" in labels
        assert "not optimal, no trajectory" in labels
        crosses = [line for line in cost.get_lines() if line.get_marker() == "x"]
        assert [list(line.get_xdata()) for line in crosses] == [[-10.0]]
        assert cost.get_yscale() == "linear"  # 1 .. 21: no log scale
    finally:
        plt.close(fig)
    path = plot_sweep(rows, [params[1]], tmp_path / "categorical.png")
    assert png_ink(path, (770, 858)) > 0.01
    fig = sweep_figure(rows, [params[1]])
    try:
        assert fig.axes[-1].get_xlabel() == "case"  # no numeric parameter: case numbers
        assert list(fig.axes[-1].get_xticks()) == [0.0, 1.0, 2.0, 3.0]
    finally:
        plt.close(fig)
