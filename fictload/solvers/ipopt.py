"""IPOPT (through CasADi) on the same :class:`~fictload.solvers.problem.NLPProblem`.

The peer the SQP is measured against (``scripts/bench_planner.py``), and a user solver
(``solver: ipopt``). CasADi's ``nlpsol`` gets the problem's own callbacks wrapped as
:class:`casadi.Callback` objects: the objective and constraints, the exact gradient and
Jacobian, and, for a least-squares cost with ``problem.second_order``, the exact Lagrangian
Hessian ``sigma J_r'J_r + sigma S(x, y/sigma, z/sigma)`` (``S``: :attr:`second_order`,
linear in the multipliers). Without it IPOPT runs its limited-memory quasi-Newton Hessian.
Sparsity patterns are the union of the nonzeros seen at a few random points in the box
(the B-spline bands; an entry zero at all of them is structurally zero).

CasADi (with IPOPT) is an optional dependency: ``pip install fictload[bench]``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..exceptions import SolverError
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

#: IPOPT return statuses and what they mean here (others: "error").
_STATUSES: dict[str, Status] = {
    "Solve_Succeeded": "optimal",
    "Solved_To_Acceptable_Level": "optimal",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "iteration_limit",
    "Maximum_CpuTime_Exceeded": "iteration_limit",
    "Maximum_WallTime_Exceeded": "iteration_limit",
}


def _casadi():
    try:
        import casadi
    except ImportError:  # pragma: no cover - depends on the installation
        raise SolverError("solver 'ipopt' needs CasADi: pip install 'fictload[bench]' "
                          "(or pip install casadi)") from None
    return casadi


class _Problem:
    """The problem's callbacks, evaluated once per point, with their sparsity patterns."""

    def __init__(self, problem: NLPProblem, x0: np.ndarray, exact_hessian: bool,
                 gauss_newton: bool):
        self.problem = problem
        self.exact_hessian = exact_hessian
        self.gauss_newton = gauss_newton
        self._last: Evaluation | None = None
        self.n_evaluations = 0
        rng = np.random.default_rng(0)
        lower = np.where(np.isfinite(problem.lb), problem.lb, x0 - 1.0)
        upper = np.where(np.isfinite(problem.ub), problem.ub, x0 + 1.0)
        points = [x0, *(rng.uniform(lower, upper) for _ in range(2))]
        jac = np.zeros((problem.n_eq + problem.n_in, problem.n), dtype=bool)
        hess = np.zeros((problem.n, problem.n), dtype=bool)
        for x in points:
            ev = self.at(x)
            jac |= self.jacobian(ev) != 0.0
            if exact_hessian or gauss_newton:
                lam = rng.normal(size=problem.n_eq + problem.n_in)
                hess |= self.hessian(x, 1.0, lam) != 0.0
        self.jac_pattern = jac
        self.hess_pattern = np.triu(hess | hess.T | np.eye(problem.n, dtype=bool))
        self._last = None
        self.n_evaluations = 0

    def at(self, x: np.ndarray) -> Evaluation:
        if self._last is None or not np.array_equal(self._last.x, x):
            self._last = evaluate(self.problem, np.array(x, dtype=float))
            self.n_evaluations += 1
        return self._last

    @staticmethod
    def constraints(ev: Evaluation) -> np.ndarray:
        return np.concatenate([ev.c_eq, ev.c_in])

    @staticmethod
    def jacobian(ev: Evaluation) -> np.ndarray:
        return np.vstack([ev.J_eq, ev.J_in])

    def hessian(self, x: np.ndarray, sigma: float, lam: np.ndarray) -> np.ndarray:
        """``sigma grad^2 f + sum lam_i grad^2 c_i`` (exact, or Gauss-Newton + curvature)."""
        pb = self.problem
        ev = self.at(x)
        y, z = lam[: pb.n_eq], lam[pb.n_eq:]
        out = sigma * (ev.J_r.T @ ev.J_r)
        extra = pb.second_order if self.exact_hessian else pb.curvature
        if extra is None:
            return out
        if sigma > 0.0:
            # Linear in the multipliers: sigma * (objective part + constraints' part / sigma).
            return out + sigma * extra(ev.x, y / sigma, z / sigma)
        if self.exact_hessian:
            return out + extra(ev.x, y, z) - extra(ev.x, 0.0 * y, 0.0 * z)
        return out + extra(ev.x, y, z)


