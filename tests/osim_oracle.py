"""OpenSim as an oracle: inverse dynamics, then JointReaction through AnalyzeTool.

Every function that imports ``opensim`` is meant to run in the :func:`opensim_process`
(a separate interpreter), never in the test process itself.

A motion (q, q', q'' at sample times) drives the exported model: OpenSim's own
``InverseDynamicsSolver`` gives the generalized forces that produce q'' (gravity and the
ExternalLoads included), they are written as the controls of the model's
``CoordinateActuator``s (optimal force 1), the states as ``/jointset/.../value|speed``, both
with every digit (the ``.osim`` would keep 6), and ``AnalyzeTool`` runs ``JointReaction``.
JointReaction realises accelerations by forward dynamics from those controls, so nothing of
fictload's dynamics enters OpenSim's numbers; only the exported model does.

The reaction is asked on the child body, expressed in ground, at the joint's child frame
origin (J's origin: :mod:`fictload.osim.model`); :func:`in_reporting_frame` turns it into
J's axes using OpenSim's own pose of the joint's child or parent frame.
"""

from __future__ import annotations

import importlib.util
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from fictload.osim.model import _SLIDER_FRAME
from fictload.planning.storage import read_storage, write_storage

NO_OPENSIM = importlib.util.find_spec("opensim") is None
SKIP_REASON = ("OpenSim is not installed (pip install fictload[opensim]); the OpenSim "
               "oracle needs it")


def opensim_pool():
    """Generator for a module-scoped fixture (``opensim_process =
    pytest.fixture(scope="module")(opensim_pool)`` in the test module): one fresh Python
    process (spawned) in which every function here that uses OpenSim runs. OpenSim 4.6's
    wheel bundles its own CasADi, and in one process ``import opensim`` and ``import
    casadi`` (the IPOPT tests) fail whichever comes second (undefined symbols). Use
    ``opensim_process.submit(function, *args).result()``."""
    if NO_OPENSIM:
        pytest.skip(SKIP_REASON)
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_quiet_opensim) as pool:
        yield pool


def _quiet_opensim() -> None:
    """No ``opensim.log`` in the working folder (OpenSim's default file sink), and only
    its warnings on the console."""
    import opensim

    opensim.Logger.removeFileSink()
    opensim.Logger.setLevelString("warn")


@dataclass(frozen=True)
class Reaction:
    """JointReaction's output at one joint over N samples.

    Attributes:
        ground: Force then moment on the child, ground axes, moment about the child frame's
            origin, shape (N, 6).
        point: That origin in ground [m], shape (N, 3).
        child: World rotations of J on the child side (moving), shape (N, 3, 3).
        parent: World rotations and origins of J on the parent side (at q = 0): (N, 3, 3)
            and (N, 3).
    """

    ground: np.ndarray
    point: np.ndarray
    child: np.ndarray
    parent: np.ndarray
    parent_origin: np.ndarray

    def in_reporting_frame(self, frame: str) -> np.ndarray:
        """``fx fy fz mx my mz`` in J (``"child"`` or ``"parent"``), moments about J's
        origin on that side, shape (N, 6)."""
        R = self.child if frame == "child" else self.parent
        force, moment = self.ground[:, :3], self.ground[:, 3:]
        if frame == "parent":  # a slider's parent origin is not the child's
            moment = moment + np.cross(self.point - self.parent_origin, force)
        return np.concatenate([np.einsum("nji,nj->ni", R, force),
                               np.einsum("nji,nj->ni", R, moment)], axis=1)


def _rotation(transform) -> np.ndarray:
    R = transform.R()
    return np.array([[R.get(i, j) for j in range(3)] for i in range(3)])


def _position(transform) -> np.ndarray:
    p = transform.p()
    return np.array([p.get(i) for i in range(3)])


