"""CLI paths the other tests leave out: ``loads`` with a user ``--smoothing``, broken or
ragged motion files, ``loads --verify`` / ``--view``, and ``fictload view`` of a planned
result folder and of a corrupted one."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from helpers import ROOT, read_columns

from fictload.cli import main
from fictload.planning.outputs import write_outputs
from fictload.planning.planner import PlanResult
from fictload.planning.recorded import read_motion
from fictload.planning.task import load_task, task_models
from fictload.view.scene import scene_from_outdir

MOTIONS = ROOT / "fictload" / "motions"
PLANAR3R = ROOT / "fictload" / "models" / "planar3r.yaml"
RECORDED = MOTIONS / "planar3r_pull_1N_recorded.csv"
LOADS = MOTIONS / "planar3r_pull_1N_loads.yaml"
JOINTS = ["j1", "j2", "j3"]


def _loads(*extra: str, output, motion=RECORDED) -> list[str]:
    return ["loads", str(PLANAR3R), "--motion", str(motion), "-f", "j3:fx,fy",
            "--loads", str(LOADS), "-o", str(output), *extra]


def test_loads_with_zero_smoothing_interpolates_the_recording(tmp_path, capsys):
    """--smoothing 0: the quintic spline goes through every recorded angle (the GCV default
    smooths the 2 mrad noise away instead), and the output says it was set."""
    recording = read_motion(RECORDED, JOINTS)
    out = tmp_path / "exact.csv"
    assert main(_loads("--smoothing", "0", output=out)) == 0
    said = capsys.readouterr().out
    assert "smoothing set: j1 0, j2 0, j3 0" in said
    smooth = tmp_path / "gcv.csv"
    assert main(_loads(output=smooth)) == 0
    assert "smoothing by GCV" in capsys.readouterr().out
    exact, gcv = read_columns(out), read_columns(smooth)
    np.testing.assert_allclose(exact["t"], recording.times, atol=1e-6)
    # Interpolated: the torques differ from the smoothed ones (noise differentiated twice).
    assert np.abs(exact["tau:j1"] - gcv["tau:j1"]).max() > 1.0
    folder = tmp_path / "exact"
    assert main(_loads("--smoothing", "0", "--no-plots", output=folder)) == 0
    q = read_columns(folder / "trajectory.csv")
    for k, joint in enumerate(JOINTS):
        np.testing.assert_allclose(q[f"q:{joint}"], recording.q[:, k], atol=1e-9)


def test_negative_smoothing_exits_2_naming_the_file(tmp_path, capsys):
    out = tmp_path / "out.csv"
    assert main(_loads("--smoothing", "-1", output=out)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(RECORDED) in err and "must be >= 0, got -1" in err
    assert not out.exists()


@pytest.mark.parametrize(("text", "message"), [
    ("t,j1,j2,j3\n0,0,0,0\n1,0,0\n2,0,0,0\n", "not a numeric table"),  # ragged
    ("t,j1,j2,j3\n0,0,0\n1,0,0\n", "3 values per row, 4 columns"),
    ("t,j1,j2,j3\n0,0,0,0\n", "needs a header and at least two rows"),
    ("t,j1,j2,j3\n0,0,0,0\n1,0,nan,0\n", "the table has non-finite values"),
    ("t,j1,j2,j3\n" + "".join(f"{k},0,0,0\n" for k in range(5)),
     "a quintic spline needs at least 6 samples, got 5"),
])
def test_broken_motion_files_exit_2_naming_the_file(tmp_path, capsys, text, message):
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    out = tmp_path / "out"
    assert main(_loads(output=out, motion=bad)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and message in err, err
    assert not out.exists()


def test_missing_motion_file_exits_2(tmp_path, capsys):
    missing = tmp_path / "none.csv"
    assert main(["loads", str(PLANAR3R), "--motion", str(missing), "-f", "j3",
                 "-o", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert f"{missing}: cannot read" in err and "No such file" in err


def test_loads_verify_and_view_of_the_recording(tmp_path, capsys):
    """--verify runs the five independent checks on the smoothed motion (exit 0, one PASS
    line each); --view writes the HTML view of the folder, whose scene holds the folder's
    loads."""
    folder = tmp_path / "run"
    assert main(_loads("--verify", "--view", "--no-plots", "--samples", "11",
                       output=folder)) == 0
    text = capsys.readouterr().out
    rows = [line.split() for line in text.splitlines() if line.startswith(("PASS", "FAIL"))]
    assert [r[:2] for r in rows] == [["PASS", n] for n in ("torques", "oracle", "replay",
                                                           "balance", "dae")]
    assert text.rstrip().endswith("all checks passed")
    page = (folder / "view.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and len(page) > 10_000
    scene = scene_from_outdir(folder)
    dense = read_columns(folder / "constraint_loads_dense.csv")
    labels, values = scene.readouts["j3"]
    assert labels[:2] == ["fx [N]", "fy [N]"]
    np.testing.assert_allclose(values[:, :2], np.column_stack([dense["j3:fx"], dense["j3:fy"]]))
    np.testing.assert_allclose(scene.times, dense["t"])


# ------------------------------------------------------------------ fictload view


@pytest.fixture(scope="module")
def planned_folder(tmp_path_factory):
    """The output folder of the 3R task's planned motion (the bundled spline, no solve)."""
    task = load_task(ROOT / "fictload" / "tasks" / "planar3r_pull_1N_fict.yaml")
    robot, _ = task_models(task)
    ref = json.loads((MOTIONS / "planar3r_pull_1N_plan.json").read_text())
    P = np.zeros((task.control_points, robot.nv))
    P[:, robot.real_indices] = ref["values"]
    result = PlanResult(status="optimal", message="from the bundled spline", task=task,
                        robot=robot, cost=float("nan"), iterations=1, wall_time=0.0,
                        setup_time=0.0, solver="slsqp", control_points=P)
    folder = tmp_path_factory.mktemp("planned")
    write_outputs(result, folder, plots=False)
    return folder, result