def _callback_class(casadi):
    class NumpyCallback(casadi.Callback):
        """A CasADi function evaluated by numpy code: dense inputs, patterned outputs."""

        def __init__(self, name: str, inputs: list, outputs: list,
                     function: Callable[..., list[np.ndarray]],
                     jacobian: tuple | None = None):
            casadi.Callback.__init__(self)
            self._inputs, self._outputs, self._function = inputs, outputs, function
            # (sparsity, function of the input) of the one output's Jacobian, for CasADi's
            # own derivative of the Lagrangian (it asks for one to report multipliers).
            self._jacobian, self._jacobian_fn = jacobian, None
            # Dense values are read at each output's nonzeros, in CasADi's column order.
            self._nonzeros = [sp.get_triplet() for sp in outputs]
            self.construct(name, {})

        def get_n_in(self) -> int:
            return len(self._inputs)

        def get_n_out(self) -> int:
            return len(self._outputs)

        def get_sparsity_in(self, i: int):
            return self._inputs[i]

        def get_sparsity_out(self, i: int):
            return self._outputs[i]

        def has_jacobian(self) -> bool:
            return self._jacobian is not None

        def get_jacobian(self, name, inames, onames, opts):
            sparsity, function = self._jacobian
            self._jacobian_fn = NumpyCallback(name, [*self._inputs, *self._outputs],
                                              [sparsity], lambda x, out: [function(x)])
            return self._jacobian_fn

        def eval(self, args):
            values = self._function(*(np.asarray(a.full()).ravel() for a in args))
            out = []
            for sparsity, (rows, cols), value in zip(self._outputs, self._nonzeros, values,
                                                      strict=True):
                dense = np.asarray(value, dtype=float).reshape(sparsity.size1(),
                                                               sparsity.size2())
                out.append(casadi.DM(sparsity, dense[rows, cols]))
            return out

    return NumpyCallback