def joint_reactions(osim_file: Path, times: np.ndarray, q: np.ndarray, qd: np.ndarray,
                    qdd: np.ndarray, coordinates: list[str], joints: list[str],
                    workdir: Path, loads_xml: Path | None = None) -> dict[str, Reaction]:
    """Run OpenSim's inverse dynamics and JointReaction on a motion.

    Args:
        osim_file: The exported model (with CoordinateActuators ``<c>_actuator``).
        times: Sample times [s], shape (N,).
        q, qd, qdd: Motion of ``coordinates``, each shape (N, n).
        coordinates: Coordinate names (= fictload's real joint names), length n.
        joints: Joints whose reactions to report.
        workdir: Folder for the states, controls, setup and results files.
        loads_xml: ExternalLoads file, or ``None``.
    """
    import opensim as osim

    model = osim.Model(str(osim_file))
    if loads_xml is not None:
        model.addModelComponent(osim.ExternalLoads(str(loads_xml), True))
    state = model.initSystem()
    coordset = model.getCoordinateSet()
    coords = [coordset.get(name) for name in coordinates]
    # Mobility index of each coordinate: the U slot its speed occupies.
    u_index = []
    for c in coords:
        for other in coords:
            other.setSpeedValue(state, 0.0)
        c.setSpeedValue(state, 1.0)
        u = state.getU()
        u_index.append(int(np.argmax([abs(u.get(i)) for i in range(u.size())])))
    solver = osim.InverseDynamicsSolver(model)
    tau = np.empty_like(q)
    for k, t in enumerate(times):
        state.setTime(float(t))
        for i, c in enumerate(coords):
            c.setValue(state, float(q[k, i]), False)
            c.setSpeedValue(state, float(qd[k, i]))
        model.realizeVelocity(state)
        udot = osim.Vector(state.getNU(), 0.0)
        for i, slot in enumerate(u_index):
            udot.set(slot, float(qdd[k, i]))
        forces = solver.solve(state, udot)
        tau[k] = [forces.get(slot) for slot in u_index]
    paths = [c.getAbsolutePathString() for c in coords]
    states_file, controls_file = workdir / "states.sto", workdir / "controls.sto"
    write_storage(states_file, {"time": times, **{f"{p}/value": q[:, i] for i, p
                                                  in enumerate(paths)},
                                **{f"{p}/speed": qd[:, i] for i, p in enumerate(paths)}},
                  "states")
    write_storage(controls_file, {"time": times, **{f"{c}_actuator": tau[:, i]
                                                    for i, c in enumerate(coordinates)}},
                  "controls")
    setup = workdir / "analyze_setup.xml"
    setup.write_text(analyze_setup(osim_file, states_file, controls_file, joints, workdir,
                                   times, loads_xml))
    osim.AnalyzeTool(str(setup)).run()
    _, labels, data = read_storage(workdir / "jr_JointReaction_ReactionLoads.sto")
    if data.shape[0] != len(times) or not np.allclose(data[:, 0], times, rtol=0, atol=1e-12):
        raise AssertionError(f"JointReaction reported {data.shape[0]} rows for "
                             f"{len(times)} states")
    out = {}
    jointset = model.getJointSet()
    for name in joints:
        joint = jointset.get(name)
        body = joint.getChildFrame().findBaseFrame().getName()  # labels name the body
        cols = [labels.index(f"{name}_on_{body}_in_ground_{c}")
                for c in ("fx", "fy", "fz", "mx", "my", "mz", "px", "py", "pz")]
        slider = joint.getConcreteClassName() == "SliderJoint"
        child, parent, origin = [], [], []
        for k, t in enumerate(times):
            state.setTime(float(t))
            for i, c in enumerate(coords):
                c.setValue(state, float(q[k, i]), False)
            model.realizePosition(state)
            Rc = _rotation(joint.getChildFrame().getTransformInGround(state))
            Xp = joint.getParentFrame().getTransformInGround(state)
            Rp = _rotation(Xp)
            if slider:  # the slider's frames are J turned by Ry(-pi/2)
                Rc, Rp = Rc @ _SLIDER_FRAME.T, Rp @ _SLIDER_FRAME.T
            child.append(Rc)
            parent.append(Rp)
            origin.append(_position(Xp))
        values = data[:, cols]
        out[name] = Reaction(values[:, :6], values[:, 6:], np.array(child), np.array(parent),
                             np.array(origin))
    return out


