"""Joint constraint loads along a recorded motion (``fictload loads``), like OpenSim's
JointReaction analysis: the motion is given, not planned.

The motion is an OpenSim ``.mot`` / ``.sto`` file (:mod:`fictload.planning.storage`:
coordinates by name, ``inDegrees`` honoured) or a CSV file (lines starting with ``#`` are
comments): a column ``t`` [s] and
one column per real joint, named
``<joint>`` or ``q:<joint>`` [rad or m]; optionally ``qd:<joint>`` [rad/s or m/s] and
``qdd:<joint>`` [rad/s^2 or m/s^2] for every joint (all or none). Extra columns are
ignored, so a ``trajectory.csv`` of ``fictload plan`` is a valid motion file.

Derivatives:

* **given**: each joint is the piecewise quintic Hermite polynomial through the samples'
  (q, q', q'') (SciPy's ``BPoly.from_derivatives``), so the loads at the sample times are
  exactly those of the given states;
* **absent**: each joint is a quintic smoothing spline with a penalty on the third
  derivative, the smoothing chosen by generalised cross-validation unless the user sets it
  (``--smoothing``), as Woltring's GCVSPL does for motion capture
  (:mod:`fictload.planning.smoothing`). Velocities and accelerations are its derivatives.

The loads are those of :mod:`fictload.mechanics.constraints` (fictitious joints on the
extended model; full wrench, split by source), the torques those of the inverse dynamics,
and :meth:`MotionLoads.verify` runs the independent checks of
:mod:`fictload.mechanics.verify` on the same motion.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import BPoly

from ..exceptions import UsageError
from ..mechanics.constraints import ConstraintLoadSolver, JointLoads
from ..mechanics.dynamics import InverseDynamics
from ..mechanics.loads import ExternalLoad
from ..mechanics.verify import Check, Verifier, embed
from ..robot.model import RobotModel
from .smoothing import smoothing_splines
from .storage import is_storage, read_storage_motion


@dataclass(frozen=True, eq=False)
class RecordedMotion:
    """Joint values over time as read from a file.

    Attributes:
        times: Sample times [s], strictly increasing, shape (N,).
        q: Joint values [rad or m], shape (N, n), real joints in model order.
        qd: Velocities, shape (N, n), or ``None`` when the file has none.
        qdd: Accelerations, shape (N, n), or ``None``.
        joints: Real joint names, length n.
        source: The file.
    """

    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None
    qdd: np.ndarray | None
    joints: tuple[str, ...]
    source: str = "<motion>"

    def profiles(self, smoothing: float | None = None) -> JointProfiles:
        """Continuous joint profiles: Hermite through given derivatives, else smoothed
        (``smoothing`` [s^5]; ``None``: chosen by cross-validation)."""
        t = self.times
        if self.qd is not None and self.qdd is not None:
            pieces = [BPoly.from_derivatives(t, np.column_stack(
                [self.q[:, i], self.qd[:, i], self.qdd[:, i]])) for i in range(self.q.shape[1])]
            return JointProfiles(pieces, "quintic Hermite through the given q, q', q''")
        if smoothing is not None and smoothing < 0:
            raise UsageError(f"{self.source}: the smoothing must be >= 0, got {smoothing}")
        if len(t) < 6:
            raise UsageError(f"{self.source}: a quintic spline needs at least 6 samples, "
                             f"got {len(t)}")
        pieces, used = smoothing_splines(t, self.q, smoothing)
        how = "set" if smoothing is not None else "by GCV"
        return JointProfiles(pieces, f"quintic smoothing spline, smoothing {how}: "
                             + ", ".join(f"{j} {lam:.3g}" for j, lam
                                         in zip(self.joints, used, strict=True)) + " s^5")


@dataclass(frozen=True, eq=False)
class JointProfiles:
    """Per-joint piecewise polynomials: t (N,) [s] -> q, q', q'' each (N, n)."""

    pieces: list
    method: str

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        return tuple(np.column_stack([p.derivative(k)(t) if k else p(t) for p in self.pieces])
                     for k in range(3))


def revolute_mask(robot: RobotModel, joints: tuple[str, ...] | list[str]) -> list[bool]:
    """For each named joint of ``robot``, whether it turns (not slides), length n."""
    def turns(name: str) -> bool:
        kind = robot.model.joints[robot.model.getJointId(name)].shortname()
        return not (kind.startswith("JointModelP") and not kind.startswith("JointModelPlanar"))

    return [turns(j) for j in joints]


