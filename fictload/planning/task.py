"""Motion-planning task files (YAML): what to plan, validated against the model.

A task names a model (DH table or URDF), optional fictitious joints, the duration and
time samples, the B-spline, the cost, the end-effector path and tolerance, external
loads and torque limits. :func:`load_task` validates it and raises
:class:`~fictload.exceptions.TaskError` naming the file and the field; links and joints
are checked against the model in :mod:`fictload.planning.planner`.

Paths in the task file are relative to the task file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import (
    ConversionError,
    ExtensionError,
    FictloadError,
    FileError,
    MissingFileError,
    ModelError,
    TableError,
    TaskError,
    did_you_mean,
)
from ..files import read_structured_file
from ..mechanics.loads import ExternalLoad
from ..names import resolve_model, resolve_task
from ..robot.fictitious import FictitiousRequest, request_from_dict
from ..robot.loading import load_models
from ..robot.model import RobotModel

TIMINGS = ("quintic", "cubic", "linear", "free")
QUADRATURES = ("trapezoid", "simpson")
COSTS = ("energy", "metabolic")
SOLVERS = ("sqp", "slsqp", "ipopt")
HESSIANS = ("gauss_newton", "bfgs")
# Upper bounds that keep a typo (samples: 41000000) from exhausting memory.
MAX_SAMPLES = 100_000
MAX_CONTROL_POINTS = 1_000
MAX_DEGREE = 15
MAX_ITERATIONS = 1_000_000


def task_error(source: Any, fld: str, reason: str) -> TaskError:
    """``<task file>: field '<fld>': <reason>``, with ``source`` and ``field`` set."""
    return TaskError(f"{source}: field '{fld}': {reason}", source=str(source), field=fld)


@dataclass(frozen=True, eq=False)
class Path3D:
    """End-effector path: a polyline through ``points`` with a timing law.

    Attributes:
        points: Waypoints in the world frame [m], shape (m, 3), m >= 2 (a line: 2).
        timing: ``quintic`` | ``cubic`` | ``linear`` (progress s(u) along the polyline's
            length, u = t / duration) or ``free`` (only the distance to the polyline is
            bounded; the first and last points are fixed at t = 0 and t = duration).
        tolerance: Allowed distance epsilon [m] (eq. 16).
    """

    points: np.ndarray
    timing: str = "quintic"
    tolerance: float = 1e-3

    @property
    def lengths(self) -> np.ndarray:
        """Cumulative arc length at each waypoint [m], shape (m,)."""
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(seg)])

    def progress(self, u: np.ndarray) -> np.ndarray:
        """Timing law s(u) in [0, 1] for u in [0, 1] (``free`` uses quintic as a guess)."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        if self.timing == "linear":
            return u
        if self.timing == "cubic":
            return 3 * u**2 - 2 * u**3
        return 10 * u**3 - 15 * u**4 + 6 * u**5

    def at(self, u: np.ndarray) -> np.ndarray:
        """Path points at normalised times u (N,), shape (N, 3)."""
        arc = self.lengths
        s = self.progress(u) * arc[-1]
        return np.stack([np.interp(s, arc, self.points[:, k]) for k in range(3)], axis=1)


@dataclass(frozen=True)
class Orientation:
    """Keep an axis of the end-effector frame along a world direction (paper 4.3 (3)).

    Attributes:
        axis: ``x`` | ``y`` | ``z`` axis of the end-effector link frame.
        direction: World direction (unit), shape (3,).
        tolerance: Allowed angle between them [rad].
    """

    direction: tuple[float, float, float]
    axis: str = "z"
    tolerance: float = 0.01


@dataclass(frozen=True)
class MetabolicCost:
    """Eq. 12: integral of sum |tau q'| + h_i |tau| + basal, with |x| ~ sqrt(x^2 + s^2).

    Attributes:
        maintenance_heat: h_i per real joint [1/s... dimensionless rate per N m], or
            ``None`` for ``scale / effort_i`` (the paper: h inversely proportional to the
            torque limit).
        scale: Numerator of the default h_i = scale / effort_i [W / (N m) * N m].
        basal: Basal metabolic rate B' [W] (a constant: it does not change the optimum).
        smoothing: s of the smoothed absolute value [W or N m].
    """

    maintenance_heat: tuple[float, ...] | None = None
    scale: float = 1.0
    basal: float = 0.0
    smoothing: float = 1e-2


