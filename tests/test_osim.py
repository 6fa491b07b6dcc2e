"""OpenSim as an independent oracle of fictload's constraint loads, and the OpenSim files.

Each case exports a model with ``fictload export-osim`` (plain XML, no OpenSim involved),
drives it in OpenSim with a motion through OpenSim's own inverse dynamics and JointReaction
(:mod:`tests.osim_oracle`), and compares JointReaction's loads with fictload's fictitious
joints: <= 1e-6 of the joint's largest load on every measured component. The models with
massless DH rows (human21) carry 1e-10 kg placeholders (:mod:`fictload.osim.model`), which
is why they agree to ~1e-10 and not to the last digit.

Skipped with their reason when OpenSim is not installed (``pip install fictload[opensim]``).
OpenSim runs in a separate process (``opensim_process``): its wheel bundles a CasADi that
clashes with the ``casadi`` package the IPOPT tests import.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import ROOT, valid_table_dict, write_table
from osim_oracle import (
    NO_OPENSIM,
    SKIP_REASON,
    Reaction,
    joint_reactions,
    model_summary,
    offset_rotations,
    opensim_pool,
    read_table,
    visual_frames,
    write_mot,
)

from fictload.cli import main
from fictload.mechanics.constraints import COMPONENT_INDEX, ConstraintLoadSolver, JointLoads
from fictload.mechanics.verify import embed, regular_sine_motion
from fictload.models.bundled import bundled_models, bundled_tasks
from fictload.osim.export import export_osim
from fictload.planning.bspline import BSplineBasis
from fictload.planning.recorded import read_loads
from fictload.planning.task import load_task, task_models
from fictload.robot.loading import load_models

pytestmark = pytest.mark.skipif(NO_OPENSIM, reason=SKIP_REASON)
opensim_process = pytest.fixture(scope="module")(opensim_pool)

TOLERANCE = 1e-6
UR5 = "example-robot-data:ur_description/urdf/ur5_robot.urdf"
MOTIONS = ROOT / "fictload" / "motions"
PLAN_3R = MOTIONS / "planar3r_pull_1N_plan.json"


def relative_error(ours: JointLoads, reaction: Reaction) -> float:
    """Largest |OpenSim - fictload| over the measured components, relative to the
    joint's largest load component."""
    theirs = reaction.in_reporting_frame(ours.frame)[:, [COMPONENT_INDEX[c]
                                                          for c in ours.components]]
    return float(np.abs(theirs - ours.values).max() / np.abs(ours.wrench).max())


@dataclass(frozen=True)
class Case:
    """One model, requests, loads and motion: fictload's loads and OpenSim's."""

    ours: dict[str, JointLoads]
    theirs: dict[str, Reaction]


def run_case(pool, tmp: Path, source: str, requests: list[str], motion,
             loads_yaml: Path | None, samples: int = 21, duration: float = 2.0) -> Case:
    """``source``: a model, or a task (its model and loads); ``loads_yaml``: loads for a
    model."""
    is_task = source in bundled_tasks()
    if is_task:
        task = load_task(bundled_tasks()[source])
        path, model, loads = bundled_tasks()[source], task.model, task.loads
    else:
        path = model = bundled_models().get(source, source)
        loads = read_loads(loads_yaml) if loads_yaml else ()
    done = export_osim(path, tmp / "model.osim", task=is_task, loads_file=loads_yaml)
    extended, original = load_models(model, requests)
    times = np.linspace(0.0, duration, samples)
    if motion is None:
        motion = regular_sine_motion(original, duration)[0]
    q, qd, qdd = motion(times)
    ours = ConstraintLoadSolver(extended, loads).solve(embed(extended, q), embed(extended, qd),
                                                       embed(extended, qdd))
    real = [extended.names[i] for i in extended.real_indices]
    theirs = pool.submit(joint_reactions, done.model, times, q, qd, qdd, real, list(ours),
                         tmp, None if done.loads is None else done.loads[0]).result()
    return Case(ours, theirs)


def planned_motion(path: Path, real: list[str] | None = None):
    """A planned motion (the B-spline of ``fictload plan``) stored as JSON: ``joints``,
    ``degree``, ``control_points``, ``duration`` and ``values``; only the ``real`` joints'
    columns (default: all)."""
    plan = json.loads(path.read_text())
    P = np.array(plan["values"])
    if real is not None:
        P = P[:, [plan["joints"].index(j) for j in real]]
    basis = BSplineBasis(degree=plan["degree"], n_control=plan["control_points"],
                         duration=plan["duration"])

    def motion(t):
        return tuple(B @ P for B in basis.matrices(np.asarray(t, dtype=float)))

    return motion


