"""Dense line-search SQP with ProxSuite QP subproblems (the design's solver).

It solves the :class:`~fictload.solvers.problem.NLPProblem`; see there for the problem, the
multiplier signs and the KKT measure.

Algorithm (one major iteration at ``x_k``; ``v(x)`` is the largest constraint violation
and ``m(p)`` the largest violation of the constraints linearised at ``x_k``):

1. Solve the QP  ``min 0.5 p'Bp + g'p  s.t.  J_eq p = -c_eq,
   l_in - c_in <= J_in p <= u_in - c_in,  lb - x <= p <= ub - x``
   with ``B`` a damped-BFGS or Gauss-Newton approximation of the Lagrangian Hessian; with
   ``problem.second_order`` the Gauss-Newton variant switches to the exact Hessian on the
   null space of the active constraints (curvature floored relative to Gauss-Newton's)
   after every step the line search took whole (:meth:`_SQPSolver._newton_hessian`).
   QPs are solved by :class:`fictload.solvers.qp.DenseQP` (ProxSuite on a working set of rows,
   warm-started; exact).
2. Elastic mode (after SNOPT): if that QP is not solved (infeasible linearisation, or
   ProxSuite's iteration cap) or its multipliers explode (nearly inconsistent
   linearisation), switch to the relaxed QP  ``min 0.5 p'Bp + g'p + mu * m(p)`` with a
   single slack ``t >= m(p)``, and stay in elastic mode until ``x`` is feasible.
   ``mu`` is raised until the step removes a fair share of the linearised violation that
   a proximal feasibility step ``p_F = argmin m(p) + 0.5 v |p|^2`` removes (steering, after
   Byrd, Nocedal & Waltz). ``p_F = 0`` at an infeasible ``x`` means that ``x`` is a
   stationary point of ``v``: the problem is reported (locally) infeasible.
3. Armijo backtracking on the exact penalty merit ``phi(x) = f(x) + mu * v(x)``; ``mu`` is
   increased whenever needed to make the step a descent direction (Nocedal & Wright,
   eq. 18.36), and up to ``max_corrections`` successive second-order corrections are tried
   when the full step fails (avoids the Maratos effect).

The l-infinity (not l1) violation is used throughout because its elastic QP needs one
slack instead of two per constraint row, which matters with hundreds of torque-limit rows.
The solver stops on the KKT conditions, scaled by ``max(1, ||grad f||_inf)``, evaluated at
``x_k`` with the multipliers of the QP solved there.

Iterates always satisfy the bounds ``lb <= x <= ub`` (``x0`` is clipped).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .problem import (
    Evaluation,
    IterationInfo,
    Multipliers,
    NLPProblem,
    SQPOptions,
    SQPResult,
    Status,
    constraint_violation,
    evaluate,
    kkt_residual,
)
from .qp import BIG as _BIG
from .qp import DenseQP, QPSolution
from .threads import single_threaded

# --------------------------------------------------------------------------------------
# QP subproblems
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Step:
    p: np.ndarray
    multipliers: Multipliers
    linear_violation: float  # largest violation of the linearised constraints at p
    elastic: bool
    penalty: float
    infeasible: bool = False


# --------------------------------------------------------------------------------------
# SQP driver
# --------------------------------------------------------------------------------------


def _positive_definite(B: np.ndarray, relative: float) -> np.ndarray:
    """Nearest symmetric matrix with eigenvalues >= relative * max(1, largest)."""
    B = 0.5 * (B + B.T)
    # Gershgorin's bound caps the largest eigenvalue, so a Cholesky factor of B - floor I
    # proves the floor holds without the eigendecomposition (10 ms at n = 260).
    bound = float(np.max(np.sum(np.abs(B), axis=1)))
    try:
        np.linalg.cholesky(B - relative * max(1.0, bound) * np.eye(len(B)))
        return B
    except np.linalg.LinAlgError:
        pass
    values, vectors = np.linalg.eigh(B)
    floor = relative * max(1.0, float(values.max()))
    if values.min() >= floor:
        return B
    return (vectors * np.maximum(values, floor)) @ vectors.T


def _damped_bfgs_update(B: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Powell-damped BFGS update; keeps ``B`` positive definite whatever ``s'y`` is."""
    Bs = B @ s
    sBs = float(s @ Bs)
    sy = float(s @ y)
    if sBs <= 1e-300:
        return B
    theta = 1.0 if sy >= 0.2 * sBs else 0.8 * sBs / (sBs - sy)
    r = theta * y + (1.0 - theta) * Bs
    B_new = B - np.outer(Bs, Bs) / sBs + np.outer(r, r) / float(s @ r)
    return 0.5 * (B_new + B_new.T)


