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
The measurements behind these choices are in ``benchmarks/solver-tuning.md``.

Multiplier sign convention (ProxSuite's)::

    H x + g + A'y + C'z_in + z_box = 0,

``z > 0`` where an upper bound is active, ``< 0`` where a lower bound is.
"""

from __future__ import annotations

import functools
import sys
import types
from dataclasses import dataclass

import numpy as np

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
    """

    #: Outer-iteration cap of a cold re-solve after a failed warm solve.
    RETRY_OUTER = 20

    def __init__(self, n: int, n_eq: int, n_in: int, *, tol: float = 1e-8,
                 max_iter: int = 200, max_iter_in: int = 50,
                 detect_infeasibility: bool = True, screening: bool = True,
                 max_radius: float = np.inf):
        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        self.tol = tol
        self.max_iter, self.max_iter_in = max_iter, max_iter_in
        self.detect_infeasibility = detect_infeasibility
        self.screening = screening
        self.max_radius = max_radius
        self._identity = np.eye(n)
        self._proxqp = portable_proxsuite()
        # Memory of the last successful solve: multipliers of every row and its step length.
        self._y: np.ndarray | None = None
        self._z = np.zeros(n_in + n)
        self._step = np.inf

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
        G = np.vstack([C, self._identity])
        lo = np.clip(np.concatenate([lower, lb]), -BIG, BIG)
        up = np.clip(np.concatenate([upper, ub]), -BIG, BIG)
        work = self._working_set(G, lo, up)
        x = np.zeros(self.n)
        y = self._y if self._y is not None else np.zeros(self.n_eq)
        z = self._z
        iterations = 0
        while True:
            rows, low, high = G[work], lo[work], up[work]
            qp = self._new_qp(len(work))
            qp.init(H, g, A, b, rows, low, high)
            warm = self._y is not None
            if warm:
                qp.settings.initial_guess = self._proxqp.InitialGuess.WARM_START
                qp.solve(x, y, z[work])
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
            x, y = np.array(results.x), np.array(results.y)
            z = np.zeros(self.n_in + self.n)
            z[work] = results.z
            if not solved:
                break
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(results.z))):
                raise SolverError(f"ProxSuite reported {results.info.status} with a "
                                  f"non-finite solution ({self.n} variables, {len(work)} "
                                  "rows): a breakdown of the QP solver, not of the problem")
            values = G @ x
            violated = np.flatnonzero(np.maximum(lo - values, values - up) > 10.0 * self.tol)
            violated = np.setdiff1d(violated, work, assume_unique=True)
            if violated.size == 0:
                break
            work = np.union1d(work, violated)
        if solved:
            self._y, self._z = y, z
            self._step = float(np.linalg.norm(x))
        else:
            self._y, self._z, self._step = None, np.zeros(self.n_in + self.n), np.inf
        return QPSolution(solved=solved, status=str(results.info.status).rsplit(".", 1)[-1],
                          iterations=iterations, x=x, y=y, z_in=z[: self.n_in],
                          z_box=z[self.n_in:], rows=len(work))
