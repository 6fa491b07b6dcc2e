"""Output files (trajectory samples vs. dense grid) and figures that read at any joint count."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from helpers import ROOT, png_ink
from PIL import Image

from fictload.mechanics.verify import sine_motion
from fictload.models.bundled import bundled_table
from fictload.planning import plots
from fictload.planning.outputs import write_outputs
from fictload.planning.planner import PlanResult
from fictload.planning.recorded import RecordedMotion, motion_loads
from fictload.planning.task import load_task, task_models
from fictload.robot.fictitious import parse_request
from fictload.robot.loading import load_models
from fictload.robot.urdf import table_to_urdf_string
from fictload.robot.visuals import leg_radius

TASK = ROOT / "fictload" / "tasks" / "planar3r_pull_1N_fict.yaml"
HUMAN = ROOT / "fictload" / "models" / "human21.yaml"


def _rows(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open() as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def planned_result():
    """A PlanResult of the 3R task from the bundled planned spline (no solve)."""
    task = load_task(TASK)
    robot, _ = task_models(task)
    ref = json.loads((ROOT / "fictload" / "motions" / "planar3r_pull_1N_plan.json").read_text())
    P = np.zeros((task.control_points, robot.nv))
    P[:, robot.real_indices] = ref["values"]
    return PlanResult(status="optimal", message="from the bundled spline", task=task,
                      robot=robot, cost=float("nan"), iterations=1, wall_time=0.0,
                      setup_time=0.0, solver="slsqp", control_points=P)


def test_trajectory_holds_the_samples_and_dense_the_grid(planned_result, tmp_path):
    write_outputs(planned_result, tmp_path, plots=False)
    task = planned_result.task
    header, samples = _rows(tmp_path / "trajectory.csv")
    _, dense = _rows(tmp_path / "trajectory_dense.csv")
    assert "grid" not in header
    assert np.allclose(samples[:, 0], np.linspace(0, task.duration, task.samples))
    assert np.allclose(dense[:, 0], np.linspace(0, task.duration, 201))
    ee = samples[:, [header.index(f"ee:{c}") for c in "xyz"]]
    path = samples[:, [header.index(f"path:{c}") for c in "xyz"]]
    # The planned tip follows the path at the samples within the task's tolerance.
    assert np.abs(ee - path).max() <= task.path.tolerance * 1.01
    lheader, loads = _rows(tmp_path / "constraint_loads.csv")
    _, loads_dense = _rows(tmp_path / "constraint_loads_dense.csv")
    assert len(loads) == task.samples and len(loads_dense) == 201
    split = sum(loads[:, lheader.index(f"j3:{s}:fy")] for s in ("gravity", "external",
                                                                  "inertial"))
    assert np.allclose(split, loads[:, lheader.index("j3:fy")], rtol=1e-8, atol=1e-8)
    scene = json.loads((tmp_path / "summary.json").read_text())["scene"]
    assert scene["gravity"] == [0.0, -9.81, 0.0] and scene["path_tolerance"] == 0.001


def test_body_parts_group_the_human_and_keep_small_chains_whole():
    names = list(bundled_table("human21").names)
    groups = plots.body_parts(names)
    assert list(groups) == ["spine1", "spine2", "spine3", "spine4", "clavicle", "shoulder",
                            "elbow", "wrist"]
    assert sum(len(v) for v in groups.values()) == 21
    assert plots.body_parts(["j1", "j2", "j3"]) == {"": [0, 1, 2]}
    chunks = plots.body_parts([f"j{i}" for i in range(20)])
    assert [len(v) for v in chunks.values()] == [8, 8, 4]


def test_limits_note_says_only_what_is_drawn():
    assert plots.limits_note(0, 21) == "no torque limits in this task"
    assert plots.limits_note(3, 3) == "dashed: limits"
    assert "2 of 3" in plots.limits_note(2, 3)


def _drawn(monkeypatch) -> dict[str, object]:
    """Capture every figure the plots module saves, by file name, before it is closed."""
    figures: dict[str, object] = {}
    save = plots._save

    def keep(fig, path):
        figures[Path(path).name] = fig
        return save(fig, path)

    monkeypatch.setattr(plots, "_save", keep)
    return figures


@pytest.mark.slow
def test_human_figures_fit_a_page_and_draw_the_results_values(tmp_path, monkeypatch):
    """21 joints: the torque grid and the profiles fit a page (at most 1.5 times as tall
    as wide, at most 1400 px wide at 110 dpi) and are not blank; the torque panels draw
    each real joint's torques under its name, the load panels every requested component's
    values; the motion is 3-D."""
    extended, original = load_models(HUMAN, [parse_request("elbow_flex:fx,fy,fz,mx")])
    t = np.linspace(0.0, 2.0, 41)
    q, qd, qdd = sine_motion(original.lower, original.upper, 2.0, seed=4)(t)
    rec = RecordedMotion(t, q, qd, qdd, original.names)
    result = motion_loads(extended, original, rec)
    figures = _drawn(monkeypatch)
    files = plots.plot_result(result, tmp_path, t)
    assert [f.name for f in files] == ["joint_profiles.png", "torques.png",
                                       "constraint_loads.png", "motion.png"]
    for f in files:
        width, height = Image.open(f).size
        assert width <= 1400 and height <= 1.5 * width, (f.name, width, height)
        assert png_ink(f, (width, height)) > 0.02, f.name
    tau = result.torques(t)
    real = list(extended.real_indices)
    panels = [ax for ax in figures["torques.png"].axes if ax.lines]
    assert [ax.get_title(loc="left") for ax in panels] == [extended.names[i] for i in real]
    for ax, i in zip(panels, real, strict=True):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), tau[:, i], rtol=1e-12)
    loads = result.constraint_loads(t)["elbow_flex"]
    drawn = {line.get_label(): line.get_ydata()
             for ax in figures["constraint_loads.png"].axes for line in ax.lines}
    assert sorted(drawn) == sorted(loads.components)
    for k, component in enumerate(loads.components):
        np.testing.assert_allclose(drawn[component], loads.values[:, k], rtol=1e-12)
    assert figures["motion.png"].axes[0].name == "3d"


def test_urdf_visuals_change_no_mass_and_show_the_arm(tmp_path):
    import pinocchio as pin

    table = bundled_table("planar3r")
    text = table_to_urdf_string(table)
    assert "<collision" not in text and text.count("<visual") >= 3 * 3 + 3
    model = pin.buildModelFromXML(text)
    masses = [model.inertias[model.getJointId(j.name)].mass for j in table.joints]
    assert np.allclose(masses, [j.mass for j in table.joints])
    path = tmp_path / "planar3r.urdf"
    path.write_text(text)
    urdf = yourdfpy.URDF.load(str(path))
    lo, hi = urdf.scene.bounds
    reach = sum(abs(j.a) + abs(j.d) for j in table.joints)
    radius = leg_radius(table.joints[0].mass, table.joints[0].a, reach)
    # At q = 0 the 3R lies along x: the capsules span the reach plus one radius each side.
    assert hi[0] == pytest.approx(reach + radius, rel=1e-6)
    assert lo[0] < 0 and hi[1] > 0