def arm_table(tmp: Path, convention: str) -> Path:
    """Two links, revolute then prismatic, in either DH convention."""
    data = copy.deepcopy(valid_table_dict())
    data["convention"] = convention
    return write_table(tmp, data, f"arm_{convention}.yaml")


def local_load(tmp: Path) -> Path:
    """A load with link-fixed components on the prismatic link (OpenSim: force expressed
    in that body)."""
    path = tmp / "loads.yaml"
    path.write_text(yaml.safe_dump({"loads": [
        {"link": "elbow_link", "point": [0.1, -0.05, 0.02], "force": [3.0, -2.0, 5.0],
         "moment": [0.2, 0.1, -0.3], "frame": "local"}]}))
    return path


@pytest.fixture(scope="module")
def planar3r_child(tmp_path_factory, opensim_process) -> Case:
    tmp = tmp_path_factory.mktemp("osim_3r")
    return run_case(opensim_process, tmp, "planar3r_pull_1N_fict",
                    ["j2:fx,fy,fz,mx,my", "j3:fx,fy,mx,my"], planned_motion(PLAN_3R),
                    None, samples=41)


def test_export_loads_in_opensim(tmp_path, opensim_process):
    """The bundled 3R, human21 and a UR5 load and initSystem() in OpenSim, with the
    coordinates, limits, masses and gravity of fictload's model."""
    for source in ("planar3r", "human21", UR5):
        out = tmp_path / f"{source.split('/')[-1]}.osim"
        assert main(["export-osim", source, "-o", str(out)]) == 0
        summary = opensim_process.submit(model_summary, out).result()
        _, original = load_models(bundled_models().get(source, source))
        assert summary["coordinates"] == [
            (name, original.lower[i], original.upper[i]) for i, name in enumerate(original.names)]
        placeholders = out.read_text().count("massless in the model")
        assert summary["mass"] == pytest.approx(
            sum(i.mass for i in original.model.inertias) + 1e-10 * placeholders, abs=1e-12)
        assert summary["gravity"] == list(original.model.gravity.linear)


def test_export_of_models_with_fictitious_joints(tmp_path, opensim_process):
    """URDFs with fictitious joints (add-fictitious, dh2urdf -f) and an extended table
    export without them (welds, or the table it came from) and initSystem() in OpenSim."""
    urdf_f, dh_f, extended = (tmp_path / n for n in ("ur5_f.urdf", "p3f.urdf", "p3.yaml"))
    assert main(["add-fictitious", UR5, "-f", "elbow_joint", "-o", str(urdf_f)]) == 0
    assert main(["dh2urdf", "planar3r", "-f", "j3", "-o", str(dh_f)]) == 0
    assert main(["extend", "planar3r", "-f", "j3", "-o", str(extended)]) == 0
    for source, coordinates in ((urdf_f, 6), (dh_f, 3), (extended, 3)):
        out = source.with_suffix(".osim")
        assert main(["export-osim", str(source), "-o", str(out)]) == 0
        summary = opensim_process.submit(model_summary, out).result()
        assert len(summary["coordinates"]) == coordinates


def test_3r_planned_child_frame(planar3r_child):
    """The paper's 3R plan with its 1 N pull, joints 2 and 3, child frame."""
    for joint, ours in planar3r_child.ours.items():
        assert relative_error(ours, planar3r_child.theirs[joint]) <= TOLERANCE, joint


def test_oracle_fails_on_flipped_sign_or_frame(planar3r_child):
    """The comparison can fail: a sign flip, one flipped component, or reporting the
    child-frame loads in the parent frame (J at q = 0) are all caught."""
    for joint, ours in planar3r_child.ours.items():
        theirs = planar3r_child.theirs[joint]
        flipped = JointLoads(ours.joint, ours.frame, ours.components, -ours.values,
                             ours.wrench, ours.wrench_world, ours.by_source, ours.frames)
        assert relative_error(flipped, theirs) > 0.1
        one = ours.values.copy()
        one[:, 1] *= -1.0
        assert relative_error(JointLoads(ours.joint, ours.frame, ours.components, one,
                                         ours.wrench, ours.wrench_world, ours.by_source,
                                         ours.frames), theirs) > 0.1
        wrong_frame = JointLoads(ours.joint, "parent", ours.components, ours.values,
                                 ours.wrench, ours.wrench_world, ours.by_source, ours.frames)
        assert relative_error(wrong_frame, theirs) > 0.01


@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_prismatic_joint_with_local_load(tmp_path, convention, opensim_process):
    """A revolute and a prismatic joint (SliderJoint), both DH conventions, both sides,
    with a link-fixed load."""
    table = arm_table(tmp_path, convention)
    for requests in (["shoulder:fx,fy,fz,mx,my", "elbow:fx,fy,mx,my,mz"],
                     ["shoulder:fx,fy,fz,mx,my:parent", "elbow:fx,fy,mx,my,mz:parent"]):
        case = run_case(opensim_process, tmp_path, str(table), requests, None,
                        local_load(tmp_path))
        for joint, ours in case.ours.items():
            assert relative_error(ours, case.theirs[joint]) <= TOLERANCE, (requests, joint)