@dataclass
class _SQPState:
    ev: Evaluation
    B: np.ndarray
    penalty: float
    elastic: bool = False
    bfgs_scaled: bool = False
    damping: float = 0.0
    newton: bool = False  # the current B is the exact reduced Hessian
    full_step: bool = False  # the last line search accepted (nearly) the full step
    floor: float = 0.1  # the Newton floor in use (see SQPOptions.newton_floor_decay)
    last_kkt: float = np.inf  # KKT residual of the previous iterate
    # Multipliers of the last regular (non-elastic) step: the curvature term's weights.
    curvature_mult: Multipliers | None = None
    # The current run of elastic steps: its length and the violation where it began.
    elastic_run: int = 0
    elastic_from: float = np.inf
    restorations: int = 0
    unrestored: bool = False  # a restoration found no feasible point
    recent: list[tuple[float, float]] = field(default_factory=list)  # (f, v) of past iterates
    n_evaluations: int = 1
    history: list[IterationInfo] = field(default_factory=list)


class _SQPSolver:
    """Holds the problem, options and QP objects of one :func:`solve_sqp` run."""

    def __init__(self, problem: NLPProblem, options: SQPOptions):
        self.problem = problem
        self.options = options
        self._qps: dict[tuple[str, bool], DenseQP] = {}
        # ProxSuite iterations of the current major iteration: total, largest QP, QPs.
        self._tally = [0, 0, 0]

    # ---- QP plumbing -----------------------------------------------------------------

    def _qp(self, role: str, n: int, n_eq: int, n_in: int,
            detect_infeasibility: bool) -> DenseQP:
        """The QP object (and warm-start memory) of one kind of subproblem.

        ``role`` keeps the step, feasibility and elastic QPs apart: they are different
        problems, and a QP warm-started from another one's solution was measured to take
        26,061 ProxSuite iterations where a cold start took 120 (4-link arm,
        ``benchmarks/solver-tuning.md``).
        """
        key = (role, detect_infeasibility)
        if key not in self._qps:
            opts = self.options
            step = role == "step"
            self._qps[key] = DenseQP(n, n_eq, n_in, tol=opts.qp_tol,
                                     max_iter=min(opts.qp_max_iter, opts.qp_step_max_iter)
                                     if step else opts.qp_max_iter,
                                     max_iter_in=min(opts.qp_max_inner_iter,
                                                     opts.qp_step_max_inner_iter)
                                     if step else opts.qp_max_inner_iter,
                                     detect_infeasibility=detect_infeasibility,
                                     screening=opts.qp_screening,
                                     max_radius=opts.qp_working_radius,
                                     row_scaling=opts.qp_row_scaling and role == "step")
        return self._qps[key]

    def _counted(self, sol: QPSolution) -> QPSolution:
        self._tally[0] += sol.iterations
        self._tally[1] = max(self._tally[1], sol.iterations)
        self._tally[2] += 1
        return sol

    def _linear_violation(self, ev: Evaluation, p: np.ndarray) -> float:
        pb = self.problem
        return float(np.max(constraint_violation(ev.c_eq + ev.J_eq @ p, ev.c_in + ev.J_in @ p,
                                                  pb.l_in, pb.u_in), initial=0.0))

    def _regular_qp(self, ev: Evaluation, B: np.ndarray, c_eq: np.ndarray, c_in: np.ndarray,
                    detect_infeasibility: bool = True) -> QPSolution:
        """QP with the constraints linearised at ``ev`` but constant terms ``c_eq, c_in``."""
        pb = self.problem
        return self._counted(self._qp("step", pb.n, pb.n_eq, pb.n_in,
                                      detect_infeasibility).solve(
            B, ev.grad, ev.J_eq, -c_eq, ev.J_in, pb.l_in - c_in, pb.u_in - c_in,
            pb.lb - ev.x, pb.ub - ev.x))

    def _elastic_qp(self, ev: Evaluation, H: np.ndarray, g: np.ndarray,
                    weight: float, role: str = "elastic") -> QPSolution:
        """``min 0.5 p'Hp + g'p + weight * m(p)`` over ``lb - x <= p <= ub - x``.

        ``m(p)``, the largest violation of the linearised constraints, is modelled by one
        slack ``t >= 0`` with ``|c_eq + J_eq p| <= t`` and
        ``l_in - t <= c_in + J_in p <= u_in + t``, i.e. ``2 (n_eq + n_in)`` one-sided rows
        on ``w = [p, t]``. (An l1 model needs two slacks per row: 721 instead of 92 QP
        variables in a 7-joint planning test, and seconds per dense solve.) The returned
        ``x`` is ``p`` only, and each constraint's multiplier is the sum over its two rows.
        """
        pb = self.problem
        n, me, mi = pb.n, pb.n_eq, pb.n_in
        # Dividing the objective by a large weight keeps ProxSuite converging (measured:
        # weight 3e7 hit the iteration cap unscaled, 9 iterations scaled). The slack gets a
        # little curvature, relative to H so as not to spoil its conditioning, because
        # ProxSuite stalls on degenerate LP-like subproblems.
        scale = max(1.0, weight)
        H_w = np.zeros((n + 1, n + 1))
        H_w[:n, :n] = H / scale
        H_w[n, n] = 1e-6 * max(1.0, float(np.max(np.diag(H_w))))
        g_w = np.append(g / scale, weight / scale)
        J = np.vstack([ev.J_eq, ev.J_in])
        # Each row divided by the norm of its gradient (at least 1), slack column with it:
        # the same QP, but the path rows (gradients ~5e3 in units of the tube's
        # half-width) no longer dwarf the torque rows (~1) and the +-1 slack column. On a
        # feasibility QP of the 3R task at 9,903 N: 28,090 ProxSuite iterations to the cap
        # unscaled, 86 scaled.
        norms = np.maximum(np.linalg.norm(J, axis=1), 1.0)
        slack = 1.0 / norms[:, None]
        C_w = np.block([[J * slack, -slack], [J * slack, slack]])
        big = np.full(me + mi, _BIG)
        # Rows [J, -1] / r: c + Jp - t <= upper; rows [J, +1] / r: c + Jp + t >= lower.
        upper = np.concatenate([-ev.c_eq, pb.u_in - ev.c_in])
        lower = np.concatenate([-ev.c_eq, pb.l_in - ev.c_in])
        upper = np.where(upper >= _BIG, _BIG, upper / norms)
        lower = np.where(lower <= -_BIG, -_BIG, lower / norms)
        lb_w = np.append(pb.lb - ev.x, 0.0)
        ub_w = np.append(pb.ub - ev.x, _BIG)
        # Feasible by construction: never let ProxSuite claim otherwise.
        qp = self._qp(role, n + 1, 0, 2 * (me + mi), detect_infeasibility=False)
        if role == "elastic":
            # Cold: the previous elastic QP had another penalty (or another x), and warm
            # from it one took 4,667 ProxSuite iterations to the cap where a cold start
            # took 39 (zoo z09).
            qp.forget()
        sol = self._counted(qp.solve(
            H_w, g_w, np.zeros((0, n + 1)), np.zeros(0), C_w,
            np.concatenate([-big, lower]), np.concatenate([upper, big]), lb_w, ub_w))
        rows = scale * (sol.z_in[: me + mi] + sol.z_in[me + mi:]) / norms
        return QPSolution(solved=sol.solved, status=sol.status, iterations=sol.iterations,
                          x=sol.x[:n], y=rows[:me], z_in=rows[me:],
                          z_box=scale * sol.z_box[:n], rows=sol.rows)

    # ---- search direction ------------------------------------------------------------

    def _acceptable(self, ev: Evaluation, sol: QPSolution, B: np.ndarray) -> bool:
        """Whether a regular QP step can be used: solved, with multipliers of sane size.

        Stationarity of the QP, ``g + B p + J' lambda = 0``, ties the multipliers to
        ``g + B p``: they explode against that only where active rows are nearly dependent
        (a nearly inconsistent linearisation). Judged against ``||g||`` alone, multipliers
        that a large ``B`` produces legitimately sent consistent QPs to elastic mode (the
        4-link arm of ``benchmarks/solver-tuning.md``: 3.4e4 with the actual ``B``, 2.7
        with Gauss-Newton).
        """
        if not sol.solved:
            return False
        scale = max(1.0, float(np.max(np.abs(ev.grad))), float(np.max(np.abs(B @ sol.x))))
        largest = max(np.max(np.abs(sol.y), initial=0.0), np.max(np.abs(sol.z_in), initial=0.0))
        return largest <= self.options.multiplier_limit * scale

    def _qp_step(self, ev: Evaluation, sol: QPSolution, elastic: bool, penalty: float,
                 infeasible: bool = False) -> _Step:
        return _Step(p=sol.x, multipliers=Multipliers(sol.y, sol.z_in, sol.z_box),
                     linear_violation=self._linear_violation(ev, sol.x), elastic=elastic,
                     penalty=penalty, infeasible=infeasible)

    def _consistent(self, ev: Evaluation, p_F: np.ndarray, residual: float,
                    weight: float) -> bool:
        """Whether the linearisation at ``ev`` is consistent (its LP minimum of ``m`` is 0).

        The proximal step ``p_F`` leaves ``m(p_F) > 0`` even then (its ``0.5 v |p|^2`` term;
        0.005 where the LP minimum was 0 on the 4-link arm). A few proximal-point
        iterations ``p <- argmin m(p) + 0.5 v |p - p_prev|^2`` converge to a minimiser of
        the polyhedral ``m`` (finitely), so they tell consistency apart; they run only when
        ``p_F`` already removes half the violation.
        """
        opts = self.options
        if residual <= 0.1 * opts.feasibility:
            return True
        if residual > 0.5 * ev.violation:
            return False
        n = self.problem.n
        for _ in range(opts.consistency_iterations):
            refined = self._elastic_qp(ev, weight * np.eye(n), -weight * p_F, 1.0,
                                       "feasibility")
            if not refined.solved:
                return False
            p_F = refined.x
            last, residual = residual, self._linear_violation(ev, p_F)
            if residual <= 0.1 * opts.feasibility:
                return True
            if residual > 0.5 * last:
                return False  # not converging to 0: an LP minimum above it
        return False

    def _step(self, state: _SQPState) -> _Step | None:
        """Search direction at the current iterate, or None if no QP could be solved."""
        ev, opts = state.ev, self.options
        if ev.max_violation <= opts.feasibility:
            state.elastic = False
        multipliers_exploded = False
        if not state.elastic:
            sol = self._regular_qp(ev, state.B, ev.c_eq, ev.c_in)
            if self._acceptable(ev, sol, state.B):
                return self._qp_step(ev, sol, False, state.penalty)
            # Stay elastic until feasible or consistent: near an infeasible point the
            # regular QP is (nearly) inconsistent every time and only burns ProxSuite
            # iterations.
            state.elastic = True
            multipliers_exploded = sol.solved

        # Proximal feasibility step p_F = argmin m(p) + 0.5 v |p|^2 over the box: p_F = 0
        # exactly when x is a stationary point of the violation v, and |p_F| ~ |grad v| / v
        # is invariant to the scale of the constraints. (The unit-box LP usually used for
        # this made ProxSuite hit its iteration cap.)
        n = self.problem.n
        # The proximal weight is floored: with v -> 0 the subproblem turns into a degenerate
        # LP on which ProxSuite was seen to hit its iteration cap.
        weight = max(ev.violation, 1e-3)
        feasibility = self._elastic_qp(ev, weight * np.eye(n), np.zeros(n), 1.0,
                                       "feasibility")
        if feasibility.solved:
            feasibility_length = float(np.max(np.abs(feasibility.x)))
            residual = self._linear_violation(ev, feasibility.x)
            achievable = max(0.0, ev.violation - residual)
        else:
            # No certificate either way: steer on the elastic QP alone.
            feasibility_length, achievable, residual = np.inf, 0.0, np.inf
        if (feasibility.solved and ev.max_violation > opts.feasibility
                and feasibility_length <= opts.infeasibility_tol
                and achievable <= 0.01 * ev.violation):
            # The feasibility QP's multipliers certify it: J' lambda + z_box ~ 0. (A short
            # p_F alone is no certificate: just above the tolerance, a step of 1e-7 removes
            # the whole violation; after a restoration to 2e-6 that called a feasible zoo
            # task infeasible.)
            return self._qp_step(ev, feasibility, True, state.penalty, infeasible=True)

        if (not multipliers_exploded and feasibility.solved
                and self._consistent(ev, feasibility.x, residual, weight)):
            # The linearisation is consistent after all (ProxSuite's infeasibility verdict
            # can be wrong, or we got here by staying elastic): re-solve the regular QP
            # without infeasibility detection.
            sol = self._regular_qp(ev, state.B, ev.c_eq, ev.c_in, detect_infeasibility=False)
            if self._acceptable(ev, sol, state.B):
                state.elastic = False
                return self._qp_step(ev, sol, False, state.penalty)

        # Steering: raise the penalty until the step removes a fair share of the violation
        # that a step of its length could remove (m is convex, so the step t * p_F,
        # 0 <= t <= 1, removes at least t * achievable). (Without the length ratio, as in
        # Byrd, Nocedal & Waltz, the 3R task at 9,903 N took the same first 38 steps.)
        penalty = state.penalty
        step = None
        for _ in range(8):
            sol = self._elastic_qp(ev, state.B, ev.grad, penalty)
            if not sol.solved:
                break
            step = self._qp_step(ev, sol, True, penalty)
            ratio = min(1.0, float(np.max(np.abs(sol.x))) / max(feasibility_length, 1e-300))
            if (penalty >= opts.max_penalty
                    or ev.violation - step.linear_violation >= 0.1 * ratio * achievable):
                break
            penalty = min(10.0 * penalty, opts.max_penalty)
        if step is None:
            if not feasibility.solved:
                return None
            # Fall back on the feasibility step, a descent direction of the violation.
            step = self._qp_step(ev, feasibility, True, penalty)
        return step

    def _updated_penalty(self, ev: Evaluation, step: _Step, B: np.ndarray) -> float:
        """Smallest increase of ``mu`` making the step a descent direction of the merit.

        Nocedal & Wright (18.36): ``mu >= (g'p + 0.5 p'Bp) / ((1 - 0.1) (v - m(p)))``
        guarantees ``D phi <= -0.1 mu (v - m(p)) - 0.5 p'Bp``.
        """
        p = step.p
        decrease = ev.violation - step.linear_violation
        model = float(ev.grad @ p + 0.5 * p @ B @ p)
        penalty = step.penalty
        # The exact-penalty threshold of the l-infinity merit is the l1 norm of the
        # multipliers (its dual norm); beyond it the merit only gets harder to decrease.
        # Not on an elastic step: there the multipliers sum to the elastic weight by
        # construction, so the rule would raise mu by 10 % on every elastic step (1.1^36 on
        # the 4-link arm's 36 elastic steps); the steering rule has set mu there.
        if not step.elastic:
            dual = float(np.abs(step.multipliers.eq).sum()
                         + np.abs(step.multipliers.ineq).sum())
            penalty = min(max(penalty, 1.1 * dual), self.options.max_penalty)
        # The model-based rule only while clearly infeasible: at v ~ 1e-9 it divides by
        # round-off and was seen to push mu to 1e5, which stalls the line search.
        if (ev.max_violation > self.options.feasibility
                and decrease > 1e-14 * max(1.0, ev.violation) and model > 0.0):
            required = model / (0.9 * decrease)
            if required > penalty:
                penalty = min(1.1 * required, self.options.max_penalty)
        return penalty

    # ---- line search -----------------------------------------------------------------

    def _trial(self, state: _SQPState, x: np.ndarray) -> Evaluation | None:
        pb = self.problem
        ev = evaluate(pb, np.clip(x, pb.lb, pb.ub))
        state.n_evaluations += 1
        return ev if ev.finite else None

    def _second_order_correction(self, state: _SQPState, trial: Evaluation,
                                 p: np.ndarray) -> np.ndarray | None:
        """Step whose linearised constraints match the curvature seen at ``x + p``."""
        ev = state.ev
        sol = self._regular_qp(ev, state.B, trial.c_eq - ev.J_eq @ p, trial.c_in - ev.J_in @ p)
        return sol.x if sol.solved else None

    def _line_search(self, state: _SQPState, step: _Step,
                     penalty: float) -> tuple[Evaluation, float] | None:
        """Armijo backtracking on ``f + penalty * v``; returns the new point and ``alpha``."""
        ev, opts = state.ev, self.options
        p = step.p
        merit0 = ev.f + penalty * ev.violation
        slope = float(ev.grad @ p) - penalty * (ev.violation - step.linear_violation)
        slope = min(slope, 0.0)
        # Allowance for round-off in the merit and, for regular steps, for the QP's own
        # constraint residual (m(p) is exactly 0 in exact arithmetic). Without the latter,
        # steps of size ~sqrt(qp_tol) near the solution fail the test and SQP stalls.
        noise = 10.0 * np.finfo(float).eps * max(1.0, abs(merit0))
        if not step.elastic:
            noise += penalty * step.linear_violation
        # Non-monotone acceptance (Grippo, Lampariello & Lucidi): compare with the worst of
        # the last few merits, so that a step along curved constraints that raises the
        # violation a little (the Maratos effect) is not cut to a few per mille.
        reference = max([merit0, *(f + penalty * v for f, v in state.recent[-4:])])
        alpha = 1.0
        for attempt in range(opts.max_line_search):
            trial = self._trial(state, ev.x + alpha * p)
            if trial is not None:
                merit = trial.f + penalty * trial.violation
                if merit <= reference + opts.armijo * alpha * slope + noise:
                    state.recent.append((ev.f, ev.violation))
                    return trial, alpha
                if (attempt == 0 and opts.second_order_correction and not step.elastic
                        and trial.violation > ev.violation):
                    # Successive corrections, each from the constraint values at the last
                    # corrected point: along the curved path rows one correction often
                    # leaves a violation that the penalty prices above the cost decrease.
                    current, shift = trial, p
                    for _ in range(opts.max_corrections):
                        corrected = self._second_order_correction(state, current, shift)
                        if corrected is None:
                            break
                        soc_trial = self._trial(state, ev.x + corrected)
                        if soc_trial is None:
                            break
                        if (soc_trial.f + penalty * soc_trial.violation
                                <= reference + opts.armijo * slope + noise):
                            state.recent.append((ev.f, ev.violation))
                            return soc_trial, 1.0
                        if soc_trial.violation >= current.violation:
                            break
                        current, shift = soc_trial, corrected
                # Safeguarded minimiser of the quadratic through merit0, slope and merit.
                curvature = merit - merit0 - slope * alpha
                shrink = -slope * alpha / (2.0 * curvature) if curvature > 0.0 else 0.5
                alpha *= min(0.5, max(0.1, shrink))
            else:
                alpha *= 0.5
        return None

    # ---- Hessian ---------------------------------------------------------------------

    def _gauss_newton(self, ev: Evaluation) -> np.ndarray:
        if ev.J_r is None:
            raise ValueError("hessian='gauss_newton' needs problem.residual")
        gn = ev.J_r.T @ ev.J_r
        shift = self.options.gauss_newton_regularization * max(1.0, float(np.max(np.diag(gn))))
        return gn + shift * np.eye(self.problem.n)

    def _updated_hessian(self, state: _SQPState, new: Evaluation, mult: Multipliers,
                         curvature_mult: Multipliers | None) -> None:
        """The next ``B``. ``mult``: the step's multipliers (BFGS); ``curvature_mult``:
        those of the last regular step, the weights of the constraints' curvature (None:
        none yet). Elastic multipliers sum to the elastic weight whatever the curvature,
        and fed into ``B`` they inflated it (largest diagonal 1.7e3 -> 1.2e5 on the 4-link
        arm), the next multipliers with it."""
        if self.options.hessian == "gauss_newton":
            gauss_newton = self._gauss_newton(new)
            B = gauss_newton
            if curvature_mult is None:
                curvature_mult = Multipliers(np.zeros(self.problem.n_eq),
                                             np.zeros(self.problem.n_in),
                                             np.zeros(self.problem.n))
            mult = curvature_mult
            if self.problem.curvature is not None:
                B = B + self.problem.curvature(new.x, mult.eq, mult.ineq)
            # Levenberg-Marquardt damping: Gauss-Newton is nearly flat along redundant
            # directions, where the QP then slides far along linearised (curved)
            # constraints; the damping grows while the line search has to cut steps.
            scale = max(1.0, float(np.max(np.abs(np.diag(B)))))
            state.B = _positive_definite(B + state.damping * scale * np.eye(len(B)),
                                         self.options.gauss_newton_regularization)
            # Not for an elastic step (the next one is elastic while x stays infeasible): the
            # null space of the "active" rows of an inconsistent linearisation is no
            # reduced Hessian, and on the 3R task with a constraint-load bound such an
            # elastic QP took ProxSuite 37,864 iterations (3 s of a 3.7 s short solve).
            elastic_next = state.elastic and new.max_violation > self.options.feasibility
            state.newton = (self.problem.second_order is not None and state.full_step
                            and not elastic_next)
            if state.newton:
                state.B = self._newton_hessian(new, mult, self._active_rows(mult),
                                               gauss_newton, state.B, state.floor)
            return
        old = state.ev
        s = new.x - old.x
        # Box multipliers are constant terms of the Lagrangian gradient and cancel.
        y = (new.grad - old.grad + (new.J_eq - old.J_eq).T @ mult.eq
             + (new.J_in - old.J_in).T @ mult.ineq)
        sy = float(s @ y)
        if not state.bfgs_scaled and sy > 0.0:
            # Give the initial identity the curvature s'y / s's seen along the first step
            # (Shanno-Phua's larger y'y / s'y took 3x more iterations on a planning problem).
            state.B = (sy / float(s @ s)) * np.eye(self.problem.n)
            state.bfgs_scaled = True
        state.B = _damped_bfgs_update(state.B, s, y)

    def _active_rows(self, mult: Multipliers) -> np.ndarray:
        """Indices of the inequality rows and bounds (offset by n_in) with a multiplier."""
        floor = 1e-12 * max(1.0, float(np.max(np.abs(mult.ineq), initial=0.0)),
                            float(np.max(np.abs(mult.box), initial=0.0)))
        return np.concatenate([np.flatnonzero(np.abs(mult.ineq) > floor),
                               self.problem.n_in + np.flatnonzero(np.abs(mult.box) > floor)])

    def _newton_hessian(self, ev: Evaluation, mult: Multipliers, active: np.ndarray,
                        gauss_newton: np.ndarray, fallback: np.ndarray,
                        floor: float | None = None) -> np.ndarray:
        """Exact Lagrangian Hessian on the null space Z of the active constraints.

        ``B = Z M Z' + Q G Q`` with ``G`` the Gauss-Newton matrix in use (``fallback``),
        ``Q = I - ZZ'`` and ``M`` the reduced exact Hessian ``Z'HZ`` with its curvature
        floored *relative to Gauss-Newton's*: the generalised eigenvalues of
        ``(Z'HZ, Z'GZ)`` are raised to at least ``floor`` (``options.newton_floor``,
        lowered while uncut Newton steps converge only linearly). The reduced
        Hessian is what decides convergence: with Gauss-Newton alone it converged linearly
        on planning problems, whose torques are large residuals. An absolute eigenvalue
        floor let directions of small or negative exact curvature produce steps of several
        radians that the line search cut to 1 %; floored relative to Gauss-Newton's
        curvature the steps stay sensible from the start (``benchmarks/solver-tuning.md``).
        Unlike the usual ``H + rho J_a'J_a`` convexification, this needs no large ``rho``
        (seen at 1e5-1e6, which made the QPs ill-conditioned and ProxSuite fail). The cross
        terms ``Z'HY`` are dropped, as in reduced-Hessian SQP.
        """
        pb, n = self.problem, self.problem.n
        exact = gauss_newton + pb.second_order(ev.x, mult.eq, mult.ineq)
        rows = active[active < pb.n_in]
        bounds = active[active >= pb.n_in] - pb.n_in
        J = np.vstack([ev.J_eq, ev.J_in[rows], np.eye(n)[bounds]])
        if len(J):
            _, singular, vt = np.linalg.svd(J)
            rank = int(np.sum(singular > 1e-10 * max(singular[0], 1e-300)))
            Z = vt[rank:].T
        else:
            Z = np.eye(n)
        if Z.shape[1] == 0:
            return fallback
        # Generalised eigenvalues of (Z'HZ, Z'GZ) through G's Cholesky factor: M = L T L'.
        factor = np.linalg.cholesky(Z.T @ fallback @ Z)
        scaled = np.linalg.solve(factor, np.linalg.solve(factor, Z.T @ exact @ Z).T)
        values, vectors = np.linalg.eigh(0.5 * (scaled + scaled.T))
        lifted = factor @ vectors
        floor = self.options.newton_floor if floor is None else floor
        reduced = (lifted * np.maximum(values, floor)) @ lifted.T
        Q = np.eye(n) - Z @ Z.T
        B = Z @ reduced @ Z.T + Q @ fallback @ Q
        return 0.5 * (B + B.T)

    # ---- main loop -------------------------------------------------------------------

    def run(self, x0: np.ndarray) -> SQPResult:
        start, self._cpu_start = time.perf_counter(), time.process_time()
        pb, opts = self.problem, self.options
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (pb.n,):
            raise ValueError(f"x0 must have shape ({pb.n},), got {x0.shape}")
        ev = evaluate(pb, np.clip(x0, pb.lb, pb.ub))
        if not ev.finite:
            raise ValueError("objective, gradient or constraints are not finite at x0")
        B = self._gauss_newton(ev) if opts.hessian == "gauss_newton" else np.eye(pb.n)
        state = _SQPState(ev=ev, B=B, penalty=opts.initial_penalty, floor=opts.newton_floor)
        if opts.verbose:
            print(IterationInfo.header())

        mult = Multipliers(np.zeros(pb.n_eq), np.zeros(pb.n_in), np.zeros(pb.n))
        kkt = np.inf
        for k in range(opts.max_iter + 1):
            ev = state.ev
            step = self._step(state)
            if step is None:
                return self._result(state, k, mult, kkt, "error",
                                    "QP subproblem could not be solved", start)
            mult = step.multipliers
            kkt = kkt_residual(pb, ev, mult)
            penalty = self._updated_penalty(ev, step, state.B)
            p_norm = float(np.max(np.abs(step.p)))

            status, message = None, ""
            if ev.max_violation <= opts.feasibility and kkt <= opts.tolerance:
                status, message = "optimal", "KKT conditions satisfied"
            elif step.infeasible:
                status, message = "infeasible", (
                    "constraints cannot be satisfied: x is a stationary point of the "
                    "constraint violation")
            elif p_norm <= opts.step_tol * (1.0 + float(np.max(np.abs(ev.x)))):
                # A vanishing step is no optimality proof: only the KKT test is (a wrong
                # gradient or a degenerate QP stalls the steps anywhere). KKT held, the
                # first test above would have said "optimal".
                if ev.max_violation <= opts.feasibility:
                    status, message = "error", (
                        f"step below tolerance at a feasible point that is not a KKT point "
                        f"(kkt residual {kkt:.1e} > {opts.tolerance:.0e})")
                else:
                    status, message = "error", "step below tolerance at an infeasible point"
            elif k == opts.max_iter:
                status, message = "iteration_limit", f"reached max_iter={opts.max_iter}"
            if status is not None:
                self._record(state, k, 0.0, kkt, penalty, 0.0, step)
                return self._result(state, k, mult, kkt, status, message, start)

            searched = self._line_search(state, step, penalty)
            if searched is None:
                self._record(state, k, 0.0, kkt, penalty, 0.0, step)
                return self._result(state, k, mult, kkt, "error",
                                    f"line search failed (kkt residual {kkt:.1e})", start)
            new, alpha = searched
            self._record(state, k, float(np.max(np.abs(new.x - ev.x))), kkt, penalty, alpha,
                         step)
            if self.options.hessian == "gauss_newton":
                # The damping cap: damping cannot shorten a step that the linearised
                # constraints force, and a large one inflates the multipliers (through B)
                # until consistent QPs look inconsistent (solver-tuning.md, 4-link arm).
                state.damping = (min(max(10.0 * state.damping, 1e-6), opts.max_damping)
                                 if alpha < 0.5
                                 else 0.3 * state.damping if state.damping > 1e-9 else 0.0)
                # Newton steps only after a step the line search did not cut: far from the
                # solution (cut steps) the exact curvature misguides, Gauss-Newton does not.
                state.full_step = alpha >= 0.5
                # A floored reduced Hessian shortens the steps along flat directions (a
                # redundant arm's self-motion): whole Newton steps that do not halve the
                # KKT residual lower the floor, a cut step restores it.
                if alpha < 0.5 or not state.newton:
                    state.floor = self.options.newton_floor
                elif alpha == 1.0 and kkt > 0.5 * state.last_kkt:
                    state.floor = max(state.floor * self.options.newton_floor_decay,
                                      min(self.options.newton_floor_min,
                                          self.options.newton_floor))
            state.last_kkt = kkt
            if not step.elastic:
                state.curvature_mult = mult
            self._updated_hessian(state, new, mult, state.curvature_mult)
            state.ev, state.penalty = new, penalty
            self._restore_if_stalled(state, step, ev)
            if state.unrestored:
                return self._result(state, k + 1, mult, kkt, "error",
                                    "elastic mode stalled and the feasibility restoration "
                                    "found no feasible point", start)
        raise AssertionError("unreachable: the loop returns at k == max_iter")

    def _restore_if_stalled(self, state: _SQPState, step: _Step, old: Evaluation) -> None:
        """Feasibility restoration (``problem.restoration``) after a stalled run of
        elastic steps; the solve goes on from the restored point with a fresh Hessian.

        An inconsistent linearisation near a thin feasible set (the 3R task at 9,903 N,
        1 % below the infeasible 10 kN) kept the SQP elastic for 190 iterations with
        the violation creeping 3e-3 -> 1e-3, on elastic QPs of up to 33,000 ProxSuite
        iterations; a phase-1 solve there finds a feasible motion in a second.
        """
        opts, pb = self.options, self.problem
        if not step.elastic or state.ev.max_violation <= opts.feasibility:
            state.elastic_run, state.elastic_from = 0, np.inf
            return
        if state.elastic_run == 0:
            state.elastic_from = old.violation
        state.elastic_run += 1
        if (pb.restoration is None or state.restorations >= opts.max_restorations
                or state.elastic_run < opts.elastic_stall
                or state.ev.violation <= 0.5 * state.elastic_from):
            return
        state.restorations += 1
        state.elastic_run, state.elastic_from = 0, np.inf
        restored = pb.restoration(state.ev.x.copy())
        ev = None if restored is None else self._trial(state, np.asarray(restored, dtype=float))
        # A restored point within ten tolerances will do: the regular QP there is
        # consistent, and the next steps reach the tolerance.
        if ev is None or ev.max_violation > 10.0 * opts.feasibility:
            state.unrestored = True
            return
        state.ev, state.elastic, state.damping = ev, False, 0.0
        state.recent.clear()
        state.full_step, state.newton, state.curvature_mult = False, False, None
        state.B = self._gauss_newton(ev) if opts.hessian == "gauss_newton" else np.eye(pb.n)
        state.bfgs_scaled = False

    def _record(self, state: _SQPState, k: int, step_norm: float, kkt: float, penalty: float,
                alpha: float, step: _Step) -> None:
        ev = state.ev
        info = IterationInfo(iteration=k, f=ev.f, max_violation=ev.max_violation,
                             step_norm=step_norm, kkt=kkt, merit=ev.f + penalty * ev.violation,
                             alpha=alpha, penalty=penalty, elastic=step.elastic,
                             qp_iterations=self._tally[0], qp_largest=self._tally[1],
                             qp_count=self._tally[2],
                             hessian="B" if self.options.hessian == "bfgs"
                             else "N" if state.newton else "G")
        self._tally = [0, 0, 0]
        state.history.append(info)
        if self.options.verbose:
            print(info.format())
        if self.options.callback is not None:
            self.options.callback(info)

    def _result(self, state: _SQPState, k: int, mult: Multipliers, kkt: float, status: Status,
                message: str, start: float) -> SQPResult:
        ev = state.ev
        if state.restorations:
            message += f" ({state.restorations} feasibility restoration(s) tried)"
        return SQPResult(x=ev.x.copy(), f=ev.f, status=status, iterations=k, multipliers=mult,
                         kkt_residual=float(kkt), max_violation=ev.max_violation,
                         wall_time=time.perf_counter() - start,
                         cpu_time=time.process_time() - self._cpu_start,
                         history=tuple(state.history), message=message,
                         n_evaluations=state.n_evaluations)


@single_threaded
def solve_sqp(problem: NLPProblem, x0: np.ndarray,
              options: SQPOptions | None = None) -> SQPResult:
    """Solves ``problem`` with the SQP method described in the module docstring.

    Args:
        problem: The nonlinear program.
        x0: Starting point, shape ``(n,)``; clipped into the bounds.
        options: Solver settings; defaults to ``SQPOptions()``.

    Returns:
        The result; check ``status`` (never raises for numerical failures).

    Raises:
        ValueError: On inconsistent array sizes, returned either by the problem callbacks
            or passed in ``x0``, or when ``x0`` gives non-finite values.
    """
    return _SQPSolver(problem, options or SQPOptions()).run(x0)
