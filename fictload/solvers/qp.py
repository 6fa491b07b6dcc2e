"""Dense convex QPs for the SQP driver: ProxSuite with constraint generation.

Problem::

    minimise    0.5 x'Hx + g'x
    subject to  Ax = b,   lower <= Cx <= upper,   lb <= x <= ub.

ProxSuite's dense solver costs in proportion to the rows it sees, and of the ~250 rows of a
planning QP (torque limits and path rows at every sample, variable bounds) only 20–30 are
active. So :class:`DenseQP` solves the QP on a *working set* of rows — the rows active at
its previous solve and those whose bound lies within a few previous step lengths (capped
by ``max_radius``) of ``x = 0`` — then checks every other row at the solution and
re-solves, warm, with the violated ones added. This is exact: when no left-out row is
violated the working set's solution is the full QP's solution (its KKT conditions hold
with zero multipliers on the left-out rows), and an infeasible working set proves the full
QP infeasible.

Variable bounds are handed to ProxSuite as ordinary rows (identity rows), not through its
``box_constraints`` option: a warm start cannot carry box duals (``solve(x, y, z)`` takes
``z`` of the general rows only), and the box variant was seen to come back
PRIMAL_INFEASIBLE on feasible SQP QPs when warm-started. Each solve is warm-started from
the previous multipliers. A warm solve that stops at the cap or breaks complementarity is
repeated cold; a warm infeasibility certificate stands (see :meth:`DenseQP.solve`).

Two exact shortcuts come first. Equality rows that tie two variables (``x_j - x_i = b``,
the rest-to-rest rows) are eliminated (:class:`Ties`): fewer variables and rows, and no
duplicate active bounds of tied variables, whose dependence left the multipliers
degenerate. And the rows active at the previous solve are tried as the active set
(:meth:`DenseQP._predicted`, a linear solve); when that guess satisfies every row with
multipliers of the right signs it is the solution, ProxSuite starts from it and
confirms it without iterating (second-order corrections and the steps near convergence).
The measurements behind these choices are in ``benchmarks/solver-tuning.md``.

Multiplier sign convention (ProxSuite's)::

    H x + g + A'y + C'z_in + z_box = 0,

``z > 0`` where an upper bound is active, ``< 0`` where a lower bound is.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
import types
from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve, qr, solve_triangular

from ..exceptions import SolverError


@functools.cache
def portable_proxsuite() -> types.ModuleType:
    """ProxSuite's ``proxqp`` module, from its portable build rather than the AVX2/AVX-512 ones.

    Called by :class:`DenseQP` before its first QP (importing this module has no side
    effect). The vectorised builds are not repeatable: the same QP solved twice in fresh
    objects gave answers differing in the last bits (their results depend on where the
    solver's work arrays land in memory; not on threads), so SQP runs of a 234-variable
    human task drifted apart after a few iterations. The portable build gives identical
    bits on every solve, at a somewhat higher time per ProxSuite iteration
    (``benchmarks/solver-tuning.md``). ``proxsuite/__init__`` picks its build through
    ``proxsuite.instructionset``; for the duration of the import a stand-in answering
    "no AVX" steers it. If ProxSuite was imported before (by the user), its choice
    stands: :func:`is_portable` tells which build is in use.
    """
    if "proxsuite" not in sys.modules:
        shim = types.ModuleType("proxsuite.instructionset")
        shim.has_AVX512F = shim.has_AVX2 = lambda: False  # type: ignore[attr-defined]
        sys.modules["proxsuite.instructionset"] = shim
        try:
            import proxsuite  # noqa: F401  (registers itself in sys.modules)
        finally:
            del sys.modules["proxsuite.instructionset"]
    # ``import proxsuite.proxqp`` fails (it is an extension attribute, not a module).
    return sys.modules["proxsuite"].proxqp


def is_portable() -> bool:
    """Whether the repeatable (portable) ProxSuite build is the one in use."""
    portable_proxsuite()
    submodule = getattr(sys.modules["proxsuite"], "_submodule", None)
    return getattr(submodule, "__name__", "").endswith("proxsuite_pywrap")


# ProxSuite must never see infinities; this stands in for them.
BIG = 1e20


@dataclass(frozen=True)
class QPSolution:
    """Outcome of :meth:`DenseQP.solve`.

    Attributes:
        solved: ProxSuite reported PROXQP_SOLVED (for the final working set).
        status: ProxSuite's status name, e.g. ``PROXQP_PRIMAL_INFEASIBLE``.
        iterations: ProxSuite iterations over all solves of this call.
        x: Solution, shape (n,).
        y: Equality multipliers, shape (n_eq,).
        z_in: Multipliers of the rows of ``C``, shape (n_in,) (zero for rows left out).
        z_box: Multipliers of the variable bounds, shape (n,).
        rows: Inequality rows (general and bounds) in the final working set.
    """

    solved: bool
    status: str
    iterations: int
    x: np.ndarray
    y: np.ndarray
    z_in: np.ndarray
    z_box: np.ndarray
    rows: int


@dataclass(frozen=True)
class Ties:
    """Equality rows ``a (x_j - x_i) = b`` that tie variables together (rest-to-rest).

    The tied variables of a group differ by constants, ``x = Z u + d(b)`` with one reduced
    variable ``u`` per group, so the rows can be eliminated instead of handed to ProxSuite:
    the QP loses ``n_eq`` variables and ``n_eq`` rows, and the duplicate bounds of tied
    variables, which made the active rows linearly dependent (degenerate multipliers).

    Attributes:
        group: Reduced variable of every variable, shape (n,).
        parent: The variable each one is tied to (itself for a group's first), shape (n,).
        row: The equality row tying it to its parent (-1 for a group's first), shape (n,).
        sign: ``x - x_parent = sign * b[row]``, shape (n,).
        order: Variables in an order that visits parents first, shape (n,).
    """

    group: np.ndarray
    parent: np.ndarray
    row: np.ndarray
    sign: np.ndarray
    order: np.ndarray

    @property
    def count(self) -> int:
        """Number of reduced variables."""
        return int(self.group.max(initial=-1)) + 1

    @staticmethod
    def of(A: np.ndarray) -> Ties | None:
        """The ties of ``A``, or None unless every row ties two variables and no row is
        implied by the others."""
        m, n = A.shape
        if m == 0:
            return None
        nonzero = A != 0.0
        if not np.all(nonzero.sum(axis=1) == 2):
            return None
        cols = np.nonzero(nonzero)[1].reshape(m, 2)
        first, second = A[np.arange(m), cols[:, 0]], A[np.arange(m), cols[:, 1]]
        if not np.all(first == -second):
            return None
        neighbours: list[list[tuple[int, int, float]]] = [[] for _ in range(n)]
        for k, (i, j) in enumerate(cols):
            # a (x_j - x_i) = b with a = A[k, j]: x_j - x_i = b / a.
            a = float(A[k, j])
            neighbours[i].append((int(j), k, 1.0 / a))
            neighbours[j].append((int(i), k, -1.0 / a))
        group, parent = np.full(n, -1), np.arange(n)
        row, sign = np.full(n, -1), np.zeros(n)
        order: list[int] = []
        count = 0
        for start in range(n):
            if group[start] >= 0:
                continue
            group[start] = count
            queue = [start]
            while queue:
                v = queue.pop()
                order.append(v)
                for w, k, factor in neighbours[v]:
                    if k == row[v]:
                        continue
                    if group[w] >= 0:
                        return None  # a cycle: some row is implied by the others
                    group[w], parent[w], row[w], sign[w] = count, v, k, factor
                    queue.append(w)
            count += 1
        return Ties(group=group, parent=parent, row=row, sign=sign, order=np.array(order))

    def offsets(self, b: np.ndarray) -> np.ndarray:
        """``d`` of ``x = Z u + d`` (zero on each group's first variable), shape (n,)."""
        d = np.zeros(len(self.group))
        for v in self.order:
            if self.row[v] >= 0:
                d[v] = d[self.parent[v]] + self.sign[v] * b[self.row[v]]
        return d

    def basis(self) -> np.ndarray:
        """``Z``, shape (n, count): 1 where a variable belongs to a group."""
        Z = np.zeros((len(self.group), self.count))
        Z[np.arange(len(self.group)), self.group] = 1.0
        return Z


class DenseQP:
    """Repeated dense QPs of fixed dimensions, solved by ProxSuite on a working set of rows.

    Args:
        n: Number of variables.
        n_eq: Number of equality rows.
        n_in: Number of two-sided inequality rows of ``C``.
        tol: ProxSuite's absolute tolerance ``eps_abs``; also the violation a left-out row
            may show before it is added.
        max_iter: Cap on ProxSuite's outer iterations per solve.
        max_iter_in: Cap on ProxSuite's inner iterations per outer iteration.
        detect_infeasibility: Let ProxSuite certify primal infeasibility (off for QPs that
            are feasible by construction, where its certificate was seen to be wrong).
        screening: Use the working set; False solves every row every time.
        max_radius: Cap on the working set's radius [units of x] (rows whose bound lies
            within ``min(3 |x_prev|, max_radius)`` of x = 0 start in it). Any value gives
            the same solutions; small ones trade ProxSuite rows for re-solves, mostly on
            the first solves, which otherwise see every row.
        row_scaling: Repeat a failed solve (not certified infeasible) with the rows of
            ``A`` and ``C`` divided by their norms (:meth:`_solve_scaled`).
    """

    #: Outer-iteration cap of a cold re-solve after a failed warm solve.
    RETRY_OUTER = 20
    #: Eliminate equality rows that tie variables (:class:`Ties`); exact either way.
    ELIMINATE = True

    def __init__(self, n: int, n_eq: int, n_in: int, *, tol: float = 1e-8,
                 max_iter: int = 200, max_iter_in: int = 50,
                 detect_infeasibility: bool = True, screening: bool = True,
                 max_radius: float = np.inf, row_scaling: bool = False):
        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        self.row_scaling = row_scaling
        self.tol = tol
        self.max_iter, self.max_iter_in = max_iter, max_iter_in
        self.detect_infeasibility = detect_infeasibility
        self.screening = screening
        self.max_radius = max_radius
        # Equality rows that tie variables are eliminated (see :class:`Ties`): the reduced
        # QP is solved by an inner DenseQP, created for the first A that has ties.
        self._ties_of: tuple[bytes, Ties | None] | None = None
        self._reduced: DenseQP | None = None
        self._identity = np.eye(n)
        self._proxqp = portable_proxsuite()
        # Memory of the last successful solve: multipliers of every row and its step length.
        self._y: np.ndarray | None = None
        self._z = np.zeros(n_in + n)
        self._step = np.inf

    def forget(self) -> None:
        """Drop the warm-start memory: the next solve starts cold."""
        self._y, self._z, self._step = None, np.zeros(self.n_in + self.n), np.inf
        if self._reduced is not None:
            self._reduced.forget()

    def _new_qp(self, rows: int):
        qp = self._proxqp.dense.QP(self.n, self.n_eq, rows)
        settings = qp.settings
        settings.eps_abs = self.tol
        settings.eps_rel = 0.0
        # ``max_iter`` caps outer (ALM) iterations only; each may run ``max_iter_in`` inner
        # ones, and nearly inconsistent QPs otherwise take ~1e6 iterations (seconds).
        settings.max_iter = self.max_iter
        settings.max_iter_in = self.max_iter_in
        settings.verbose = False
        if not self.detect_infeasibility:
            # With the default certificate tolerance (1e-4) ProxSuite was seen to declare
            # feasible elastic QPs with nearly parallel rows PRIMAL_INFEASIBLE.
            settings.eps_primal_inf = 1e-14
            settings.frequence_infeasibility_check = 2**31 - 1
        return qp

    def _working_set(self, G: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """Rows to start from: previously active ones and those near their bound at x = 0."""
        radius = min(3.0 * self._step, self.max_radius)
        if not self.screening or not np.isfinite(radius):
            return np.flatnonzero((lower > -BIG) | (upper < BIG))
        norms = np.maximum(np.linalg.norm(G, axis=1), 1e-300)
        # Distance of x = 0 to the nearer bound along the row normal (< 0: violated).
        distance = np.minimum(upper, -lower) / norms
        radius += 10.0 * self.tol
        return np.flatnonzero((distance <= radius) | (self._z != 0.0))

    def _predicted(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray,
                   G: np.ndarray, lo: np.ndarray, up: np.ndarray, independent: bool = False
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The QP's solution ``(x, y, z)`` if the rows active at the last solve (on the
        sides their multipliers point at) are its active set, else None.

        With that guess the KKT conditions are a linear system (range-space method, ``H``
        positive definite); the guess is right exactly when the solution satisfies every
        left-out row and its multipliers have the right signs, and then it *is* the QP's
        solution. SQP steps near convergence and second-order corrections (same matrices,
        shifted constants) keep their active set.

        ``independent``: keep only a basis of the active rows (pivoted QR, largest
        multipliers first), the others' multipliers set to 0: planning QPs have nearly
        duplicate active rows (36 active of rank 22 on a 5-joint zoo arm), on which the
        full system is singular; the dropped rows must still hold within the tolerance.
        """
        if self._y is None:
            return None
        z = self._z
        # ProxSuite leaves multipliers of ~1e-30 on inactive rows.
        active = np.flatnonzero(np.abs(z) > 1e-14 * max(1.0, float(np.max(np.abs(z)))))
        if independent and len(active):
            rows = G[active] / np.maximum(np.linalg.norm(G[active], axis=1), 1e-300)[:, None]
            weights = np.abs(z[active]) / float(np.max(np.abs(z[active])))
            _, R, pivots = qr(np.hstack([A.T * 1e6, (rows * weights[:, None]).T]),
                              mode="economic", pivoting=True)
            diagonal = np.abs(np.diag(R))
            rank = int(np.sum(diagonal > 1e-9 * max(float(diagonal[0]), 1e-300)))
            chosen = np.sort(pivots[:rank])
            if np.any(chosen[: self.n_eq] != np.arange(self.n_eq)):
                return None  # the equalities themselves are dependent
            active = active[chosen[self.n_eq:] - self.n_eq]
        upper = z[active] > 0.0
        side = np.where(upper, up[active], lo[active])
        if np.any(np.abs(side) >= BIG):
            return None
        M = np.vstack([A, G[active]])
        try:
            factor = cho_factor(H, lower=True)
            W = solve_triangular(factor[0], M.T, lower=True)  # L^-1 M'
            w = solve_triangular(factor[0], g, lower=True)  # L^-1 g
            # M x = rhs with x = -H^-1 (g + M' lam):  (M H^-1 M') lam = -rhs - M H^-1 g.
            lam = cho_solve(cho_factor(W.T @ W), -np.concatenate([b, side]) - W.T @ w)
        except LinAlgError:
            return None  # H not positive definite or dependent active rows
        x = -solve_triangular(factor[0], w + W @ lam, lower=True, trans="T")
        y, z_active = lam[: self.n_eq], lam[self.n_eq:]
        wrong_sign = np.where(upper, -z_active, z_active)
        values = G @ x
        excess = np.maximum(lo - values, values - up)
        excess[active] = 0.0
        residual = H @ x + g + A.T @ y + G[active].T @ z_active
        scale = max(1.0, float(np.max(np.abs(g), initial=0.0)))
        if (np.max(wrong_sign, initial=0.0) > self.tol
                or np.max(excess, initial=0.0) > self.tol
                or np.max(np.abs(residual), initial=0.0) > self.tol * scale
                or not np.all(np.isfinite(x))):
            return None
        z_full = np.zeros(self.n_in + self.n)
        z_full[active] = z_active
        return x, y, z_full

    def _complementary(self, results, G: np.ndarray, lower: np.ndarray,
                       upper: np.ndarray) -> bool:
        """Whether a solve succeeded with every multiplier on a row at the bound it points at.

        ProxSuite's stopping test covers the primal and dual residuals only; after a warm
        start it was seen to stop at ``x`` 2e-4 inside a bound whose multiplier was 2.
        """
        if results.info.status != self._proxqp.PROXQP_SOLVED:
            return False
        z = np.asarray(results.z)
        values = G @ np.asarray(results.x)
        distance = np.where(z > 0.0, upper - values, np.where(z < 0.0, values - lower, 0.0))
        allowed = 10.0 * self.tol * max(1.0, float(np.max(np.abs(z), initial=0.0)))
        return bool(np.max(np.abs(z) * np.abs(distance), initial=0.0) <= allowed)

    def solve(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, C: np.ndarray,
              lower: np.ndarray, upper: np.ndarray, lb: np.ndarray,
              ub: np.ndarray) -> QPSolution:
        """Solves ``min 0.5 x'Hx + g'x  s.t.  Ax = b, lower <= Cx <= upper, lb <= x <= ub``.

        Equality rows that only tie variables (:class:`Ties`) are eliminated first.

        Args:
            H: Hessian, shape (n, n), positive semidefinite.
            g: Linear term, shape (n,).
            A: Equality rows, shape (n_eq, n); ``b`` shape (n_eq,).
            C: Inequality rows, shape (n_in, n); ``lower``/``upper`` shape (n_in,), may be
                infinite.
            lb: Lower variable bounds, shape (n,), may be infinite; ``ub`` likewise.

        Returns:
            The solution; ``solved`` is False when ProxSuite fails or certifies
            infeasibility.

        Raises:
            SolverError: ProxSuite claims success with a non-finite solution.
        """
        key = A.tobytes()
        if self._ties_of is None or self._ties_of[0] != key:
            self._ties_of = (key, Ties.of(A) if self.ELIMINATE else None)
        ties = self._ties_of[1]
        if ties is not None:
            return self._solve_tied(ties, H, g, A, b, C, lower, upper, lb, ub)
        return self._solve_rows(H, g, A, b, C, lower, upper, lb, ub)

    def _solve_tied(self, ties: Ties, H: np.ndarray, g: np.ndarray, A: np.ndarray,
                    b: np.ndarray, C: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                    lb: np.ndarray, ub: np.ndarray) -> QPSolution:
        """:meth:`solve` in the reduced variables ``u`` of ``x = Z u + d``."""
        Z, d = ties.basis(), ties.offsets(b)
        count = ties.count
        if self._reduced is None or self._reduced.n != count:
            self._reduced = DenseQP(count, 0, self.n_in, tol=self.tol, max_iter=self.max_iter,
                                    max_iter_in=self.max_iter_in,
                                    detect_infeasibility=self.detect_infeasibility,
                                    screening=self.screening, max_radius=self.max_radius,
                                    row_scaling=self.row_scaling)
        # A group's bound is its tightest member's; that member gets the multiplier.
        low, high = np.clip(lb, -BIG, BIG) - d, np.clip(ub, -BIG, BIG) - d
        lb_u, ub_u = np.full(count, -BIG), np.full(count, BIG)
        np.maximum.at(lb_u, ties.group, low)
        np.minimum.at(ub_u, ties.group, high)
        shift = C @ d
        sol = self._reduced.solve(Z.T @ H @ Z, Z.T @ (g + H @ d), np.zeros((0, count)),
                                  np.zeros(0), C @ Z, lower - shift, upper - shift, lb_u, ub_u)
        x = Z @ sol.x + d
        z_box = np.zeros(self.n)
        for u in np.flatnonzero(sol.z_box):
            members = np.flatnonzero(ties.group == u)
            binding = np.argmax(low[members]) if sol.z_box[u] < 0.0 else np.argmin(high[members])
            z_box[members[binding]] = sol.z_box[u]
        # H x + g + C'z + z_box lies in the range of A' (Z' of it vanishes): y solves it.
        rest = -(H @ x + g + C.T @ sol.z_in + z_box)
        y = np.linalg.solve(A @ A.T, A @ rest)
        return QPSolution(solved=sol.solved, status=sol.status, iterations=sol.iterations,
                          x=x, y=y, z_in=sol.z_in, z_box=z_box, rows=sol.rows)

    def _solve_rows(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray,
                    C: np.ndarray, lower: np.ndarray, upper: np.ndarray, lb: np.ndarray,
                    ub: np.ndarray) -> QPSolution:
        """:meth:`_solve_scaled` as handed over; with ``row_scaling``, a solve that fails
        without being certified infeasible is repeated row-scaled (the QPs that ProxSuite
        solves as they are keep their exact answers)."""
        sol = self._solve_scaled(H, g, A, b, C, lower, upper, lb, ub, False)
        if (self.row_scaling and not sol.solved
                and sol.status != "PROXQP_PRIMAL_INFEASIBLE"):
            again = self._solve_scaled(H, g, A, b, C, lower, upper, lb, ub, True)
            return dataclasses.replace(again, iterations=sol.iterations + again.iterations)
        return sol

    def _solve_scaled(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray,
                      C: np.ndarray, lower: np.ndarray, upper: np.ndarray, lb: np.ndarray,
                      ub: np.ndarray, row_scaling: bool) -> QPSolution:
        """:meth:`solve` with every row handed to ProxSuite (on a working set).

        With ``row_scaling`` ProxSuite sees every row of ``A`` and ``C`` divided by its
        norm (at least 1); the multipliers are scaled back, and the memory is kept in the
        caller's units. Its tolerance then holds on the scaled rows (a row of norm 5e3 is
        met to 5e-5 only), so a scaled solution is polished: its active set is solved
        exactly (:meth:`_predicted`), and when that passes every test it is the answer.
        """
        G = np.vstack([C, self._identity])
        lo = np.clip(np.concatenate([lower, lb]), -BIG, BIG)
        up = np.clip(np.concatenate([upper, ub]), -BIG, BIG)
        r = np.ones(len(G))
        r_eq = np.ones(self.n_eq)
        if row_scaling:
            r[: self.n_in] = np.maximum(np.linalg.norm(C, axis=1), 1.0)
            r_eq = np.maximum(np.linalg.norm(A, axis=1), 1.0)
        scaled = bool(np.any(r > 1.0) or np.any(r_eq > 1.0))
        G_s = G / r[:, None]
        lo_s = np.where(lo <= -BIG, -BIG, lo / r)
        up_s = np.where(up >= BIG, BIG, up / r)
        A_s, b_s = A / r_eq[:, None], b / r_eq
        work = self._working_set(G, lo, up)
        x = np.zeros(self.n)
        y = self._y if self._y is not None else np.zeros(self.n_eq)
        z = self._z
        predicted = self._predicted(H, g, A, b, G, lo, up)
        if predicted is not None:
            x, y, z = predicted
        iterations = 0
        while True:
            rows, low, high = G_s[work], lo_s[work], up_s[work]
            qp = self._new_qp(len(work))
            qp.init(H, g, A_s, b_s, rows, low, high)
            warm = self._y is not None
            if warm:
                qp.settings.initial_guess = self._proxqp.InitialGuess.WARM_START
                qp.solve(x, y * r_eq, z[work] * r[work])
                iterations += int(qp.results.info.iter)
            certified = warm and qp.results.info.status == self._proxqp.PROXQP_PRIMAL_INFEASIBLE
            # A warm infeasibility certificate stands (the SQP double-checks infeasible
            # linearisations itself): a cold re-run after one once took 38000 iterations
            # (150 s, 260 variables) to end at the cap. A warm run that stopped at the cap
            # or broke complementarity is repeated cold, a failed one with fewer outer
            # iterations.
            if not certified and (
                    not warm or not self._complementary(qp.results, rows, low, high)):
                if warm and qp.results.info.status != self._proxqp.PROXQP_SOLVED:
                    qp.settings.max_iter = min(self.max_iter, self.RETRY_OUTER)
                guess = self._proxqp.InitialGuess
                qp.settings.initial_guess = guess.EQUALITY_CONSTRAINED_INITIAL_GUESS
                qp.solve()
                iterations += int(qp.results.info.iter)
            results = qp.results
            solved = results.info.status == self._proxqp.PROXQP_SOLVED
            x, y = np.array(results.x), np.array(results.y) / r_eq
            z = np.zeros(self.n_in + self.n)
            z[work] = np.asarray(results.z) / r[work]
            if not solved:
                break
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(results.z))):
                raise SolverError(f"ProxSuite reported {results.info.status} with a "
                                  f"non-finite solution ({self.n} variables, {len(work)} "
                                  "rows): a breakdown of the QP solver, not of the problem")
            values = G_s @ x
            violated = np.flatnonzero(np.maximum(lo_s - values, values - up_s)
                                      > 10.0 * self.tol)
            violated = np.setdiff1d(violated, work, assume_unique=True)
            if violated.size == 0:
                break
            work = np.union1d(work, violated)
        if solved:
            self._y, self._z = y, z
            if scaled:
                polished = self._predicted(H, g, A, b, G, lo, up, independent=True)
                if polished is not None:
                    x, y, z = polished
                    self._y, self._z = y, z
            self._step = float(np.linalg.norm(x))
        else:
            self._y, self._z, self._step = None, np.zeros(self.n_in + self.n), np.inf
        return QPSolution(solved=solved, status=str(results.info.status).rsplit(".", 1)[-1],
                          iterations=iterations, x=x, y=y, z_in=z[: self.n_in],
                          z_box=z[self.n_in:], rows=len(work))
