"""Hand a :class:`~fictload.transcription.Transcription` to a solver.

Two back ends solve the same transcription: ``sqp`` (ours, :mod:`fictload.sqp`, ProxSuite
QPs) and ``slsqp`` (scipy's SLSQP, the baseline).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from .task import SolverOptions
from .transcription import BIG, Transcription


@dataclass(frozen=True, eq=False)
class Outcome:
    """What a back end returns.

    Attributes:
        x: Final point, shape (n,).
        status: ``optimal`` | ``infeasible`` | ``iteration_limit`` | ``error``.
        message: Solver's word.
        iterations: Major iterations.
        wall_time: Solve time [s].
        history: One record per iteration (cost, violation, step, kkt).
    """

    x: np.ndarray
    status: str
    message: str
    iterations: int
    wall_time: float
    history: list[dict[str, float]] = field(default_factory=list)


def solve_transcription(transcription: Transcription, x0: np.ndarray, name: str,
                        options: SolverOptions,
                        progress: Callable[[str], None] | None = None) -> Outcome:
    """Solve with back end ``name`` (``sqp`` or ``slsqp``) from x0."""
    if name == "slsqp":
        return _slsqp(transcription, x0, options, progress)
    return _sqp(transcription, x0, options, progress)


def _violation(transcription: Transcription, x: np.ndarray) -> float:
    c, _, lower, upper = transcription.inequalities(x)
    A, b = transcription.linear_equalities()
    lb, ub = transcription.bounds()
    parts = [np.maximum(c - upper, lower - c), np.abs(A @ x - b), lb - x, x - ub]
    return float(max(p.max(initial=0.0) for p in parts))


def _slsqp(tr: Transcription, x0: np.ndarray, options: SolverOptions,
           progress: Callable[[str], None] | None) -> Outcome:
    A, b = tr.linear_equalities()
    history: list[dict[str, float]] = []

    def upper_fun(x):
        c, _, _, u = tr.inequalities(x)
        keep = u < BIG
        return u[keep] - c[keep]

    def upper_jac(x):
        _, J, _, u = tr.inequalities(x)
        return -J[u < BIG]

    def lower_fun(x):
        c, _, lo, _ = tr.inequalities(x)
        keep = lo > -BIG
        return c[keep] - lo[keep]

    def lower_jac(x):
        _, J, lo, _ = tr.inequalities(x)
        return J[lo > -BIG]

    constraints = [{"type": "ineq", "fun": upper_fun, "jac": upper_jac},
                   {"type": "ineq", "fun": lower_fun, "jac": lower_jac}]
    if len(b):
        constraints.append({"type": "eq", "fun": lambda x: A @ x - b, "jac": lambda x: A})

    def callback(x):
        record = {"iteration": len(history) + 1, "cost": tr.objective(x)[0],
                  "violation": _violation(tr, x)}
        history.append(record)
        if progress:
            progress(f"slsqp {record['iteration']:3d}  cost {record['cost']:.6e}  "
                     f"viol {record['violation']:.2e}")

    lb, ub = tr.bounds()
    started = time.perf_counter()
    res = minimize(lambda x: tr.objective(x), x0, jac=True, method="SLSQP",
                   bounds=list(zip(lb, ub, strict=True)), constraints=constraints,
                   callback=callback,
                   options={"maxiter": options.max_iter, "ftol": options.tolerance})
    wall = time.perf_counter() - started
    viol = _violation(tr, res.x)
    if res.status == 0:
        status = "optimal" if viol <= options.feasibility * 10 else "infeasible"
    elif res.status == 9:
        status = "iteration_limit"
    elif res.status in (4, 3):  # inequality constraints incompatible / LSQ singular
        status = "infeasible"
    else:
        status = "error"
    return Outcome(x=res.x, status=status, message=f"SLSQP: {res.message}",
                   iterations=int(res.nit), wall_time=wall, history=history)


def _sqp(tr: Transcription, x0: np.ndarray, options: SolverOptions,
         progress: Callable[[str], None] | None) -> Outcome:
    raise NotImplementedError("SQP back end pending")