def test_3r_planned_parent_frame(tmp_path, opensim_process):
    case = run_case(opensim_process, tmp_path, "planar3r_pull_1N_fict",
                    ["j2:fx,fy,fz,mx,my:parent", "j3:fx,fy,fz,mx,my:parent"],
                    planned_motion(PLAN_3R), None, samples=41)
    for joint, ours in case.ours.items():
        assert relative_error(ours, case.theirs[joint]) <= TOLERANCE, joint


def test_human21_planned_elbow_and_shoulder_with_task_loads(tmp_path, opensim_process):
    """The human model (21 joints) along a planned lever pull (tests/data: fictload plan's
    last iterate, feasible, not optimal) with the task's loads: the elbow in the child
    frame, the shoulder in the parent frame."""
    task = load_task(bundled_tasks()["human_lever_pull"])
    loads = tmp_path / "loads.yaml"
    loads.write_text(yaml.safe_dump({"loads": [
        {"link": ld.frame, "point": list(ld.point), "force": list(ld.force),
         "moment": list(ld.moment), "frame": ld.expressed_in} for ld in task.loads]}))
    real = list(task_models(task)[1].names)
    assert real == list(load_models(bundled_models()["human21"])[1].names)
    motion = planned_motion(ROOT / "tests" / "data" / "human_lever_pull_plan.json", real)
    case = run_case(opensim_process, tmp_path, "human21",
                    ["elbow_flex", "shoulder_abd:fx,fy,fz,mx,my:parent"], motion, loads,
                    samples=41, duration=task.duration)
    for joint, ours in case.ours.items():
        assert relative_error(ours, case.theirs[joint]) <= TOLERANCE, joint


def test_human21_sine_motion(tmp_path, opensim_process):
    """The human model along a smooth motion over its whole joint ranges (no loads)."""
    case = run_case(opensim_process, tmp_path, "human21",
                    ["wrist_flex", "spine2_rot:fx,fy,fz,mx,my:parent"], None, None)
    for joint, ours in case.ours.items():
        assert relative_error(ours, case.theirs[joint]) <= TOLERANCE, joint


def test_ur5_urdf(tmp_path, opensim_process):
    """An example-robot-data URDF (UR5): elbow child side, wrist 2 parent side."""
    case = run_case(opensim_process, tmp_path, UR5,
                    ["elbow_joint", "wrist_2_joint:fx,fy,fz,mx,my:parent"], None, None)
    for joint, ours in case.ours.items():
        assert relative_error(ours, case.theirs[joint]) <= TOLERANCE, joint


def test_opensim_mot_drives_fictload_loads(tmp_path, opensim_process):
    """A .mot written by OpenSim's own API (inDegrees=yes) gives the same loads as the same
    motion in a CSV, and the .sto outputs load in opensim.TimeSeriesTable, every digit."""
    _, original = load_models(bundled_models()["human21"])
    times = np.linspace(0.0, 1.0, 26)
    q = regular_sine_motion(original, 1.0)[0](times)[0]
    mot = tmp_path / "ik.mot"
    opensim_process.submit(write_mot, mot, list(original.names), times, np.degrees(q)).result()
    csv = tmp_path / "motion.csv"
    csv.write_text("t," + ",".join(original.names) + "\n" + "\n".join(
        ",".join(repr(float(v)) for v in (t, *row)) for t, row in zip(times, q, strict=True)))
    for source, out in ((mot, "from_mot"), (csv, "from_csv")):
        assert main(["loads", "human21", "--motion", str(source), "-f", "elbow_flex",
                     "--smoothing", "1e-8", "--no-plots", "-o", str(tmp_path / out)]) == 0
    labels, _, A, _ = opensim_process.submit(
        read_table, tmp_path / "from_mot" / "constraint_loads.sto").result()
    labels_b, _, B, _ = opensim_process.submit(
        read_table, tmp_path / "from_csv" / "constraint_loads.sto").result()
    assert "elbow_flex:fx" in labels and labels == labels_b
    assert np.abs(A - B).max() <= 1e-9 * np.abs(B).max()  # degrees there and back
    csv_out = np.genfromtxt(tmp_path / "from_mot" / "constraint_loads.csv", delimiter=",",
                            names=True)
    np.testing.assert_allclose(A[:, labels.index("elbow_flex:fx")], csv_out["elbow_flexfx"],
                               rtol=1e-9, atol=1e-9)
    labels, t, _, _ = opensim_process.submit(
        read_table, tmp_path / "from_mot" / "motion.sto").result()
    assert labels == list(original.names)
    assert np.array_equal(t, times)