def analyze_setup(osim_file: Path, states: Path, controls: Path, joints: list[str],
                  results: Path, times: np.ndarray, loads_xml: Path | None) -> str:
    """AnalyzeTool setup XML: JointReaction of ``joints``, on the child, in ground, all
    digits in the results."""
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40600">
  <AnalyzeTool name="jr">
    <model_file>{osim_file}</model_file>
    <replace_force_set>false</replace_force_set>
    <results_directory>{results}</results_directory>
    <output_precision>20</output_precision>
    <initial_time>{float(times[0])!r}</initial_time>
    <final_time>{float(times[-1])!r}</final_time>
    <solve_for_equilibrium_for_auxiliary_states>false</solve_for_equilibrium_for_auxiliary_states>
    <AnalysisSet name="Analyses">
      <objects>
        <JointReaction name="JointReaction">
          <on>true</on>
          <step_interval>1</step_interval>
          <in_degrees>false</in_degrees>
          <joint_names>{' '.join(joints)}</joint_names>
          <apply_on_bodies>child</apply_on_bodies>
          <express_in_frame>ground</express_in_frame>
        </JointReaction>
      </objects>
    </AnalysisSet>
    <ControllerSet name="Controllers">
      <objects>
        <ControlSetController name="id_controls">
          <controls_file>{controls}</controls_file>
        </ControlSetController>
      </objects>
    </ControllerSet>
    <external_loads_file>{loads_xml or ''}</external_loads_file>
    <states_file>{states}</states_file>
  </AnalyzeTool>
</OpenSimDocument>
"""


def model_summary(osim_file: Path) -> dict:
    """Coordinates ``(name, range min, range max)``, total mass [kg] and gravity [m/s^2]
    of a model as OpenSim reads it, after ``initSystem()``."""
    import opensim as osim

    model = osim.Model(str(osim_file))
    model.initSystem()
    coordinates = model.getCoordinateSet()
    bodies = model.getBodySet()
    g = model.getGravity()
    return {"coordinates": [(coordinates.get(i).getName(), coordinates.get(i).getRangeMin(),
                             coordinates.get(i).getRangeMax())
                            for i in range(coordinates.getSize())],
            "mass": sum(bodies.get(i).getMass() for i in range(bodies.getSize())),
            "gravity": [g.get(i) for i in range(3)]}


def _matrix(rotation) -> np.ndarray:
    return np.array([[rotation.get(i, j) for j in range(3)] for i in range(3)])


def offset_rotations(angles: list[tuple[float, float, float]]) -> list[np.ndarray]:
    """The rotation OpenSim makes of each ``orientation`` of a PhysicalOffsetFrame."""
    import opensim as osim

    out = []
    for a in angles:
        frame = osim.PhysicalOffsetFrame()
        frame.set_orientation(osim.Vec3(*a))
        frame.finalizeFromProperties()  # the offset transform is made from the property
        out.append(_matrix(frame.getOffsetTransform().R()))
    return out


def visual_frames(osim_file: Path, values: dict[str, float]) -> dict[str, tuple]:
    """Ground pose ``(R (3, 3), p (3,), geometry class)`` of every visual offset frame
    (``/bodyset/<link>/<link>_visual_<k>``) at the given coordinate values."""
    import opensim as osim

    model = osim.Model(str(osim_file))
    state = model.initSystem()
    for name, value in values.items():
        model.getCoordinateSet().get(name).setValue(state, float(value), False)
    model.realizePosition(state)
    out = {}
    for frame in model.getComponentsList():
        if frame.getConcreteClassName() != "PhysicalOffsetFrame" or \
                "_visual_" not in frame.getName():
            continue
        frame = osim.PhysicalOffsetFrame.safeDownCast(frame)
        X = frame.getTransformInGround(state)
        out[frame.getAbsolutePathString()] = (
            _matrix(X.R()), np.array([X.p().get(i) for i in range(3)]),
            frame.get_attached_geometry(0).getConcreteClassName())
    return out


def read_table(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, dict[str, str]]:
    """``opensim.TimeSeriesTable(path)``: labels, times (N,), values (N, m), and the
    metadata keys ``inDegrees`` (when present)."""
    import opensim as osim

    table = osim.TimeSeriesTable(str(path))
    meta = {}
    if table.hasTableMetaDataKey("inDegrees"):
        meta["inDegrees"] = table.getTableMetaDataAsString("inDegrees")
    return (list(table.getColumnLabels()), np.array(table.getIndependentColumn()),
            table.getMatrix().to_numpy(), meta)


def write_mot(path: Path, labels: list[str], times: np.ndarray, values: np.ndarray) -> None:
    """A ``.mot`` in degrees written by OpenSim's own ``STOFileAdapter``."""
    import opensim as osim

    table = osim.TimeSeriesTable()
    table.setColumnLabels(labels)
    for t, row in zip(times, values, strict=True):
        table.appendRow(float(t), osim.RowVector(np.asarray(row, dtype=float).tolist()))
    table.addTableMetaDataString("inDegrees", "yes")
    osim.STOFileAdapter.write(table, str(path))
