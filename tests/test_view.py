"""The 3-D view (fictload.view): its scene, its HTML, and the page in headless Chromium."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from fictload.cli import main
from fictload.mechanics.verify import sine_motion
from fictload.robot.fictitious import parse_request
from fictload.robot.loading import load_models
from fictload.view import scene_from_outdir, scene_from_result, write_view
from fictload.view.browser import Shot, capture, missing_browser

MOTIONS = ROOT / "fictload" / "motions"
PLANAR3R = ROOT / "fictload" / "models" / "planar3r.yaml"
HUMAN = ROOT / "fictload" / "models" / "human21.yaml"
TASK_3R = ROOT / "fictload" / "tasks" / "planar3r_pull_1N_fict.yaml"


def _recorded_3r(folder: Path) -> Path:
    assert main(["loads", str(PLANAR3R), "--motion", str(MOTIONS / "planar3r_pull_1N_recorded"
                                                          ".csv"), "-f", "j3:fx,fy",
                 "--loads", str(MOTIONS / "planar3r_pull_1N_loads.yaml"), "-o", str(folder),
                 "--no-plots"]) == 0
    return folder


def _human_motion(folder: Path) -> Path:
    """The 21-DOF human through a smooth motion inside its limits, 500 N on the hand,
    loads at the elbow (as the paper's lever pull measures them); derivatives given."""
    folder.mkdir(parents=True, exist_ok=True)
    _, original = load_models(HUMAN)
    t = np.linspace(0.0, 2.0, 81)
    q, qd, qdd = sine_motion(original.lower, original.upper, 2.0, seed=4)(t)
    motion = folder / "human_motion.csv"
    with motion.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["t", *(f"{k}:{n}" for k in ("q", "qd", "qdd")
                                for n in original.names)])
        writer.writerows(np.column_stack([t, q, qd, qdd]).tolist())
    loads = folder / "loads.yaml"
    loads.write_text("loads: [{link: tool, force: [0, 0, 500], frame: world}]\n")
    out = folder / "out"
    assert main(["loads", str(HUMAN), "--motion", str(motion), "-f",
                 "elbow_flex:fx,fy,fz,mx", "--loads", str(loads), "-o", str(out),
                 "--no-plots"]) == 0
    return out


def test_scene_from_folder_equals_scene_from_result(tmp_path):
    from fictload.planning.recorded import motion_loads, read_loads, read_motion

    folder = _recorded_3r(tmp_path / "rec")
    extended, original = load_models(PLANAR3R, [parse_request("j3:fx,fy")])
    rec = read_motion(MOTIONS / "planar3r_pull_1N_recorded.csv", ["j1", "j2", "j3"])
    result = motion_loads(extended, original, rec,
                          read_loads(MOTIONS / "planar3r_pull_1N_loads.yaml"))
    a, b = scene_from_result(result, frames=201), scene_from_outdir(folder)
    assert np.allclose(a.times, b.times) and np.allclose(a.q, b.q, atol=1e-7)
    assert [x.name for x in a.arrows] == [x.name for x in b.arrows] == [
        "load0_force", "j3_force", "j3_moment"]
    for x, y in zip(a.arrows, b.arrows, strict=True):
        assert np.allclose(x.origins, y.origins, atol=1e-7)
        assert np.allclose(x.vectors, y.vectors, rtol=1e-8, atol=1e-6)
    assert np.allclose(a.readouts["j3"][1], b.readouts["j3"][1], atol=1e-5)
    assert a.readouts["j3"][0] == ["fx [N]", "fy [N]", "|F| [N]", "|M| [N m]"]
    # The view draws gravity down: the 3R's gravity is -y.
    assert np.allclose(b.gravity, [0, -9.81, 0])


def test_html_is_one_offline_file(tmp_path, capsys):
    folder = _recorded_3r(tmp_path / "rec")
    assert main(["view", str(folder), "-o", str(tmp_path / "v.html")]) == 0
    text = (tmp_path / "v.html").read_text()
    assert "offline" in capsys.readouterr().out
    # Nothing is fetched: no external script, stylesheet, image or module URL.
    assert not re.search(r"""<(script|link|img)[^>]+(src|href)\s*=\s*["']?https?:""", text)
    assert "<script src" not in text
    assert "MeshCat.Viewer" in text and "fictloadView" in text