def test_orientation_angles_are_opensims(opensim_process):
    """body_fixed_xyz gives the angles OpenSim turns back into the same rotation, also at
    gimbal lock."""
    from scipy.spatial.transform import Rotation

    from fictload.osim import body_fixed_xyz

    rotations = list(Rotation.random(20, random_state=1).as_matrix())
    rotations += [Rotation.from_euler("XYZ", [0.3, s * np.pi / 2, 0.7]).as_matrix()
                  for s in (1, -1)]
    back = opensim_process.submit(offset_rotations,
                                  [body_fixed_xyz(R) for R in rotations]).result()
    for R, R_osim in zip(rotations, back, strict=True):
        np.testing.assert_allclose(R_osim, R, rtol=0, atol=1e-12)


def test_visuals_sit_where_the_urdf_puts_them(tmp_path, opensim_process):
    """Every exported visual frame of the UR5 (its STL collision meshes) and of the 3R
    (cylinders, spheres) is, at random joint values, where Pinocchio's link frame times the
    URDF origin puts it; an OpenSim cylinder's axis (y) is the URDF cylinder's (z)."""
    import io

    import pinocchio as pin
    import yourdfpy

    rng = np.random.default_rng(5)
    for source in (UR5, "planar3r"):
        out = tmp_path / "visuals.osim"
        assert main(["export-osim", source, "-o", str(out)]) == 0
        _, robot = load_models(bundled_models().get(source, source))
        urdf = yourdfpy.URDF.load(io.BytesIO(robot.urdf.encode()), build_scene_graph=False,
                                  load_meshes=False)
        q = rng.uniform(np.maximum(robot.lower, -3), np.minimum(robot.upper, 3))
        frames = opensim_process.submit(visual_frames, out,
                                        dict(zip(robot.names, q, strict=True))).result()
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        checked = 0
        for link in urdf.robot.links:
            elements = link.visuals
            if source == UR5:  # COLLADA visuals: the export draws the collision STL
                elements = [c for c in link.collisions if c.geometry.mesh is not None]
            for k, element in enumerate(elements):
                path = f"/bodyset/{link.name}/{link.name}_visual_{k}"
                R, p, kind = frames.pop(path)
                origin = np.eye(4) if element.origin is None else element.origin
                expected = data.oMf[robot.model.getFrameId(link.name)].homogeneous @ origin
                if kind == "Cylinder":
                    np.testing.assert_allclose(R[:, 1], expected[:3, 2], atol=1e-12)
                else:
                    np.testing.assert_allclose(R, expected[:3, :3], atol=1e-12)
                np.testing.assert_allclose(p, expected[:3, 3], atol=1e-12)
                checked += 1
        assert not frames  # every exported visual was checked
        assert checked >= (7 if source == UR5 else 3)


def test_plan_writes_storage_files_opensim_reads(tmp_path, opensim_process):
    """fictload plan's motion.sto and constraint_loads.sto: OpenSim's TimeSeriesTable
    reads them, with the joints' names and every digit (the CSVs carry 10)."""
    out = tmp_path / "plan"
    assert main(["plan", "planar3r_pull_1N_fict", "--no-plots", "-q", "-o", str(out)]) == 0
    labels, _, values, _ = opensim_process.submit(
        read_table, out / "constraint_loads.sto").result()
    csv_text = (out / "constraint_loads.csv").read_text().splitlines()
    header = csv_text[0].split(",")
    table = np.array([line.split(",") for line in csv_text[1:]], dtype=float)
    assert labels == header[1:]
    np.testing.assert_allclose(values, table[:, 1:], rtol=1e-9, atol=1e-9)
    labels, times, _, meta = opensim_process.submit(read_table, out / "motion.sto").result()
    assert labels == ["j1", "j2", "j3"] and meta == {"inDegrees": "no"}
    assert len(times) == load_task(bundled_tasks()["planar3r_pull_1N_fict"]).samples


def test_oracle_fails_on_a_wrong_exported_frame(tmp_path, opensim_process, monkeypatch):
    """A frame bug in the export is caught too: joint frames that ignore the URDF axis
    (UR5: most axes are not z) make OpenSim's loads disagree."""
    import fictload.osim.model as osim_model

    monkeypatch.setattr(osim_model, "axis_alignment", lambda axis: np.eye(3))
    case = run_case(opensim_process, tmp_path, UR5, ["shoulder_lift_joint"], None, None)
    ours = case.ours["shoulder_lift_joint"]
    assert relative_error(ours, case.theirs["shoulder_lift_joint"]) > 0.01
