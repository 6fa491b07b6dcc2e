"""Hand a :class:`~fictload.planning.transcription.Transcription` to a solver.

Three back ends solve the same transcription: ``sqp`` (ours, :mod:`fictload.solvers.sqp`,
ProxSuite QPs), ``slsqp`` (scipy's SLSQP, the baseline) and ``ipopt`` (IPOPT through CasADi,
the interior-point peer; optional dependency).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..solvers.ipopt import solve_ipopt
from ..solvers.problem import IterationInfo, NLPProblem, SQPOptions, SQPResult
from ..solvers.slsqp import solve_slsqp
from ..solvers.sqp import solve_sqp
from .constraint_kinds import BIG
from .feasibility import phase1
from .task import SolverOptions
from .transcription import Transcription


def to_nlp(tr: Transcription, restore: bool = True) -> NLPProblem:
    """The transcription as an :class:`~fictload.solvers.problem.NLPProblem`.

    The energy cost is a sum of squares (sum r^2 = 0.5 |sqrt(2) r|^2), handed over as a
    residual so the solver can use Gauss–Newton. The metabolic cost is handed over as an
    objective, with a residual of zeros whose Jacobian is :meth:`Transcription.cost_factor`:
    it adds nothing to the cost or its gradient, but the SQP's Gauss–Newton matrix
    ``J_r'J_r`` is then a convex model of the cost's curvature (each smoothed |.| term's
    majorizing parabola, :func:`~fictload.planning.costs.smooth_abs_majorizer`), and
    ``second_order`` the rest of the exact Hessian. The SQP's metabolic solves are
    continued in the smoothing (:mod:`fictload.planning.continuation`). Its feasibility
    restoration is the phase-1 solve (:func:`~fictload.planning.feasibility.phase1`),
    unless ``restore`` is False.
    """
    A, b = tr.linear_equalities()
    c, _, lower, upper = tr.inequalities(tr.vector(np.zeros((tr.nc, tr.nv))))
    lb, ub = tr.bounds()

    def constraints(x):
        c_in, j_in, _, _ = tr.inequalities(x)
        return A @ x - b, A, c_in, j_in

    def residual(x):
        r, jr = tr.residuals(x)
        return np.sqrt(2.0) * r, np.sqrt(2.0) * jr

    def convex_part(x):
        factor = tr.cost_factor(x)
        return np.zeros(len(factor)), factor

    def inf(v):
        return np.where(v >= BIG, np.inf, np.where(v <= -BIG, -np.inf, v))

    def restoration(x):
        # The SQP's feasibility restoration: the phase-1 solve behind the verdicts, at the
        # verdicts' tolerance (the verdict stage then reuses it: the same solve).
        found = phase1(tr, x, tolerance=10 * tr.task.solver.feasibility)
        return found.x if found.feasible else None

    return NLPProblem(
        n=tr.n,
        objective=None if tr.least_squares else tr.objective,
        residual=residual if tr.least_squares else convex_part,
        constraints=constraints, n_eq=len(b), n_in=len(c), l_in=inf(lower), u_in=inf(upper),
        lb=inf(lb), ub=inf(ub),
        curvature=lambda x, y, z: tr.constraint_curvature(x, z),
        second_order=lambda x, y, z: tr.second_order(x, z),
        restoration=restoration if restore else None)


def solve_transcription(transcription: Transcription, x0: np.ndarray, name: str,
                        options: SolverOptions,
                        progress: Callable[[str], None] | None = None,
                        restore: bool = True) -> tuple[SQPResult, list[dict[str, float]]]:
    """Solve with back end ``name`` (``sqp``, ``slsqp`` or ``ipopt``) from x0
    (``restore``: let the SQP restore feasibility with a phase-1, :func:`to_nlp`).

    Returns:
        The solver's own result (message prefixed with the back end's name) and one record
        per iteration (cost, violation, step, kkt, alpha) for the outputs.
    """
    problem = to_nlp(transcription, restore)
    history: list[dict[str, float]] = []

    def callback(info: IterationInfo) -> None:
        history.append({"iteration": info.iteration, "cost": info.f,
                        "violation": info.max_violation, "step": info.step_norm,
                        "kkt": info.kkt, "alpha": info.alpha})
        if progress:
            if info.iteration == 0:
                progress(f"{name}: " + IterationInfo.header())
            progress(f"{name}: " + info.format())

    settings = SQPOptions(max_iter=options.max_iter, tolerance=options.tolerance,
                          feasibility=options.feasibility, hessian=options.hessian,
                          callback=callback)
    solve = {"slsqp": solve_slsqp, "ipopt": solve_ipopt}.get(name, solve_sqp)
    result = solve(problem, np.asarray(x0, dtype=float), settings)
    return dataclasses.replace(result, message=f"{name}: {result.message}"), history