@dataclass(frozen=True)
class TorqueCurve:
    """Eq. 14 torque–speed curve of one actuator: the limit falls linearly with speed.

    ``tau_U(q') = stall * (1 - max(q', 0) / speed)`` and
    ``tau_L(q') = -stall * (1 - max(-q', 0) / speed)``: motoring quadrants lose torque,
    braking ones keep the stall torque.

    Attributes:
        stall: Torque at zero speed [N m].
        speed: No-load speed [rad/s].
    """

    stall: float
    speed: float


@dataclass(frozen=True)
class SolverOptions:
    """How to solve the transcribed problem.

    Attributes:
        name: ``sqp`` (ours, on ProxSuite QPs, the default), ``slsqp`` (SciPy's SLSQP,
            the baseline) or ``ipopt`` (through CasADi, optional). None is claimed to
            converge on every task: which one reaches ``optimal`` on which bundled task,
            and how fast, is measured in the benchmark record (benchmarks/planner.md).
        max_iter: Iteration limit.
        tolerance: KKT (optimality) tolerance, relative.
        feasibility: Constraint-violation tolerance (on scaled constraints).
        hessian: ``gauss_newton`` (energy cost only) or ``bfgs``.
    """

    name: str = "sqp"
    max_iter: int = 200
    tolerance: float = 1e-6
    feasibility: float = 1e-6
    hessian: str = "gauss_newton"


@dataclass(frozen=True, eq=False)
class Task:
    """A validated planning task.

    Attributes:
        model: Path of the DH table or URDF.
        fictitious: Fictitious-joint requests.
        duration: Duration [s].
        samples: Time samples (endpoints included).
        quadrature: ``trapezoid`` | ``simpson``.
        degree: B-spline degree.
        control_points: B-spline control points per joint.
        rest_to_rest: Zero joint velocity at both ends.
        cost: ``energy`` or ``metabolic``.
        metabolic: Parameters of the metabolic cost.
        end_effector: Link name of the end effector.
        point: Point on that link [m], shape (3,).
        path: End-effector path, or ``None``.
        orientation: Orientation constraint, or ``None``.
        loads: External loads.
        torque_limits: ``"model"``, per-joint values by name, or ``None`` (no limits).
        torque_curves: Torque–speed curves by joint name (override torque_limits).
        initial_guess: ``"auto"`` or ``{"start": q0, "end": q1}`` over real joints.
        constraint_load_limits: Per joint ``{"force": N, "moment": N m}`` magnitude bounds.
        constraint_load_weight: Per joint weight w [1/N^2 * N^2 s...] of ∫|F_J|^2 dt in
            the cost.
        gravity: Gravity in the world frame [m/s^2], overriding the model's (a DH table's
            ``gravity``, or Pinocchio's (0, 0, -9.81) for a URDF, which has none), or None.
        lock: URDF joints to lock at 0 (reduce the model).
        keep: Alternatively, the only URDF joints to keep (all others locked at 0).
        solver: Solver options.
        source: The task file.
    """

    model: Path
    duration: float
    samples: int = 41
    fictitious: tuple[FictitiousRequest, ...] = ()
    quadrature: str = "trapezoid"
    degree: int = 3
    control_points: int = 13
    rest_to_rest: bool = True
    cost: str = "energy"
    metabolic: MetabolicCost = field(default_factory=MetabolicCost)
    end_effector: str | None = None
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    path: Path3D | None = None
    orientation: Orientation | None = None
    loads: tuple[ExternalLoad, ...] = ()
    torque_limits: str | dict[str, float] | None = "model"
    torque_curves: dict[str, TorqueCurve] = field(default_factory=dict)
    initial_guess: str | dict[str, tuple[float, ...]] = "auto"
    constraint_load_limits: dict[str, dict[str, float]] = field(default_factory=dict)
    constraint_load_weight: dict[str, float] = field(default_factory=dict)
    gravity: tuple[float, float, float] | None = None
    lock: tuple[str, ...] = ()
    keep: tuple[str, ...] = ()
    solver: SolverOptions = field(default_factory=SolverOptions)
    source: Path | None = None

    def with_changes(self, **changes: Any) -> Task:
        """Copy with some fields changed."""
        return replace(self, **changes)


def default(cls: type, name: str) -> Any:
    """The default of dataclass field ``name``: the one place task defaults are written."""
    spec = next(f for f in fields(cls) if f.name == name)
    return spec.default_factory() if spec.default is MISSING else spec.default