def read_motion(path: str | Path, joints: tuple[str, ...] | list[str],
                rotational: list[bool] | None = None) -> RecordedMotion:
    """Read a motion for the given real joints: a CSV (see the module docstring) or an
    OpenSim ``.mot`` / ``.sto`` (:mod:`fictload.planning.storage`).

    Args:
        path: The file.
        joints: Real joint names, length n.
        rotational: Storage files only: which joints are revolute (converted from degrees
            when the file is ``inDegrees=yes``); ``None``: all of them.

    Raises:
        UsageError: Missing file or column, non-numeric value, times not increasing, a
            Storage coordinate that is no joint of the model.
    """
    path = Path(path)
    if is_storage(path):
        times, q = read_storage_motion(path, joints, rotational or [True] * len(joints))
        _check_times(path, times)
        if not np.all(np.isfinite(q)):
            raise UsageError(f"{path}: the table has non-finite values")
        return RecordedMotion(times, q, None, None, tuple(joints), str(path))
    try:
        with path.open(newline="") as handle:
            rows = list(csv.reader(line for line in handle if not line.startswith("#")))
    except OSError as exc:
        raise UsageError(f"{path}: cannot read ({exc.strerror})") from None
    if len(rows) < 3:
        raise UsageError(f"{path}: needs a header and at least two rows")
    header = [h.strip() for h in rows[0]]
    try:
        data = np.array([[float(v) for v in row] for row in rows[1:] if row], dtype=float)
    except ValueError as exc:
        raise UsageError(f"{path}: not a numeric table ({exc})") from None
    if data.shape[1] != len(header):
        raise UsageError(f"{path}: {data.shape[1]} values per row, {len(header)} columns")

    def column(names: list[str], what: str, required: bool = True) -> np.ndarray | None:
        for name in names:
            if name in header:
                return data[:, header.index(name)]
        if required:
            raise UsageError(f"{path}: no column {' or '.join(names)} ({what})")
        return None

    times = column(["t"], "time [s]")
    _check_times(path, times)
    q = np.column_stack([column([j, f"q:{j}"], f"joint {j} [rad or m]") for j in joints])
    rates = [[column([f"{key}:{j}"], key, required=False) for j in joints]
             for key in ("qd", "qdd")]
    given = [all(c is not None for c in r) for r in rates]
    partial = [any(c is not None for c in r) and not g for r, g in zip(rates, given,
                                                                      strict=True)]
    if any(partial) or given[0] != given[1]:
        raise UsageError(f"{path}: give qd:<joint> and qdd:<joint> for every joint, or none")
    qd, qdd = (np.column_stack(r) if given[0] else None for r in rates)
    if not np.all(np.isfinite(data)):
        raise UsageError(f"{path}: the table has non-finite values")
    return RecordedMotion(times, q, qd, qdd, tuple(joints), str(path))


def _check_times(path: Path, times: np.ndarray) -> None:
    if np.any(np.diff(times) <= 0):
        k = int(np.flatnonzero(np.diff(times) <= 0)[0])
        raise UsageError(f"{path}: times must increase: sample {k + 2} (t = {times[k + 1]:g}) "
                         f"does not come after sample {k + 1} (t = {times[k]:g})")


def read_loads(path: str | Path) -> tuple[ExternalLoad, ...]:
    """External loads from YAML: ``loads: [...]`` as in a task file, or the bare list."""
    from ..files import read_structured_file
    from .task import _TaskReader

    path = Path(path)
    try:
        data = read_structured_file(path)
    except Exception as exc:  # TableError carries the file and the reason
        raise UsageError(str(exc)) from None
    if isinstance(data, dict):
        data = data.get("loads", [])
    try:
        return _TaskReader(str(path), path.parent).loads(data)
    except ValueError as exc:
        raise UsageError(f"{path}: {exc}") from None


