"""SciPy's SLSQP on the same :class:`~fictload.solvers.problem.NLPProblem`: the baseline."""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import lsq_linear, minimize

from .problem import (
    Evaluation,
    IterationInfo,
    Multipliers,
    NLPProblem,
    SQPOptions,
    SQPResult,
    Status,
    evaluate,
    kkt_residual,
)
from .threads import single_threaded

#: Times SLSQP is resumed from its own end point when it exits 0 ("|f change| < ftol")
#: short of the KKT test.
RESUMES = 2

# --------------------------------------------------------------------------------------
# SciPy SLSQP baseline
# --------------------------------------------------------------------------------------


@single_threaded
def solve_slsqp(problem: NLPProblem, x0: np.ndarray,
                options: SQPOptions | None = None) -> SQPResult:
    """Solves ``problem`` with ``scipy.optimize.minimize(method="SLSQP")`` for comparison.

    Uses ``options.max_iter`` and ``ftol = 1e-4 * options.tolerance``; the Hessian, penalty and
    QP settings do not apply. Two-sided inequalities are split into their finite sides.
    Box multipliers, which SciPy does not return, are recovered from the stationarity
    residual at active bounds, so ``kkt_residual`` is comparable to :func:`solve_sqp`'s.
    ``optimal`` needs that KKT residual within ``options.tolerance`` and the violation
    within ``options.feasibility``, whatever SciPy's exit: its exit 0 ("|f change| <
    ftol") short of the KKT test is resumed from its end point (at most :data:`RESUMES`
    times, each with a 100x smaller ``ftol``, within ``max_iter`` in all) and otherwise
    reported as ``error`` (``iteration_limit`` at the cap); its exit 8 (line search
    failed) counts as optimal when the KKT test passes. Where SciPy's multipliers (its
    last QP's) miss the test, the sign-constrained least-squares multipliers of the rows
    active at the end point are tried too.

    Args:
        problem: The nonlinear program.
        x0: Starting point, shape ``(n,)``.
        options: Solver settings; defaults to ``SQPOptions()``.

    Returns:
        The result with SciPy's multipliers converted to this module's sign convention.
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    opts = options or SQPOptions()
    pb = problem
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (pb.n,):
        raise ValueError(f"x0 must have shape ({pb.n},), got {x0.shape}")

    cache: dict[str, Evaluation] = {}
    n_evaluations = 0

    def at(x: np.ndarray) -> Evaluation:
        # SLSQP asks for f, grad and every constraint separately; evaluate once per x.
        nonlocal n_evaluations
        if "last" not in cache or not np.array_equal(cache["last"].x, x):
            cache["last"] = evaluate(pb, np.array(x, dtype=float))
            n_evaluations += 1
        return cache["last"]

    lower_rows = np.flatnonzero(np.isfinite(pb.l_in))
    upper_rows = np.flatnonzero(np.isfinite(pb.u_in))
    constraints = []
    if pb.n_eq:
        constraints.append({"type": "eq", "fun": lambda x: at(x).c_eq,
                            "jac": lambda x: at(x).J_eq})
    if lower_rows.size:
        constraints.append({"type": "ineq", "fun": lambda x: at(x).c_in[lower_rows]
                            - pb.l_in[lower_rows], "jac": lambda x: at(x).J_in[lower_rows]})
    if upper_rows.size:
        constraints.append({"type": "ineq", "fun": lambda x: pb.u_in[upper_rows]
                            - at(x).c_in[upper_rows], "jac": lambda x: -at(x).J_in[upper_rows]})
    bounds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
              for lo, hi in zip(pb.lb, pb.ub, strict=True)]
    last = {"x": x0, "iteration": 0}

    def report(xk: np.ndarray) -> None:
        # SciPy calls this after each major iteration (the point is already evaluated).
        ev_k = at(np.asarray(xk, dtype=float))
        last["iteration"] += 1
        opts.callback(_progress(last["iteration"], ev_k, last["x"]))
        last["x"] = ev_k.x.copy()

    if opts.callback is not None:
        opts.callback(_progress(0, at(x0), x0))
    iterations, x_start, raw, kkt, mult = 0, x0, None, np.inf, None
    for resume in range(1 + RESUMES):
        raw = minimize(lambda x: at(x).f, x_start, jac=lambda x: at(x).grad, method="SLSQP",
                       bounds=bounds, constraints=constraints,
                       callback=report if opts.callback is not None else None,
                       options={"maxiter": max(opts.max_iter - iterations, 1),
                                # Each resume asks for a 100x smaller change in f.
                                "ftol": 1e-4 * opts.tolerance * 1e-2 ** resume})
        iterations += int(raw.nit)
        ev = at(raw.x)
        mult = _multipliers(pb, ev, raw, lower_rows, upper_rows)
        kkt = kkt_residual(pb, ev, mult)
        if kkt > opts.tolerance:
            # SciPy's multipliers are its last QP's, from the point before: the
            # sign-constrained least-squares multipliers of the rows active at this
            # point are as valid a KKT certificate (a round-off miss, 1.01e-6 against
            # 1e-6, was seen on a sweep case of the 3R at 1 kN).
            refined = _least_squares_multipliers(pb, ev)
            refined_kkt = kkt_residual(pb, ev, refined)
            if refined_kkt < kkt:
                mult, kkt = refined, refined_kkt
        # SciPy's exit 0 means "|f change| < ftol", not a KKT point (|x|_1 ends there with
        # a KKT residual of 1.0): resume from its end point (a fresh quasi-Newton model,
        # a smaller ftol), and call it optimal only if our own KKT test passes.
        if (int(raw.status) != 0 or kkt <= opts.tolerance or iterations >= opts.max_iter
                or np.array_equal(raw.x, x_start)):
            break
        x_start = np.array(raw.x, dtype=float)

    statuses: dict[int, Status] = {0: "optimal", 4: "infeasible", 9: "iteration_limit"}
    status = statuses.get(int(raw.status), "error")
    message = str(raw.message)
    if (int(raw.status) == 8 and ev.max_violation <= opts.feasibility
            and kkt <= opts.tolerance):
        # "Positive directional derivative for linesearch": SLSQP's line search fails at
        # round-off level at the optimum; seen on a planning test with one BLAS thread
        # only (KKT residual 7e-8). Our own KKT test decides.
        status = "optimal"
    if status == "optimal" and kkt > opts.tolerance:
        status = "iteration_limit" if iterations >= opts.max_iter else "error"
        message = (f"{message} (SciPy's exit {int(raw.status)}), but the KKT residual "
                   f"{kkt:.3g} is above the tolerance {opts.tolerance:.3g}: not optimal")
    if status == "optimal" and ev.max_violation > opts.feasibility:
        status = "error"
    return SQPResult(x=ev.x.copy(), f=ev.f, status=status, iterations=iterations,
                     multipliers=mult, kkt_residual=kkt,
                     max_violation=ev.max_violation, wall_time=time.perf_counter() - start,
                     cpu_time=time.process_time() - cpu_start,
                     history=(), message=message, n_evaluations=n_evaluations)


def _least_squares_multipliers(pb: NLPProblem, ev: Evaluation, gap: float = 1e-7
                               ) -> Multipliers:
    """Multipliers minimising the stationarity residual over the rows and bounds within
    ``gap`` (relative) of a bound at ``ev.x``, each with the sign its bound asks for
    (``lsq_linear`` with bounds), the equality multipliers free."""
    def near(value: np.ndarray, bound: np.ndarray) -> np.ndarray:
        return np.isfinite(bound) & (np.abs(value - bound) <= gap * (1.0 + np.abs(bound)))

    columns = [ev.J_eq.T]
    lower, upper = [np.full(pb.n_eq, -np.inf)], [np.full(pb.n_eq, np.inf)]
    pieces = []  # (kind, index, sign)
    for kind, value, lo, hi, rows in (("in", ev.c_in, pb.l_in, pb.u_in, ev.J_in),
                                      ("box", ev.x, pb.lb, pb.ub, np.eye(pb.n))):
        for sign, mask in ((-1.0, near(value, lo)), (1.0, near(value, hi))):
            index = np.flatnonzero(mask)
            columns.append(sign * rows[index].T)
            lower.append(np.zeros(len(index)))
            upper.append(np.full(len(index), np.inf))
            pieces.extend((kind, int(i), sign) for i in index)
    matrix = np.hstack(columns)
    y = np.zeros(pb.n_eq)
    z_in, z_box = np.zeros(pb.n_in), np.zeros(pb.n)
    if matrix.shape[1]:
        solved = lsq_linear(matrix, -ev.grad, bounds=(np.concatenate(lower),
                                                      np.concatenate(upper)))
        y = solved.x[:pb.n_eq]
        for (kind, i, sign), value in zip(pieces, solved.x[pb.n_eq:], strict=True):
            (z_in if kind == "in" else z_box)[i] += sign * value
    return Multipliers(y, z_in, z_box)


def _multipliers(pb: NLPProblem, ev: Evaluation, raw, lower_rows: np.ndarray,
                 upper_rows: np.ndarray) -> Multipliers:
    """SciPy's multipliers in this module's sign convention, with the box multipliers
    (which SciPy does not return) recovered from the stationarity residual at active
    bounds."""
    # SciPy: grad f = sum lambda_i grad g_i with g_i >= 0, i.e. the opposite sign of ours.
    lam = np.asarray(getattr(raw, "multipliers", np.zeros(0)), dtype=float)
    y = np.zeros(pb.n_eq)
    z_in = np.zeros(pb.n_in)
    if lam.size == pb.n_eq + lower_rows.size + upper_rows.size:
        y = -lam[:pb.n_eq]
        z_in[lower_rows] -= lam[pb.n_eq:pb.n_eq + lower_rows.size]
        z_in[upper_rows] += lam[pb.n_eq + lower_rows.size:]
    remainder = -(ev.grad + ev.J_eq.T @ y + ev.J_in.T @ z_in)
    tol = 1e-8 * (1.0 + np.abs(ev.x))
    at_upper = np.abs(ev.x - pb.ub) <= tol
    at_lower = np.abs(ev.x - pb.lb) <= tol
    z_box = np.where(at_upper & (remainder > 0), remainder, 0.0)
    z_box = np.where(at_lower & (remainder < 0), remainder, z_box)
    return Multipliers(y, z_in, z_box)


def _progress(iteration: int, ev: Evaluation, previous: np.ndarray) -> IterationInfo:
    """A progress record for SLSQP: SciPy exposes no multipliers, penalty or QP counts
    during the run, so those fields are ``nan`` / 0 (the KKT residual is measured once, at
    the end)."""
    return IterationInfo(iteration=iteration, f=ev.f, max_violation=ev.max_violation,
                         step_norm=float(np.max(np.abs(ev.x - previous), initial=0.0)),
                         kkt=float("nan"), merit=ev.f, alpha=float("nan"),
                         penalty=float("nan"), elastic=False, qp_iterations=0, hessian="B")
