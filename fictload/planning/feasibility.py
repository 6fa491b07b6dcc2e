"""Phase-1 feasibility of the transcribed (dynamic) problem: the certificate behind
``infeasible``.

The static screen (:func:`fictload.planning.planner.analyse`) holds the arm still; the
problem the planner solves does not. Whether *that* problem has a solution is decided by a
phase-1 solve on the same transcription: over the control points ``x`` and one number
``t``,

    minimise t   s.t.   l_i - t <= c_i(x) <= u_i + t   for every inequality row i,
                        A x = b (rest-to-rest),   lb <= x <= ub (joint limits),   t >= 0,

with the rows in their scaled units (torque in fractions of its limit, path in units of
the tube's half-width, constraint loads as (|F| / bound)^2). Its optimum ``t*`` is the
smallest largest violation any motion near the start can reach. A converged phase-1
(KKT conditions met) with ``t*`` above the tolerance certifies that no motion *in the
neighbourhood it explored* meets the task; it is a local certificate, not a global proof
(a different basin could hold a feasible motion), and messages say so.

The geometric rows (:data:`HELD`: the path tube and the orientation cone) are held as
constraints, relaxed by half the tolerance (:data:`HELD_SHARE`), and ``t`` bounds the
others (torques, torque-speed curves, constraint loads): with one ``t`` for every row, a
constraint-load bound far below what the motion needs (the 3R 1 N task with
``|F_j3| <= 5 N``: ``t*`` ~ 384 in the squared scaled unit) let the phase-1 trade the load
against the path, 385 half-widths (0.2 m) off it, and SLSQP did not converge in 300
iterations; with the path held it converges. The claim is then: no motion near the
explored one has its geometric rows within half the tolerance and the others within it.
The planner's tolerance is ten times the solver's, so that still covers every motion the
solver counts feasible. (Relaxed by the whole tolerance, SLSQP left the path rows
1e-5 + 2e-11 off, and a feasible point failed the feasibility test.) Only when the
geometric rows cannot be held from the start (a path out of reach) does the phase-1 fall
back on one ``t`` for every row.

The rows that bind at the phase-1 optimum (nonzero multipliers) say where and why: joint,
constraint kind and time.

The phase-1 is solved with SciPy's SLSQP whichever back end plans the motion: its
subproblems are LP-like (a linear objective, no curvature in ``t``), which SLSQP's
least-squares QP handles and on which ProxSuite's working-set QPs were measured to stall
at their iteration cap.
"""

from __future__ import annotations

import dataclasses
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..solvers.problem import NLPProblem, SQPOptions, SQPResult
from ..solvers.slsqp import solve_slsqp
from .transcription import BIG, Transcription

#: Multipliers below this fraction of the largest count as not binding.
BINDING_SHARE = 1e-3
#: Constraint kinds held as constraints (near their bounds) rather than bounded by ``t``.
HELD = ("path", "orientation")
#: The held rows' relaxation, as a share of the tolerance.
HELD_SHARE = 0.5
#: Phase-1 results per transcription and start: the SQP's feasibility restoration and the
#: verdict stage ask for the same solve from the same point.
_MEMO: weakref.WeakKeyDictionary[Transcription, dict[tuple, Phase1Result]] = \
    weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class BindingRow:
    """One constraint row that binds at the phase-1 optimum.

    Attributes:
        kind: Constraint kind (``torque``, ``path``, ``constraint_force``, ...).
        joint: Joint name, or ``""`` for end-effector rows.
        time: Sample time [s].
        excess: How far the row is outside its bound there, in its natural unit: a
            fraction of the limit (torque, torque-speed, constraint loads), of the path
            tube's half-width (path) or of the orientation cone (orientation).
        weight: Its multiplier as a share of all binding multipliers (sums to 1).
    """

    kind: str
    joint: str
    time: float
    excess: float
    weight: float

    def label(self) -> str:
        """``torque j1`` / ``path``: the constraint, without the time."""
        return f"{self.kind} {self.joint}".strip()


