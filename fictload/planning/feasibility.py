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

The rows that bind at the phase-1 optimum (nonzero multipliers) say where and why: joint,
constraint kind and time.

The phase-1 is solved with SciPy's SLSQP whichever back end plans the motion: its
subproblems are LP-like (a linear objective, no curvature in ``t``), which SLSQP's
least-squares QP handles and on which ProxSuite's working-set QPs were measured to stall
at their iteration cap.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..solvers.problem import NLPProblem, SQPOptions, SQPResult
from ..solvers.slsqp import solve_slsqp
from .transcription import BIG, Transcription

#: Multipliers below this fraction of the largest count as not binding.
BINDING_SHARE = 1e-3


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
        value: ``t*``, the largest scaled violation at the phase-1 point (0: feasible).
        converged: The phase-1 solve met its KKT conditions (``t*`` is a local optimum).
        tolerance: Violations up to this count as met (the task's feasibility tolerance).
        x: The phase-1 point (free control-point vector), shape (n,).
        binding: The binding rows, largest multiplier first.
        excess: Largest excess per constraint (``"torque j1"`` -> fraction), at ``x``; only
            constraints that are violated.
        iterations: Phase-1 iterations.
        wall_time: Phase-1 wall time [s].
        solver_message: What the phase-1 solver said.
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

    @property
    def certified(self) -> bool:
        """A (local) certificate of infeasibility: converged with ``t*`` above tolerance."""
        return self.converged and self.value > self.tolerance

    @property
    def feasible(self) -> bool:
        """The phase-1 found a point meeting every constraint within tolerance."""
        return self.value <= self.tolerance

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
        text = (f"phase-1 ({kind}, {self.iterations} iterations): the least largest scaled "
                f"violation reached is {self.value:.3g}; binding: {self.where()}")
        if self.certified:
            text += ("; a local certificate: no motion near the explored one meets the task "
                     "(not a global proof)")
        return text

    def as_dict(self) -> dict[str, object]:
        """For ``summary.json``."""
        return {"value": self.value, "converged": self.converged, "certified": self.certified,
                "tolerance": self.tolerance, "iterations": self.iterations,
                "wall_time_s": self.wall_time, "message": self.message(),
                "excess": self.excess,
                "binding": [{"kind": r.kind, "joint": r.joint or None, "time": r.time,
                             "excess": r.excess, "weight": r.weight} for r in self.binding]}


def _natural_excess(kind: str, scaled: np.ndarray) -> np.ndarray:
    """Scaled row excess -> fraction of the bound (constraint-load rows are squared)."""
    if kind.startswith("constraint_"):
        return np.sqrt(1.0 + np.maximum(scaled, -1.0)) - 1.0
    return scaled


def _inf(values: np.ndarray) -> np.ndarray:
    return np.where(values >= BIG, np.inf, np.where(values <= -BIG, -np.inf, values))


def phase1_problem(transcription: Transcription, x0: np.ndarray,
                   watch: Callable[[float], None] | None = None
                   ) -> tuple[NLPProblem, np.ndarray, np.ndarray]:
    """The phase-1 NLP over ``w = [x, t]``, its start and the original row of each of its
    inequality rows.

    Each finite side of a row becomes its own one-sided row (``c - t <= u``, ``c + t >= l``);
    the returned index array maps them back to :meth:`Transcription.inequalities` rows.
    ``watch`` is called with ``t`` at every objective evaluation.
    """
    tr = transcription
    n = tr.n
    A, b = tr.linear_equalities()
    c, _, lower, upper = tr.inequalities(x0)
    up = np.flatnonzero(upper < BIG)
    down = np.flatnonzero(lower > -BIG)
    rows = np.concatenate([up, down])
    sign = np.concatenate([-np.ones(len(up)), np.ones(len(down))])[:, None]
    A_w = np.hstack([A, np.zeros((len(b), 1))])

    def constraints(w: np.ndarray):
        values, jac, _, _ = tr.inequalities(w[:n])
        return (A @ w[:n] - b, A_w, values[rows] + sign[:, 0] * w[n],
                np.hstack([jac[rows], sign]))

    def objective(w: np.ndarray) -> tuple[float, np.ndarray]:
        if watch is not None:
            watch(float(w[n]))
        grad = np.zeros(n + 1)
        grad[n] = 1.0
        return float(w[n]), grad

    lb, ub = tr.bounds()
    problem = NLPProblem(
        n=n + 1, objective=objective, constraints=constraints, n_eq=len(b), n_in=len(rows),
        l_in=np.concatenate([np.full(len(up), -np.inf), lower[down]]),
        u_in=np.concatenate([upper[up], np.full(len(down), np.inf)]),
        lb=np.append(_inf(lb), 0.0), ub=np.append(_inf(ub), np.inf))
    start = np.clip(np.asarray(x0, dtype=float), problem.lb[:n], problem.ub[:n])
    violation = np.maximum(c[rows] - upper[rows], lower[rows] - c[rows])
    return problem, np.append(start, max(float(violation.max(initial=0.0)), 0.0)), rows


def phase1(transcription: Transcription, x0: np.ndarray, tolerance: float = 1e-5,
           max_iter: int = 300, kkt_tol: float = 1e-6,
           progress: Callable[[str], None] | None = None) -> Phase1Result:
    """Minimise the largest scaled constraint violation of the transcription from ``x0``.

    Args:
        transcription: The task's transcription (its cost is not used).
        x0: Starting control points (free vector), shape (n,).
        tolerance: Largest violation that counts as feasible (scaled units).
        max_iter: Iteration cap of the phase-1 solve.
        kkt_tol: Its KKT tolerance.
        progress: Called with one line when the solve starts and when it ends.

    Returns:
        The :class:`Phase1Result`.
    """
    started = time.perf_counter()
    shown = [started, 0]

    def watch(value: float) -> None:
        # SLSQP has no per-iteration callback: a line at most every second of evaluations.
        shown[1] += 1
        if progress and time.perf_counter() - shown[0] > 1.0:
            shown[0] = time.perf_counter()
            progress(f"phase-1: {shown[1]} evaluations, largest scaled violation {value:.4g}")

    problem, w0, rows = phase1_problem(transcription, x0, watch)
    if progress:
        progress(f"phase-1: minimising the largest constraint violation of the dynamic "
                 f"problem from {w0[-1]:.3g} (scaled; {problem.n_in} rows)")
    options = SQPOptions(max_iter=max_iter, tolerance=kkt_tol, feasibility=0.1 * tolerance)
    solved = solve_slsqp(problem, w0, options)
    result = _result(transcription, solved, rows, tolerance, time.perf_counter() - started)
    if progress:
        progress(f"{result.message()} ({result.wall_time:.2f} s)")
    return result


def _result(transcription: Transcription, solved: SQPResult, rows: np.ndarray,
            tolerance: float, wall_time: float) -> Phase1Result:
    tr = transcription
    n = tr.n
    x = solved.x[:n]
    value = float(max(solved.x[n], 0.0))
    c, _, lower, upper = tr.inequalities(x)
    names = tr.constraint_names()
    scaled = np.maximum(c - upper, lower - c)
    excess: dict[str, float] = {}
    for (kind, joint, _), row_excess in zip(names, scaled, strict=True):
        if row_excess > tolerance:
            key = f"{kind} {joint}".strip()
            excess[key] = max(excess.get(key, 0.0),
                              float(_natural_excess(kind, np.array(row_excess))))
    # Each original row can appear twice (both sides); its multiplier is their sum.
    z = np.zeros(len(names))
    np.add.at(z, rows, np.abs(solved.multipliers.ineq))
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
                        excess=excess, iterations=solved.iterations, wall_time=wall_time,
                        solver_message=f"slsqp: {solved.message}")
