"""Quintic smoothing splines for noisy joint angles (motion capture), after Woltring (1986).

Woltring's GCVSPL is the classic way biomechanics differentiates measured positions twice:
the spline f of degree 2m - 1 = 5 that minimises

    sum_k (y_k - f(t_k))^2 + lam * integral (f'''(t))^2 dt,

with the smoothing ``lam`` [s^5] chosen by generalised cross-validation (GCV: minimise
``N |y - H y|^2 / (N - trace H)^2`` over a log grid, H the hat matrix) unless the user sets
it. Penalising the third derivative makes q'' smooth, which a cubic smoothing spline's
piecewise-linear second derivative is not. Here f is a clamped quintic B-spline with knots at
the samples (at most :data:`MAX_KNOTS` of them, evenly picked), the penalty integrated
exactly by Gauss-Legendre quadrature on each knot interval.

Woltring H.J. (1986) A Fortran package for generalized, cross-validatory spline smoothing and
differentiation. Adv. Eng. Software 8(2):104-113.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import cho_solve_banded, cholesky_banded

DEGREE = 5
PENALTY_ORDER = 3
MAX_KNOTS = 400
"""Largest number of interior knots (long recordings get knots at evenly picked samples)."""

LAMBDAS = np.logspace(-4, 14, 73)
"""GCV search grid of the smoothing, relative to trace(B^T B) / trace(R) (the smoothing at
which data and penalty weigh alike), so it suits any sampling rate and duration."""


def _basis(times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots, design matrix (N, n) and penalty matrix (n, n) of the quintic spline."""
    picks = np.unique(np.linspace(0, len(times) - 1, min(len(times), MAX_KNOTS + 2))
                      .round().astype(int))
    breaks = times[picks]
    knots = np.concatenate([[breaks[0]] * DEGREE, breaks, [breaks[-1]] * DEGREE])
    n = len(knots) - DEGREE - 1
    design = BSpline.design_matrix(times, knots, DEGREE).toarray()
    nodes, weights = np.polynomial.legendre.leggauss(DEGREE - PENALTY_ORDER + 1)
    third = BSpline(knots, np.eye(n), DEGREE).derivative(PENALTY_ORDER)
    half = np.diff(breaks) / 2
    x = ((breaks[:-1] + breaks[1:]) / 2)[:, None] + half[:, None] * nodes
    values = third(x.ravel())  # (intervals * nodes, n)
    w = (half[:, None] * weights).ravel()
    return knots, design, (values * w[:, None]).T @ values


def smoothing_splines(times: np.ndarray, values: np.ndarray,
                      lam: float | None = None) -> tuple[list[BSpline], list[float]]:
    """One quintic smoothing spline per column of ``values`` (N, n).

    Args:
        times: Sample times [s], increasing, shape (N,), N >= 6.
        values: Samples, shape (N, n).
        lam: Smoothing [s^5] for every column (0: interpolate), or ``None``: each column's
            own GCV choice.

    Returns:
        The splines and the smoothing each used.
    """
    knots, design, penalty = _basis(times)
    gram = design.T @ design
    scale = np.trace(gram) / max(np.trace(penalty), 1e-300)
    splines, used = [], []
    for y in values.T:
        rhs = design.T @ y
        if lam is None:
            # Coarse decades, then a fine grid around the best: 31 fits instead of 73.
            coarse = LAMBDAS[::4]
            best = int(np.argmin([_gcv(design, gram, penalty, rhs, y, v * scale)
                                  for v in coarse]))
            fine = LAMBDAS[max(0, 4 * best - 4): 4 * best + 5]
            chosen = float(scale * min(fine, key=lambda v: _gcv(design, gram, penalty, rhs,
                                                                y, v * scale)))
        else:
            chosen = float(lam)
        # lam = 0 asks for the interpolant; with more coefficients than samples that is
        # the one of least penalty, the limit lam -> 0+ taken at a negligible lam.
        coef = _solve(gram, penalty, max(chosen, 1e-9 * scale), rhs)
        splines.append(BSpline(knots, coef, DEGREE))
        used.append(chosen)
    return splines, used


def _banded(matrix: np.ndarray) -> np.ndarray:
    """Upper banded storage (DEGREE + 1, n) of a symmetric matrix of bandwidth DEGREE."""
    n = len(matrix)
    out = np.zeros((DEGREE + 1, n))
    for offset in range(DEGREE + 1):
        out[DEGREE - offset, offset:] = np.diagonal(matrix, offset)
    return out


def _solve(gram: np.ndarray, penalty: np.ndarray, lam: float, rhs: np.ndarray) -> np.ndarray:
    """(B^T B + lam R)^-1 rhs by banded Cholesky: B-spline matrices are banded, and
    LAPACK's banded routines stay fast on a busy machine where threaded dense BLAS does not."""
    factor = cholesky_banded(_banded(gram + lam * penalty))
    return cho_solve_banded((factor, False), rhs)


def _gcv(design: np.ndarray, gram: np.ndarray, penalty: np.ndarray, rhs: np.ndarray,
         y: np.ndarray, lam: float) -> float:
    """GCV score; trace H = trace((B^T B + lam R)^-1 B^T B)."""
    try:
        solved = _solve(gram, penalty, lam, np.column_stack([rhs, design.T]))
    except np.linalg.LinAlgError:
        return np.inf
    residual = y - design @ solved[:, 0]
    dof = len(y) - float(np.sum(design.T * solved[:, 1:]))
    return len(y) * float(residual @ residual) / max(dof, 1e-12) ** 2