def test_view_of_a_missing_folder_is_a_usage_error(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nothing")]) == 2
    assert "not a fictload result folder" in capsys.readouterr().err


def _load(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=int)


def _mask(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).sum(axis=2) > 30


def browser_checks(html: Path, outdir: Path, t0: float, t1: float) -> dict[str, float]:
    """Open the page; measure the robot's pose change and the arrows (see the asserts)."""
    shots = [Shot("full_t0", t0), Shot("full_t1", t1),
             Shot("robot_t0", t0, ("arrows", "path_tube", "tip_trace")),
             Shot("robot_t1", t1, ("arrows", "path_tube", "tip_trace")),
             Shot("bare_t0", t0, ("robot", "arrows", "path_tube", "tip_trace")),
             Shot("noarrows_t0", t0, ("arrows",))]
    run = capture(html, shots, outdir)
    img = {name: _load(path) for name, path in run.screenshots.items()}
    robot0, robot1 = _mask(img["robot_t0"], img["bare_t0"]), _mask(img["robot_t1"],
                                                                     img["bare_t0"])
    rows, cols = np.nonzero(robot0 | robot1)
    region = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
    moved = _mask(img["robot_t0"], img["robot_t1"])[region]
    arrows = _mask(img["full_t0"], img["noarrows_t0"])
    return {"errors": run.errors, "played": run.played, "robot_px": int(robot0.sum()),
            "moved_px": int(moved.sum()), "region_px": int(moved.size),
            "arrow_px": int(arrows.sum())}


@pytest.fixture
def browser():
    """Skip, with the reason on one line, where no headless Chromium can run."""
    reason = missing_browser()
    if reason:
        pytest.skip(f"headless-browser view test skipped: {reason}")


def _assert_view(stats: dict) -> None:
    assert stats["errors"] == [], stats["errors"]
    assert stats["played"] > 0.05, "the animation did not advance after play"
    assert stats["robot_px"] > 500, "no robot on the screen"
    # Two poses: a sizeable part of the robot's region changes between the two times.
    assert stats["moved_px"] > 0.2 * stats["robot_px"], stats
    assert stats["arrow_px"] > 200, "no arrows drawn"


@pytest.mark.slow
def test_browser_recorded_3r_and_human(tmp_path, browser):
    """Headless Chromium, 3R (recorded motion) and 21-DOF human: no console error, the
    animation runs, two poses differ in the robot's region, arrows are drawn."""
    for name, folder, (t0, t1) in (("3r", _recorded_3r(tmp_path / "rec"), (0.0, 2.0)),
                                   ("human", _human_motion(tmp_path / "human"), (0.0, 1.0))):
        html = write_view(folder, folder / "view.html")
        stats = browser_checks(html, tmp_path / f"shots_{name}", t0, t1)
        print(name, stats)
        _assert_view(stats)


@pytest.mark.slow
def test_browser_planned_3r_with_plan_view(tmp_path, browser):
    """``fictload plan --view`` on the paper's 3R task, checked in the browser."""
    out = tmp_path / "plan"
    assert main(["plan", str(TASK_3R), "-o", str(out), "-q", "--no-plots", "--view"]) == 0
    stats = browser_checks(out / "view.html", tmp_path / "shots", 0.0, 2.0)
    print(stats)
    _assert_view(stats)


def test_show_view_is_an_inline_notebook_frame(tmp_path):
    import fictload

    folder = _recorded_3r(tmp_path / "rec")
    shown = fictload.show_view(folder, height=300)
    html = shown._repr_html_()
    assert "<iframe srcdoc=" in html and "height: 300px" in html
    # The page is escaped into the attribute, so the notebook's HTML stays well formed.
    assert "MeshCat.Viewer" in html and "<script>" not in html


@pytest.mark.slow
def test_browser_planned_human(tmp_path, browser):
    """A planned 21-DOF human result (the lever pull, stopped after a few SLSQP iterations:
    the view, not the optimum, is under test) through write_outputs and fictload view."""
    from dataclasses import replace

    import fictload
    from fictload.planning.outputs import write_outputs

    task = fictload.load_task(ROOT / "fictload" / "tasks" / "human_lever_pull_energy.yaml")
    task = task.with_changes(solver=replace(task.solver, max_iter=10))
    result = fictload.plan(task)
    out = tmp_path / "plan"
    write_outputs(result, out, plots=False)
    assert main(["view", str(out)]) == 0
    stats = browser_checks(out / "view.html", tmp_path / "shots", 0.0, 2.0)
    print(result.status, stats)
    _assert_view(stats)