_TASK_KEYS = {"model", "fictitious", "duration", "samples", "quadrature", "spline",
              "rest_to_rest", "cost", "end_effector", "path", "orientation", "loads",
              "torque_limits", "initial_guess", "solver", "constraint_load_limits",
              "constraint_load_weight", "lock", "keep", "gravity", "description"}


class _TaskReader:
    def __init__(self, source: str, base: Path) -> None:
        self.source = source
        self.base = base

    def fail(self, fld: str, reason: str) -> TaskError:
        return task_error(self.source, fld, reason)

    def keys(self, data: Any, allowed: set[str], fld: str) -> Mapping[str, Any]:
        if not isinstance(data, Mapping):
            raise self.fail(fld, f"expected a mapping, got {data!r}")
        for key in data:
            if key not in allowed:
                raise self.fail(f"{fld}.{key}" if fld else str(key),
                                f"unknown key{did_you_mean(str(key), sorted(allowed))}")
        return data

    def number(self, value: Any, fld: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or \
                not math.isfinite(value):
            raise self.fail(fld, f"expected a finite number, got {value!r}")
        if positive and value <= 0:
            raise self.fail(fld, f"expected a positive number, got {value}")
        return float(value)

    def boolean(self, value: Any, fld: str) -> bool:
        # bool("no") is True: a quoted or misspelt flag must not flip silently.
        if not isinstance(value, bool):
            raise self.fail(fld, f"expected true or false, got {value!r}")
        return value

    def text(self, value: Any, fld: str) -> str:
        if not isinstance(value, str):
            raise self.fail(fld, f"expected text, got {value!r}")
        return value

    def integer(self, value: Any, fld: str, minimum: int, maximum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or \
                not minimum <= value <= maximum:
            raise self.fail(fld, f"expected an integer from {minimum} to {maximum}, "
                                 f"got {value!r}")
        return value

    def vector(self, value: Any, fld: str, n: int = 3) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) != n:
            raise self.fail(fld, f"expected a list of {n} numbers, got {value!r}")
        return tuple(self.number(v, fld) for v in value)

    def choice(self, value: Any, options: Sequence[str], fld: str) -> str:
        if value not in options:
            raise self.fail(fld, f"expected one of {', '.join(options)}, got {value!r}"
                            f"{did_you_mean(str(value), options)}")
        return value

    def _model_path(self, text: str) -> Path:
        """A path relative to the task file, a bundled model's name or
        ``example-robot-data:<relative path>`` (:func:`fictload.names.resolve_model`)."""
        try:
            return resolve_model(text, self.base).resolve()
        except MissingFileError as exc:
            if exc.bundled is None:
                raise self.fail("model", f"{text!r}: {exc.reason}") from None
            # A task copied out of the package: say the line to write instead.
            raise self.fail("model", f"file not found: {text!r} (relative to {self.base}); the "
                                     f"bundled model of that name is '{exc.bundled}': write "
                                     f"'model: {exc.bundled}'") from None
        except ModelError as exc:
            raise self.fail("model", str(exc)) from None

    def path(self, data: Any) -> Path3D:
        d = self.keys(data, {"type", "from", "to", "points", "timing", "tolerance"}, "path")
        kind = self.choice(d.get("type", "line"), ("line", "waypoints"), "path.type")
        if kind == "line":
            for key in ("from", "to"):
                if key not in d:
                    raise self.fail(f"path.{key}", "required for a line path")
            points = np.array([self.vector(d["from"], "path.from"),
                               self.vector(d["to"], "path.to")])
        else:
            raw = d.get("points")
            if not isinstance(raw, list) or len(raw) < 2:
                raise self.fail("path.points", "expected a list of at least 2 points [x, y, z]")
            points = np.array([self.vector(p, f"path.points[{i}]") for i, p in enumerate(raw)])
        if np.linalg.norm(np.diff(points, axis=0), axis=1).min() <= 0:
            raise self.fail("path", "consecutive path points coincide")
        return Path3D(points=points,
                      timing=self.choice(d.get("timing", default(Path3D, "timing")), TIMINGS,
                                         "path.timing"),
                      tolerance=self.number(d.get("tolerance", default(Path3D, "tolerance")),
                                            "path.tolerance", True))

    def loads(self, data: Any) -> tuple[ExternalLoad, ...]:
        if not isinstance(data, list):
            raise self.fail("loads", "expected a list of loads")
        out = []
        for i, item in enumerate(data):
            fld = f"loads[{i}]"
            d = self.keys(item, {"link", "point", "force", "moment", "frame"}, fld)
            if "link" not in d or not isinstance(d["link"], str):
                raise self.fail(f"{fld}.link", "required: the link the load acts on")
            frame = self.choice(d.get("frame", "world"), ("world", "local"), f"{fld}.frame")
            out.append(ExternalLoad(d["link"],
                                    point=self.vector(d.get("point", [0, 0, 0]), f"{fld}.point"),
                                    force=self.vector(d.get("force", [0, 0, 0]), f"{fld}.force"),
                                    moment=self.vector(d.get("moment", [0, 0, 0]),
                                                       f"{fld}.moment"),
                                    expressed_in=frame))
        return tuple(out)

    def cost(self, data: Any) -> tuple[str, MetabolicCost]:
        if isinstance(data, str):
            return self.choice(data, COSTS, "cost"), MetabolicCost()
        d = self.keys(data, {"type", "maintenance_heat", "scale", "basal", "smoothing"}, "cost")
        kind = self.choice(d.get("type", default(Task, "cost")), COSTS, "cost.type")
        heat = d.get("maintenance_heat")
        if heat is not None:
            if not isinstance(heat, list):
                raise self.fail("cost.maintenance_heat", "expected a list, one per real joint")
            heat = tuple(self.number(h, "cost.maintenance_heat") for h in heat)
        return kind, MetabolicCost(
            maintenance_heat=heat,
            scale=self.number(d.get("scale", default(MetabolicCost, "scale")), "cost.scale",
                              True),
            basal=self.number(d.get("basal", default(MetabolicCost, "basal")), "cost.basal"),
            smoothing=self.number(d.get("smoothing", default(MetabolicCost, "smoothing")),
                                  "cost.smoothing", True))

    def torque_limits(self, data: Any, fld: str = "torque_limits"
                      ) -> tuple[Any, dict[str, TorqueCurve]]:
        if data is None or data == "none":
            return None, {}
        if data == "model":
            return "model", {}
        if isinstance(data, Mapping) and "curves" in data and fld == "torque_limits":
            d = self.keys(data, {"curves", "others"}, fld)
            curves = {}
            for name, c in self.keys(d["curves"], set(d["curves"]), f"{fld}.curves").items():
                cd = self.keys(c, {"stall", "speed"}, f"{fld}.curves.{name}")
                curves[str(name)] = TorqueCurve(
                    self.number(cd.get("stall"), f"{fld}.curves.{name}.stall", True),
                    self.number(cd.get("speed"), f"{fld}.curves.{name}.speed", True))
            # The joints without a curve: any of the other forms (not curves again).
            return self.torque_limits(d.get("others", "model"), f"{fld}.others")[0], curves
        if isinstance(data, Mapping):
            return {str(k): self.number(v, f"{fld}.{k}", True) for k, v in data.items()}, {}
        if isinstance(data, list):
            return [self.number(v, fld, True) for v in data], {}
        raise self.fail(fld, "expected model, none, a list, a mapping joint: limit, or "
                             "{curves: {joint: {stall, speed}}}")

    def task(self, data: Any) -> Task:
        d = self.keys(data, _TASK_KEYS, "")
        for key in ("model", "duration"):
            if key not in d:
                raise self.fail(key, "required")
        if not isinstance(d["model"], str):
            raise self.fail("model", "expected a file path")
        if d.get("description") is not None:
            self.text(d["description"], "description")
        model = self._model_path(d["model"])
        fict = d.get("fictitious") or []
        if not isinstance(fict, list):
            raise self.fail("fictitious", "expected a list of {at, components, frame}")
        requests = []
        for i, item in enumerate(fict):
            try:
                requests.append(request_from_dict(item, f"fictitious[{i}]"))
            except ExtensionError as exc:
                raise self.fail(f"fictitious[{i}]", str(exc)) from None
        spline = self.keys(d.get("spline", {}), {"degree", "control_points"}, "spline")
        degree = self.integer(spline.get("degree", default(Task, "degree")), "spline.degree",
                              1, MAX_DEGREE)
        rest = self.boolean(d.get("rest_to_rest", default(Task, "rest_to_rest")),
                            "rest_to_rest")
        # Rest-to-rest ties P1 to P0 and P_{n-2} to P_{n-1}: fewer than 4 leave nothing.
        ncp = self.integer(spline.get("control_points", default(Task, "control_points")),
                           "spline.control_points", max(degree + 1, 4 if rest else 0),
                           MAX_CONTROL_POINTS)
        samples = self.integer(d.get("samples", default(Task, "samples")), "samples", 3,
                               MAX_SAMPLES)
        quad = self.choice(d.get("quadrature", default(Task, "quadrature")), QUADRATURES,
                           "quadrature")
        if quad == "simpson" and samples % 2 == 0:
            raise self.fail("samples", f"simpson quadrature needs an odd number, got {samples}")
        cost, metabolic = self.cost(d.get("cost", default(Task, "cost")))
        ee = d.get("end_effector")
        ee_link, point = None, (0.0, 0.0, 0.0)
        if ee is not None:
            e = self.keys(ee, {"link", "point"}, "end_effector")
            if not isinstance(e.get("link"), str):
                raise self.fail("end_effector.link", "required: a link name")
            ee_link = e["link"]
            point = self.vector(e.get("point", [0, 0, 0]), "end_effector.point")
        path = self.path(d["path"]) if d.get("path") is not None else None
        if path is not None and ee_link is None:
            raise self.fail("end_effector", "required when a path is given")
        orientation = None
        if d.get("orientation") is not None:
            o = self.keys(d["orientation"], {"axis", "direction", "tolerance"}, "orientation")
            direction = np.array(self.vector(o.get("direction"), "orientation.direction"))
            if np.linalg.norm(direction) == 0:
                raise self.fail("orientation.direction", "must be non-zero")
            direction /= np.linalg.norm(direction)
            orientation = Orientation(
                direction=tuple(float(x) for x in direction),
                axis=self.choice(o.get("axis", default(Orientation, "axis")), ("x", "y", "z"),
                                 "orientation.axis"),
                tolerance=self.number(o.get("tolerance", default(Orientation, "tolerance")),
                                      "orientation.tolerance", True))
        limits, curves = self.torque_limits(d.get("torque_limits",
                                                  default(Task, "torque_limits")))
        guess = d.get("initial_guess", default(Task, "initial_guess"))
        if guess != "auto":
            g = self.keys(guess, {"start", "end"}, "initial_guess")
            guess = {}
            for key in ("start", "end"):
                if not isinstance(g.get(key), list):
                    raise self.fail(f"initial_guess.{key}", "expected a list of joint values")
                guess[key] = tuple(self.number(v, f"initial_guess.{key}") for v in g[key])
        solver = self.keys(d.get("solver", {}), {"name", "max_iter", "tolerance",
                                                 "feasibility", "hessian"}, "solver")
        options = SolverOptions(
            name=self.choice(solver.get("name", default(SolverOptions, "name")), SOLVERS,
                             "solver.name"),
            max_iter=self.integer(solver.get("max_iter", default(SolverOptions, "max_iter")),
                                  "solver.max_iter", 1, MAX_ITERATIONS),
            tolerance=self.number(solver.get("tolerance", default(SolverOptions, "tolerance")),
                                  "solver.tolerance", True),
            feasibility=self.number(solver.get("feasibility",
                                               default(SolverOptions, "feasibility")),
                                    "solver.feasibility", True),
            hessian=self.choice(solver.get("hessian", default(SolverOptions, "hessian")),
                                HESSIANS, "solver.hessian"))
        cl_limits = {}
        for joint, spec in self.keys(d.get("constraint_load_limits", {}),
                                     set(d.get("constraint_load_limits", {}) or {}),
                                     "constraint_load_limits").items():
            s = self.keys(spec, {"force", "moment"}, f"constraint_load_limits.{joint}")
            cl_limits[str(joint)] = {k: self.number(v, f"constraint_load_limits.{joint}.{k}",
                                                    True) for k, v in s.items()}
        cl_weight = {str(j): self.number(w, f"constraint_load_weight.{j}", True)
                     for j, w in self.keys(d.get("constraint_load_weight", {}),
                                           set(d.get("constraint_load_weight", {}) or {}),
                                           "constraint_load_weight").items()}
        lock, keep = d.get("lock", []), d.get("keep", [])
        for fld, names in (("lock", lock), ("keep", keep)):
            if not isinstance(names, list) or not all(isinstance(x, str) for x in names):
                raise self.fail(fld, "expected a list of joint names")
        if lock and keep:
            raise self.fail("keep", "give either lock or keep, not both")
        return Task(
            model=model, duration=self.number(d["duration"], "duration", True),
            samples=samples, fictitious=tuple(requests), quadrature=quad, degree=degree,
            control_points=ncp,
            rest_to_rest=rest, cost=cost, metabolic=metabolic,
            end_effector=ee_link, point=point, path=path, orientation=orientation,
            loads=self.loads(d.get("loads", [])), torque_limits=limits, torque_curves=curves,
            initial_guess=guess, constraint_load_limits=cl_limits,
            constraint_load_weight=cl_weight, lock=tuple(lock), keep=tuple(keep), solver=options,
            gravity=(self.vector(d["gravity"], "gravity") if d.get("gravity") is not None
                     else None),
            source=Path(self.source))


def task_from_dict(data: Mapping[str, Any], base: Path = Path("."),
                   source: str = "<task>") -> Task:
    """Validate a parsed task mapping (paths relative to ``base``)."""
    try:
        return _TaskReader(source, base).task(data)
    except ValueError as exc:  # ExternalLoad validation
        raise TaskError(f"{source}: field 'loads': {exc}", source=source,
                        field="loads") from None


def load_task(path: str | Path) -> Task:
    """Load and validate a task file, or a bundled task by name.

    Args:
        path: A task file, or a bundled task's name (``planar3r_pull_1N_fict``; see
            :func:`fictload.names.resolve_task`).

    Raises:
        TaskError: Missing file (neither a file nor a bundled name), bad syntax, unknown or
            mistyped fields.
    """
    try:
        path = resolve_task(path)
        data = read_structured_file(path)
    except FileError as exc:
        raise TaskError(str(exc), source=exc.source) from None
    return task_from_dict(data, path.parent, str(path))


def task_models(task: Task) -> tuple[RobotModel, RobotModel]:
    """(model with the task's fictitious joints, model without) for a task, with the
    task's gravity if it sets one (see :func:`fictload.robot.loading.load_models`).

    Raises:
        TaskError: The model file is invalid, or a joint named in ``fictitious``,
            ``lock``, ``keep``, ``constraint_load_limits`` or ``constraint_load_weight``
            is not in it (or has no fictitious rows of the needed kind); the message
            names the task file and the field, with a did-you-mean.
    """
    if (task.lock or task.keep) and task.model.suffix.lower() != ".urdf":
        raise task_error(task.source, "lock" if task.lock else "keep",
                         "only URDF models can be reduced")
    try:
        models = load_models(task.model, task.fictitious, lock=task.lock, keep=task.keep,
                             gravity=task.gravity)
    except (TableError, ConversionError) as exc:
        raise task_error(task.source, "model", str(exc)) from None
    except (ExtensionError, ModelError) as exc:
        raise _name_error(task, exc) from None
    check_constraint_load_fields(task, models[0])
    return models


def _name_error(task: Task, exc: FictloadError) -> TaskError:
    """The task field behind a failed request / lock / keep, found on the bare model."""
    try:
        names = load_models(task.model)[1].names
    except FictloadError:  # pragma: no cover - the same file just loaded up to the request
        return task_error(task.source, "fictitious", str(exc))
    for fld, wanted in (("fictitious", [r.at for r in task.fictitious]),
                        ("lock", task.lock), ("keep", task.keep)):
        for i, name in enumerate(wanted):
            if name not in names:
                return task_error(task.source, f"{fld}[{i}]",
                                  f"no joint '{name}' in {task.model.name}"
                                  f"{did_you_mean(name, names)}")
    fld = "fictitious" if isinstance(exc, ExtensionError) else ("lock" if task.lock else "keep")
    return task_error(task.source, fld, str(exc))


def check_constraint_load_fields(task: Task, robot: RobotModel) -> None:
    """Constraint-load bounds and weights need fictitious rows of their kind at the joint.

    Raises:
        TaskError: Naming the task file and the field.
    """
    wanted = [(f"constraint_load_limits.{joint}.{kind}", joint, kind)
              for joint, spec in task.constraint_load_limits.items() for kind in spec]
    wanted += [(f"constraint_load_weight.{joint}", joint, "force")
               for joint in task.constraint_load_weight]
    for fld, joint, kind in wanted:
        site = robot.sites.get(joint)
        prefix = kind[0]
        if site is None or not any(r.component.startswith(prefix) for r in site.rows):
            where = (f"joint {joint} has fictitious joints for "
                     f"{', '.join(r.component for r in site.rows)} only" if site is not None
                     and site.rows else f"joint {joint} has no fictitious joints")
            if joint not in robot.names:
                where = f"no joint '{joint}' in the model{did_you_mean(joint, robot.names)}"
            raise task_error(task.source, fld,
                             f"a constraint-load {kind} needs fictitious joints with "
                             f"{prefix}x/{prefix}y/{prefix}z components at {joint}, but {where}; "
                             "add "
                             f"{{at: {joint}}} under 'fictitious'")