@dataclass(frozen=True, eq=False)
class MotionLoads:
    """Loads along a recorded motion: the inverse dynamics of a given motion.

    Attributes:
        robot: Extended model (fictitious joints where loads are measured).
        original: The model without fictitious joints (for :meth:`verify`).
        loads: External loads.
        recording: The motion as read.
        profiles: Continuous joint profiles used for every evaluation.
        end_effector: Frame and point drawn as the end effector, or ``None``.
    """

    robot: RobotModel
    original: RobotModel
    loads: tuple[ExternalLoad, ...]
    recording: RecordedMotion
    profiles: JointProfiles
    end_effector: tuple[str, tuple[float, float, float]] | None = None
    status: str = field(default="recorded motion")

    @property
    def times(self) -> np.ndarray:
        """The recorded sample times [s], shape (N,)."""
        return self.recording.times

    @property
    def duration(self) -> float:
        """Length of the recording [s] (the time axis starts at its first sample)."""
        return float(self.times[-1] - self.times[0])

    def motion(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' of every joint of :attr:`robot` at ``times`` [s], each (N, nv)."""
        return tuple(embed(self.robot, x) for x in self.profiles(times))

    def torques(self, times: np.ndarray) -> np.ndarray:
        """Actuator torques (fictitious: constraint loads) at ``times``, (N, nv)."""
        dyn = InverseDynamics(self.robot.model, self.loads, self.robot.joint_terms)
        return dyn.torques(*self.motion(times))

    def constraint_loads(self, times: np.ndarray) -> dict[str, JointLoads]:
        """Constraint loads of the fictitious joints at ``times``."""
        return ConstraintLoadSolver(self.robot, self.loads).solve(*self.motion(times))

    def verify(self, samples: int = 41, replay: bool = True) -> list[Check]:
        """The independent checks of :mod:`fictload.mechanics.verify` on this motion."""
        t0 = float(self.times[0])

        def motion(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return self.profiles(np.asarray(t) + t0)

        return Verifier(self.original, self.robot, self.loads).run(
            motion, self.duration, samples, replay=replay)


def check_limits(recording: RecordedMotion, robot: RobotModel, strict: bool = False) -> list[str]:
    """Recorded joint values outside the model's joint limits, one message per joint.

    A column in degrees (80 "rad" against a +-pi limit) or of another joint is the usual
    cause; the loads of such a motion are those of a posture the robot cannot take.

    Args:
        recording: The motion as read.
        robot: The model whose ``lower`` / ``upper`` limits [rad or m] apply.
        strict: Raise instead of warn.

    Returns:
        The messages, each also issued as a ``UserWarning`` (the CLI prints them as
        ``fictload: warning: ...``).

    Raises:
        UsageError: ``strict`` and a value is outside its limits (the first such joint).
    """
    import warnings

    from ..robot.report import joint_unit

    messages = []
    for i, joint in enumerate(recording.joints):
        k = robot.names.index(joint)
        lower, upper = float(robot.lower[k]), float(robot.upper[k])
        q = recording.q[:, i]
        slack = 1e-9 * max(1.0, abs(lower), abs(upper))
        beyond = np.maximum(lower - slack - q, q - upper - slack)
        outside = np.flatnonzero(beyond > 0)
        if not len(outside):
            continue
        worst = int(outside[np.argmax(beyond[outside])])
        unit = joint_unit(robot.model, joint)
        hint = " (a column in degrees?)" if unit == "rad" and abs(q[worst]) > 2 * np.pi else ""
        messages.append(f"{recording.source}: joint {joint}: {q[worst]:.6g} {unit} at t = "
                        f"{recording.times[worst]:.6g} s is outside its limits [{lower:.6g}, "
                        f"{upper:.6g}] {unit} ({len(outside)} of {len(q)} samples outside)"
                        f"{hint}")
    if messages and strict:
        raise UsageError(messages[0] + "; --strict makes this an error")
    for message in messages:
        warnings.warn(message, UserWarning, stacklevel=2)
    return messages


def motion_loads(extended: RobotModel, original: RobotModel, recording: RecordedMotion,
                 loads: tuple[ExternalLoad, ...] = (),
                 smoothing: float | None = None, strict: bool = False) -> MotionLoads:
    """Loads along ``recording`` on the extended model (see the module docstring).

    A recorded value outside its joint's limits is a warning (:func:`check_limits`), an
    error with ``strict``.

    Raises:
        UsageError: No fictitious joints, a bad smoothing, or (``strict``) a value
            outside the joint limits.
    """
    if not extended.fictitious:
        raise UsageError("loads along a motion need fictitious joints (--fictitious JOINT)")
    check_limits(recording, extended, strict)
    tool = ("tool", (0.0, 0.0, 0.0)) if extended.model.existFrame("tool") else None
    return MotionLoads(extended, original, tuple(loads), recording,
                       recording.profiles(smoothing), tool)


def noisy_recording(times: np.ndarray, q: np.ndarray, noise: float,
                    seed: int = 0) -> np.ndarray:
    """``q`` (N, n) plus white Gaussian noise of standard deviation ``noise``, as a motion
    capture would record it (seeded: the bundled example is reproducible)."""
    rng = np.random.default_rng(seed)
    return q + rng.normal(0.0, noise, size=q.shape)


def write_motion_csv(path: str | Path, times: np.ndarray, q: np.ndarray,
                     joints: tuple[str, ...] | list[str], header: str = "") -> Path:
    """A motion file: ``t`` and ``q:<joint>`` columns, optional ``# ...`` header lines
    (which :func:`read_motion` skips)."""
    from ..files import write_text_atomic

    lines = [f"# {line}" for line in header.splitlines()]
    lines.append(",".join(["t", *(f"q:{j}" for j in joints)]))
    lines += [",".join([f"{t:.6f}", *(f"{v:.8f}" for v in row)])
              for t, row in zip(times, q, strict=True)]
    return write_text_atomic(Path(path), "\n".join(lines) + "\n")