@dataclass(frozen=True, eq=False)
class Phase1Result:
    """Outcome of :func:`phase1`.

    Attributes:
        value: ``t*``, the largest violation at the phase-1 point (0: feasible), in the
            rows' natural units: fractions of the limit (torques, constraint loads).
        converged: The phase-1 solve met its KKT conditions (``t*`` is a local optimum).
        tolerance: Violations up to this count as met (the task's feasibility tolerance).
        x: The phase-1 point (free control-point vector), shape (n,).
        binding: The binding rows, largest multiplier first.
        excess: Largest excess per constraint (``"torque j1"`` -> fraction), at ``x``; only
            constraints that are violated.
        iterations: Phase-1 iterations.
        wall_time: Phase-1 wall time [s].
        solver_message: What the phase-1 solver said.
        held: Constraint kinds held within :data:`HELD_SHARE` of the tolerance rather than
            bounded by ``t``.
        held_excess: Largest violation of a held row at ``x`` (scaled units).
        start: The start the phase-1 ran from (set by the verdict stage,
            :mod:`fictload.planning.verdict`).
        starts: How many starts' phase-1 solves this one is the best of.
        start_x: The point the phase-1 started from (free vector), shape (n,).
        original: Largest violation of the ``t`` rows at ``x`` in the transcription's
            own scaled units (constraint loads squared), for the feasibility test.
    """

    value: float
    converged: bool
    tolerance: float
    x: np.ndarray
    binding: tuple[BindingRow, ...]
    excess: dict[str, float]
    iterations: int
    wall_time: float
    solver_message: str
    held: tuple[str, ...] = ()
    held_excess: float = 0.0
    start: str = ""
    starts: int = 1
    start_x: np.ndarray | None = None
    original: float = 0.0

    @property
    def certified(self) -> bool:
        """A (local) certificate of infeasibility: converged with ``t*`` above tolerance."""
        return self.converged and self.value > self.tolerance

    @property
    def feasible(self) -> bool:
        """The phase-1 found a point meeting every constraint within tolerance."""
        return (self.value <= self.tolerance and self.held_excess <= self.tolerance
                and self.original <= self.tolerance)

    def where(self, rows: int = 3) -> str:
        """The binding constraints in words: ``torque j1 at t = 1.7, 1.9 s; ...``."""
        groups: dict[str, list[BindingRow]] = {}
        for row in self.binding:
            groups.setdefault(row.label(), []).append(row)
        parts = []
        for label, members in list(groups.items())[:rows]:
            stamps = sorted({m.time for m in members})
            times = ", ".join(f"{t:.3g}" for t in stamps[:6]) + (", ..." if len(stamps) > 6
                                                                 else "")
            worst = max(m.excess for m in members)
            parts.append(f"{label} ({100 * worst:.3g} % over, at t = {times} s)")
        return "; ".join(parts)

    def message(self) -> str:
        """One line for people."""
        if self.feasible:
            return (f"phase-1 found a motion meeting every constraint (largest violation "
                    f"{self.value:.2g} <= {self.tolerance:.2g})")
        kind = "converged" if self.converged else "not converged"
        held = (f" ({' and '.join(self.held)} held within half the tolerance)" if self.held
                else "")
        origin = f" from {self.start}" if self.start else ""
        if self.starts > 1:
            origin = (f" from each of {self.starts} starts (the least from {self.start})"
                      if self.start else f" from each of {self.starts} starts")
        text = (f"phase-1{origin} ({kind}, {self.iterations} iterations): the least largest "
                f"scaled violation reached{held} is {self.value:.3g}; binding: "
                f"{self.where()}")
        if self.certified:
            near = "the explored ones" if self.starts > 1 else "the explored one"
            text += (f"; a local certificate: no motion near {near} meets the task "
                     "(not a global proof)")
        return text

    def as_dict(self) -> dict[str, object]:
        """For ``summary.json``."""
        return {"value": self.value, "converged": self.converged, "certified": self.certified,
                "tolerance": self.tolerance, "iterations": self.iterations,
                "held": list(self.held), "start": self.start, "starts": self.starts,
                "wall_time_s": self.wall_time, "message": self.message(),
                "excess": self.excess,
                "binding": [{"kind": r.kind, "joint": r.joint or None, "time": r.time,
                             "excess": r.excess, "weight": r.weight} for r in self.binding]}