def test_view_of_a_planned_result_shows_its_motion_and_loads(planned_folder, capsys):
    folder, result = planned_folder
    out = folder / "custom.html"
    assert main(["view", str(folder), "-o", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    assert out.read_text().startswith("<!DOCTYPE html>")
    scene = scene_from_outdir(folder)
    q, _, _ = result.motion(scene.times)
    np.testing.assert_allclose(scene.q, q, atol=1e-9)
    loads = result.constraint_loads(scene.times)["j3"]
    np.testing.assert_allclose(scene.readouts["j3"][1][:, :2], loads.values, rtol=1e-8,
                               atol=1e-8 * np.abs(loads.values).max())
    assert scene.tolerance == result.task.path.tolerance
    np.testing.assert_allclose(scene.gravity, [0.0, -9.81, 0.0])


@pytest.mark.parametrize(("damage", "message"), [
    (lambda f: (f / "summary.json").write_text("{"), "not a fictload result folder"),
    (lambda f: (f / "summary.json").unlink(), "not a fictload result folder"),
    (lambda f: (f / "trajectory_dense.csv").write_text("t,q:j1\n0,0\n"),
     "no column 'q:j2' of the model's joints"),
])
def test_view_of_a_corrupted_folder_exits_2_and_writes_nothing(planned_folder, tmp_path,
                                                               capsys, damage, message):
    folder = tmp_path / "copy"
    shutil.copytree(planned_folder[0], folder)
    damage(folder)
    assert main(["view", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (folder / "view.html").exists()


def test_view_of_no_folder_exits_2(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    assert "no such folder" in capsys.readouterr().err


def test_write_view_takes_a_folder_path_or_a_scene_alike(planned_folder, tmp_path):
    from fictload.view import write_view

    folder, _ = planned_folder
    by_path = write_view(str(folder), tmp_path / "a.html").read_text()
    by_scene = write_view(scene_from_outdir(folder), tmp_path / "b.html").read_text()
    # The same scene either way; only the viewer objects' random UUIDs differ.
    assert len(by_path) == len(by_scene) > 10_000 and by_path.startswith("<!DOCTYPE html>")


@pytest.mark.parametrize(("text", "message"), [
    ("loads: [{force: [1, 0, 0]}]\n", "loads[0].link"),
    ("loads: {link: j3_link}\n", "'loads'"),
    ("loads: [\n", "not valid YAML"),
])
def test_bad_loads_files_exit_2_naming_the_file(tmp_path, capsys, text, message):
    bad = tmp_path / "loads.yaml"
    bad.write_text(text)
    out = tmp_path / "out.csv"
    assert main(["loads", str(PLANAR3R), "--motion", str(RECORDED), "-f", "j3",
                 "--loads", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and message in err, err
    assert not out.exists()