@single_threaded
def solve_ipopt(problem: NLPProblem, x0: np.ndarray, options: SQPOptions | None = None,
                *, exact_hessian: bool | None = None) -> SQPResult:
    """Solves ``problem`` with IPOPT (CasADi's ``nlpsol``), the interior-point peer.

    Args:
        problem: The nonlinear program.
        x0: Starting point, shape ``(n,)``; clipped into the bounds.
        options: ``max_iter``, ``tolerance`` (IPOPT's ``tol``), ``feasibility``
            (``constr_viol_tol``), ``verbose`` and ``callback`` apply; ``hessian="bfgs"``
            asks for IPOPT's limited-memory Hessian.
        exact_hessian: Override: True needs ``problem.residual`` and ``second_order``.

    Returns:
        The result. ``optimal`` needs IPOPT's success *and* this package's KKT and
        feasibility test (:func:`~fictload.solvers.problem.kkt_residual`) with IPOPT's
        multipliers. ``wall_time`` leaves out the sparsity-pattern detection.

    Raises:
        SolverError: CasADi is not installed.
    """
    casadi = _casadi()
    opts = options or SQPOptions()
    pb = problem
    x0 = np.clip(np.asarray(x0, dtype=float), pb.lb, pb.ub)
    if x0.shape != (pb.n,):
        raise ValueError(f"x0 must have shape ({pb.n},), got {x0.shape}")
    if exact_hessian is None:
        exact_hessian = opts.hessian != "bfgs" and pb.second_order is not None
    gauss_newton = not exact_hessian and opts.hessian == "gauss_newton" \
        and pb.residual is not None
    if exact_hessian and (pb.residual is None or pb.second_order is None):
        raise ValueError("an exact IPOPT Hessian needs problem.residual and second_order")
    wrapped = _Problem(pb, x0, exact_hessian, gauss_newton)
    # The clock starts after the pattern detection, which a hand-written CasADi model
    # would not need: the peer's time is CasADi's set-up and IPOPT's solve.
    start, cpu_start = time.perf_counter(), time.process_time()
    NumpyCallback = _callback_class(casadi)
    Sparsity = casadi.Sparsity
    n, m = pb.n, pb.n_eq + pb.n_in
    x_in, scalar, g_sp = Sparsity.dense(n, 1), Sparsity.dense(1, 1), Sparsity.dense(m, 1)
    empty = Sparsity.dense(0, 1)
    jac_sp = Sparsity.triplet(m, n, *map(list, np.nonzero(wrapped.jac_pattern)))
    hess_sp = Sparsity.triplet(n, n, *map(list, np.nonzero(wrapped.hess_pattern)))

    f_fn = NumpyCallback("f", [x_in], [scalar], lambda x: [wrapped.at(x).f],
                         (Sparsity.dense(1, n), lambda x: wrapped.at(x).grad))
    g_fn = NumpyCallback("g", [x_in], [g_sp], lambda x: [wrapped.constraints(wrapped.at(x))],
                         (jac_sp, lambda x: wrapped.jacobian(wrapped.at(x))))
    grad_fn = NumpyCallback("grad_f", [x_in, empty], [scalar, x_in],
                            lambda x, p: [wrapped.at(x).f, wrapped.at(x).grad])
    jac_fn = NumpyCallback("jac_g", [x_in, empty], [g_sp, jac_sp],
                           lambda x, p: [wrapped.constraints(wrapped.at(x)),
                                         wrapped.jacobian(wrapped.at(x))])
    settings: dict = {
        "grad_f": grad_fn, "jac_g": jac_fn, "print_time": False,
        "ipopt": {"max_iter": int(opts.max_iter), "tol": float(opts.tolerance),
                  "constr_viol_tol": float(opts.feasibility),
                  "print_level": 5 if opts.verbose else 0, "sb": "yes"},
    }
    hess_fn = None
    if exact_hessian or gauss_newton:
        hess_fn = NumpyCallback(
            "hess_lag", [x_in, empty, scalar, g_sp], [hess_sp],
            lambda x, p, sigma, lam: [np.triu(wrapped.hessian(x, float(sigma[0]), lam))])
        settings["hess_lag"] = hess_fn
    else:
        settings["ipopt"]["hessian_approximation"] = "limited-memory"
    iterations: list[IterationInfo] = []
    if opts.callback is not None:
        settings["iteration_callback"] = _progress(casadi, NumpyCallback, wrapped, n, m,
                                                   opts.callback, iterations)
    x_sym = casadi.MX.sym("x", n)
    solver = casadi.nlpsol("ipopt", "ipopt", {"x": x_sym, "f": f_fn(x_sym), "g": g_fn(x_sym)},
                           settings)
    lbg = np.concatenate([np.zeros(pb.n_eq), pb.l_in])
    ubg = np.concatenate([np.zeros(pb.n_eq), pb.u_in])
    raw = solver(x0=x0, lbx=pb.lb, ubx=pb.ub, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    x = np.clip(np.asarray(raw["x"].full()).ravel(), pb.lb, pb.ub)
    lam_g = np.asarray(raw["lam_g"].full()).ravel()
    mult = Multipliers(lam_g[: pb.n_eq], lam_g[pb.n_eq:],
                       np.asarray(raw["lam_x"].full()).ravel())
    ev = evaluate(pb, x)
    kkt = kkt_residual(pb, ev, mult)
    reason = str(stats.get("return_status", "unknown"))
    status = _STATUSES.get(reason, "error")
    message = reason
    if status == "optimal" and (ev.max_violation > opts.feasibility or kkt > opts.tolerance):
        status = "error"
        message = (f"{reason}, but the KKT residual {kkt:.1e} / violation "
                   f"{ev.max_violation:.1e} miss the tolerances")
    return SQPResult(x=x, f=ev.f, status=status, iterations=int(stats.get("iter_count", 0)),
                     multipliers=mult, kkt_residual=kkt, max_violation=ev.max_violation,
                     wall_time=time.perf_counter() - start,
                     cpu_time=time.process_time() - cpu_start, history=tuple(iterations),
                     message=message, n_evaluations=wrapped.n_evaluations + 1)


def _progress(casadi, NumpyCallback, wrapped: _Problem, n: int, m: int,
              callback: Callable[[IterationInfo], None], records: list[IterationInfo]):
    """An ``iteration_callback`` reporting cost and violation per IPOPT iteration."""
    Sparsity = casadi.Sparsity
    inputs = [Sparsity.dense(n, 1), Sparsity.dense(1, 1), Sparsity.dense(m, 1),
              Sparsity.dense(n, 1), Sparsity.dense(m, 1), Sparsity.dense(0, 1)]

    def report(x, f, g, lam_x, lam_g, lam_p):
        ev = wrapped.at(x)
        info = IterationInfo(iteration=len(records), f=float(f[0]),
                             max_violation=ev.max_violation, step_norm=float("nan"),
                             kkt=float("nan"), merit=float(f[0]), alpha=float("nan"),
                             penalty=float("nan"), elastic=False, qp_iterations=0, hessian="I")
        records.append(info)
        callback(info)
        return [0.0]

    return NumpyCallback("progress", inputs, [Sparsity.dense(1, 1)], report)