def _natural_excess(kind: str, scaled: np.ndarray) -> np.ndarray:
    """Scaled row excess -> fraction of the bound (constraint-load rows are squared)."""
    if kind.startswith("constraint_"):
        return np.sqrt(1.0 + np.maximum(scaled, -1.0)) - 1.0
    return scaled


#: The shift under the square root of a constraint-load row in phase-1 (its derivative
#: stays finite at zero load).
ROOT_SHIFT = 1e-6


def _rooted(values: np.ndarray, rooted: np.ndarray) -> np.ndarray:
    """``sqrt(c + ROOT_SHIFT)`` on the ``rooted`` rows, ``c`` elsewhere."""
    return np.where(rooted, np.sqrt(np.maximum(values, 0.0) + ROOT_SHIFT), values)


def _rooted_jacobian(values: np.ndarray, jac: np.ndarray, rooted: np.ndarray) -> np.ndarray:
    """The Jacobian of :func:`_rooted` (chain rule on the rooted rows)."""
    if not rooted.any():
        return jac
    out = np.array(jac, dtype=float)
    out[rooted] /= 2.0 * np.sqrt(np.maximum(values[rooted], 0.0) + ROOT_SHIFT)[:, None]
    return out


def _inf(values: np.ndarray) -> np.ndarray:
    return np.where(values >= BIG, np.inf, np.where(values <= -BIG, -np.inf, values))


def phase1_problem(transcription: Transcription, x0: np.ndarray,
                   watch: Callable[[float], None] | None = None,
                   held: tuple[str, ...] = (), tolerance: float = 0.0
                   ) -> tuple[NLPProblem, np.ndarray, np.ndarray, float]:
    """The phase-1 NLP over ``w = [x, t / scale]``, its start, the original row of each
    of its ``t`` rows and ``scale`` (the rows' largest violation at ``x0``, at least 1).

    Each finite side of a row of a kind not in ``held`` becomes its own one-sided row
    (``c - t <= u``, ``c + t >= l``); the returned index array maps them back to
    :meth:`Transcription.inequalities` rows. The rows of the ``held`` kinds follow, as
    ``l - tolerance <= c <= u + tolerance``. ``watch`` is called with ``t`` at every
    objective evaluation.
    """
    tr = transcription
    n = tr.n
    A, b = tr.linear_equalities()
    c, _, lower, upper = tr.inequalities(x0)
    names = tr.constraint_names()
    keep = np.array([kind in held for kind, _, _ in names], dtype=bool)
    # Constraint-load rows are (|F| / bound)^2 <= 1: phase-1 bounds sqrt(. + ROOT_SHIFT)
    # instead (the same set), so that t is |F| / bound - 1 like a torque's fraction of
    # its limit. Squared, t* grows with the square of the need (z00 of the zoo: 399 for a
    # bound at 5 % of the proven minimum) and SLSQP crept along the minimax's many active
    # rows without meeting its KKT test in 300 iterations.
    rooted = np.array([kind.startswith("constraint_") for kind, _, _ in names], dtype=bool) \
        & (lower <= -BIG) & (upper < BIG) & ~keep
    c, lower, upper = _rooted(c, rooted), lower, np.where(rooted, _rooted(upper, rooted),
                                                          upper)
    up = np.flatnonzero((upper < BIG) & ~keep)
    down = np.flatnonzero((lower > -BIG) & ~keep)
    rows = np.concatenate([up, down])
    fixed = np.flatnonzero(keep)
    sign = np.concatenate([-np.ones(len(up)), np.ones(len(down))])[:, None]
    A_w = np.hstack([A, np.zeros((len(b), 1))])
    violation = np.maximum(c[rows] - upper[rows], lower[rows] - c[rows])
    t0 = max(float(violation.max(initial=0.0)), 0.0)
    # The t rows and t divided by the violation at the start (at least 1): the phase-1 of
    # a constraint-load bound far below the need starts at t ~ 500, and SLSQP's line
    # search failed on it unscaled ("positive directional derivative").
    scale = max(1.0, t0)
    bound = np.concatenate([upper[up], lower[down]]) / scale

    def constraints(w: np.ndarray):
        values, jac, _, _ = tr.inequalities(w[:n])
        values, jac = _rooted(values, rooted), _rooted_jacobian(values, jac, rooted)
        return (A @ w[:n] - b, A_w,
                np.concatenate([values[rows] / scale + sign[:, 0] * w[n], values[fixed]]),
                np.vstack([np.hstack([jac[rows] / scale, sign]),
                           np.hstack([jac[fixed], np.zeros((len(fixed), 1))])]))

    def objective(w: np.ndarray) -> tuple[float, np.ndarray]:
        if watch is not None:
            watch(scale * float(w[n]))
        grad = np.zeros(n + 1)
        grad[n] = 1.0
        return float(w[n]), grad

    lb, ub = tr.bounds()
    problem = NLPProblem(
        n=n + 1, objective=objective, constraints=constraints, n_eq=len(b),
        n_in=len(rows) + len(fixed),
        l_in=np.concatenate([np.full(len(up), -np.inf), bound[len(up):],
                             _inf(lower[fixed]) - tolerance]),
        u_in=np.concatenate([bound[:len(up)], np.full(len(down), np.inf),
                             _inf(upper[fixed]) + tolerance]),
        lb=np.append(_inf(lb), 0.0), ub=np.append(_inf(ub), np.inf))
    start = np.clip(np.asarray(x0, dtype=float), problem.lb[:n], problem.ub[:n])
    return problem, np.append(start, t0 / scale), rows, scale


#: KKT tolerance of a phase-1 solve (its objective's gradient has unit norm). SciPy's
#: SLSQP stops "successfully" (|f change| < ftol) short of 1e-6 on the zoo's prismatic
#: base task z08 (KKT residual 3.0e-6 at t = 19.00002, the proof's bound being 19, and
#: again after two resumes from its end point); main counted every such stop converged
#: whatever its residual. A residual eps means t falls by at most eps per unit step to
#: first order.
PHASE1_KKT = 1e-5


def phase1(transcription: Transcription, x0: np.ndarray, tolerance: float = 1e-5,
           max_iter: int = 300, kkt_tol: float = PHASE1_KKT,
           progress: Callable[[str], None] | None = None) -> Phase1Result:
    """Minimise the largest scaled constraint violation of the transcription from ``x0``.

    Args:
        transcription: The task's transcription (its cost is not used).
        x0: Starting control points (free vector), shape (n,).
        tolerance: Largest violation that counts as feasible (scaled units).
        max_iter: Iteration cap of each phase-1 stage (the held-path solve and, when it
            does not converge, the one-t fallback: at most twice this in all).
        kkt_tol: Its KKT tolerance.
        progress: Called with one line when the solve starts and when it ends.

    Returns:
        The :class:`Phase1Result`.
    """
    key = (np.asarray(x0, dtype=float).tobytes(), tolerance, max_iter, kkt_tol)
    memo = _MEMO.setdefault(transcription, {})
    if key in memo:
        return memo[key]
    started = time.perf_counter()
    shown = [started, 0]

    def watch(value: float) -> None:
        # SLSQP has no per-iteration callback: a line at most every second of evaluations.
        shown[1] += 1
        if progress and time.perf_counter() - shown[0] > 1.0:
            shown[0] = time.perf_counter()
            progress(f"phase-1: {shown[1]} evaluations, largest scaled violation {value:.4g}")

    kinds = {kind for kind, _, _ in transcription.constraint_names()}
    held = tuple(kind for kind in HELD if kind in kinds)
    options = SQPOptions(max_iter=max_iter, tolerance=kkt_tol, feasibility=0.1 * tolerance)
    result = None
    # Held geometric rows first; one t for every row if that phase-1 does not converge
    # (the geometric rows cannot be held: e.g. a path out of reach).
    for attempt in ((held, ()) if held else ((),)):
        problem, w0, rows, scale = phase1_problem(transcription, x0, watch, attempt,
                                                  HELD_SHARE * tolerance)
        if progress:
            also = (f", {' and '.join(attempt)} held within half the tolerance" if attempt
                    else "")
            progress(f"phase-1: minimising the largest constraint violation of the dynamic "
                     f"problem from {scale * w0[-1]:.3g} (scaled; {problem.n_in} rows{also})")
        solved = solve_slsqp(problem, w0, dataclasses.replace(
            options, feasibility=options.feasibility / scale))
        iterations = solved.iterations + (result.iterations if result is not None else 0)
        result = _result(transcription, solved, rows, tolerance,
                         time.perf_counter() - started, attempt, iterations, scale)
        if result.converged or result.feasible:
            # Else one t for every row: its t* above the tolerance certifies the task as
            # well (no nearby motion has every row within the tolerance). On zoo z08 the
            # held stage creeps (t = 19 after 300 iterations, not converged) and the
            # fallback stops at t = 19.00002 with a KKT residual of 3e-6.
            break
    if progress:
        progress(f"{result.message()} ({result.wall_time:.2f} s)")
    result = dataclasses.replace(result, start_x=np.array(x0, dtype=float))
    memo[key] = result
    return result


def _result(transcription: Transcription, solved: SQPResult, rows: np.ndarray,
            tolerance: float, wall_time: float, held: tuple[str, ...],
            iterations: int, scale: float) -> Phase1Result:
    tr = transcription
    n = tr.n
    x = solved.x[:n]
    c, _, lower, upper = tr.inequalities(x)
    names = tr.constraint_names()
    scaled = np.maximum(c - upper, lower - c)
    # t*: the largest violation of the t rows at the phase-1 point (t itself, or a row
    # beyond it where SLSQP stopped a little off its constraints). The held rows are
    # constrained to the tolerance; how far they are off is kept apart.
    bounded = np.zeros(len(names), dtype=bool)
    bounded[rows] = True
    # In the rows' natural units (constraint loads as |F| / bound - 1, as phase-1 bounds
    # them); the squared excess is at least as large, so t* above the tolerance still
    # certifies the transcription's rows, and a feasible point is tested in both.
    natural = np.array([_natural_excess(kind, np.array(e)) for (kind, _, _), e
                        in zip(names, scaled, strict=True)], dtype=float)
    value = float(max(scale * solved.x[n], np.max(natural[bounded], initial=0.0), 0.0))
    original = float(max(np.max(scaled[bounded], initial=0.0), 0.0))
    held_excess = float(max(np.max(scaled[~bounded], initial=0.0), 0.0))
    excess: dict[str, float] = {}
    for (kind, joint, _), row_excess in zip(names, scaled, strict=True):
        if row_excess > tolerance:
            key = f"{kind} {joint}".strip()
            excess[key] = max(excess.get(key, 0.0),
                              float(_natural_excess(kind, np.array(row_excess))))
    # Each original row can appear twice (both sides); its multiplier is their sum.
    z = np.zeros(len(names))
    np.add.at(z, rows, np.abs(solved.multipliers.ineq[:len(rows)]))
    binding: list[BindingRow] = []
    if value > tolerance and z.max(initial=0.0) > 0.0:
        chosen = np.flatnonzero(z > BINDING_SHARE * z.max())
        chosen = chosen[np.argsort(-z[chosen])]
        total = float(z[chosen].sum())
        for i in chosen:
            kind, joint, k = names[i]
            binding.append(BindingRow(kind=kind, joint=joint, time=float(tr.times[k]),
                                      excess=float(_natural_excess(kind, np.array(scaled[i]))),
                                      weight=float(z[i] / total)))
    return Phase1Result(value=value, converged=solved.status == "optimal",
                        tolerance=tolerance, x=x.copy(), binding=tuple(binding),
                        excess=excess, iterations=iterations, wall_time=wall_time,
                        solver_message=f"slsqp: {solved.message}", held=held,
                        held_excess=held_excess, original=original)
