"""Clamped uniform B-spline joint profiles (paper, section 4.1).

Each joint trajectory is a degree-``p`` B-spline over ``[0, duration]`` [s],

    q_j(t) = sum_i N_{i,p}(t) P[i, j],

with a clamped (non-periodic) knot vector: ``p + 1`` repeated knots at both ends and
uniformly spaced interior knots. With the paper's defaults (``p = 3``, 13 control points)
there are 17 knots, 11 of them distinct: ``0, 0.1 T, ..., T``. Clamping makes the curve
interpolate its first and last control points, and the end velocities depend only on
the first two / last two control points, which is what makes rest-to-rest motions a
pair of linear equalities.

Flattening order:
    Optimisers work on a flat vector ``x``. Throughout the project the control-point
    matrix ``P`` of shape ``(n_control, n_joints)`` is flattened control-point-major,
    ``x = P.reshape(-1)``, i.e. ``x[i * n_joints + j] == P[i, j]``. Consequently the
    joint values at sample times, flattened time-major as ``q.reshape(-1)`` with ``q`` of
    shape ``(n_samples, n_joints)``, are ``np.kron(B0, np.eye(n_joints)) @ x`` (likewise
    for velocities and accelerations with ``B1`` and ``B2``). Use
    :func:`flatten_control_points` / :func:`unflatten_control_points` instead of
    reshaping by hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from scipy.interpolate import BSpline

QuadratureRule = Literal["trapezoid", "simpson"]


def flatten_control_points(control_points: np.ndarray) -> np.ndarray:
    """Flattens a control-point matrix into the optimiser's decision vector.

    Args:
        control_points: Control points ``P``, shape ``(n_control, n_joints)``.

    Returns:
        ``x = P.reshape(-1)`` (control-point-major), shape ``(n_control * n_joints,)``.
    """
    control_points = np.asarray(control_points, dtype=float)
    if control_points.ndim != 2:
        raise ValueError(
            f"control_points must have shape (n_control, n_joints), got {control_points.shape}"
        )
    return control_points.reshape(-1).copy()


def unflatten_control_points(x: np.ndarray, n_joints: int) -> np.ndarray:
    """Inverse of :func:`flatten_control_points`.

    Args:
        x: Decision vector, shape ``(n_control * n_joints,)``.
        n_joints: Number of joints.

    Returns:
        Control points ``P``, shape ``(n_control, n_joints)``.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or n_joints < 1 or x.size % n_joints != 0:
        raise ValueError(
            f"x must have shape (n_control * n_joints,) with n_joints={n_joints}, got {x.shape}"
        )
    return x.reshape(-1, n_joints).copy()


def quadrature_weights(n_samples: int, duration: float, rule: QuadratureRule) -> np.ndarray:
    """Weights of a composite quadrature rule on uniform samples including both endpoints.

    The samples are ``np.linspace(0, duration, n_samples)``, so that
    ``weights @ y(t) ~= integral_0^duration y(t) dt``.

    Args:
        n_samples: Number of samples (>= 2 for "trapezoid"; odd and >= 3 for "simpson").
        duration: Length of the integration interval [s], > 0.
        rule: "trapezoid" (exact for linear integrands) or "simpson" (exact for cubics).

    Returns:
        Quadrature weights [s], shape ``(n_samples,)``.
    """
    if duration <= 0.0:
        raise ValueError(f"duration must be positive, got {duration}")
    if rule == "trapezoid":
        if n_samples < 2:
            raise ValueError(f"trapezoid rule needs n_samples >= 2, got {n_samples}")
        h = duration / (n_samples - 1)
        weights = np.full(n_samples, h)
        weights[[0, -1]] = 0.5 * h
        return weights
    if rule == "simpson":
        if n_samples < 3 or n_samples % 2 == 0:
            raise ValueError(
                f"simpson rule needs an odd number of samples >= 3 (an even number of "
                f"intervals), got n_samples={n_samples}"
            )
        h = duration / (n_samples - 1)
        weights = np.full(n_samples, 2.0 * h / 3.0)
        weights[1::2] = 4.0 * h / 3.0
        weights[[0, -1]] = h / 3.0
        return weights
    raise ValueError(f"unknown quadrature rule {rule!r}; expected 'trapezoid' or 'simpson'")


def _smoothstep(s: np.ndarray) -> np.ndarray:
    """Cubic 0 -> 1 blend with zero slope at both ends, for ``s`` in [0, 1]."""
    return s * s * (3.0 - 2.0 * s)


@dataclass(frozen=True)
class BSplineBasis:
    """Clamped uniform B-spline basis on ``[0, duration]``.

    Attributes:
        duration: Motion duration ``T`` [s], > 0.
        n_control: Number of control points per joint (paper: 13).
        degree: Polynomial degree ``p`` (paper: 3, the lowest with continuous
            accelerations).
    """

    duration: float
    n_control: int = 13
    degree: int = 3

    def __post_init__(self) -> None:
        if not self.duration > 0.0:
            raise ValueError(f"duration must be positive, got {self.duration}")
        if self.degree < 1:
            raise ValueError(f"degree must be >= 1, got {self.degree}")
        if self.n_control < self.degree + 1:
            raise ValueError(
                f"n_control must be >= degree + 1 = {self.degree + 1}, got {self.n_control}"
            )

    @cached_property
    def knots(self) -> np.ndarray:
        """Clamped knot vector, shape ``(n_control + degree + 1,)`` [s]."""
        p = self.degree
        distinct = np.linspace(0.0, self.duration, self.n_control - p + 1)
        return np.concatenate([np.zeros(p), distinct, np.full(p, self.duration)])

    @cached_property
    def _basis_splines(self) -> tuple[BSpline, BSpline, BSpline]:
        # A spline with identity coefficients evaluates every basis function at once.
        values = BSpline(self.knots, np.eye(self.n_control), self.degree, extrapolate=False)
        first = values.derivative(1)
        second = values.derivative(2) if self.degree >= 2 else None
        return values, first, second

    def sample_times(self, n_samples: int) -> np.ndarray:
        """Uniform sample times including both endpoints, shape ``(n_samples,)`` [s]."""
        if n_samples < 2:
            raise ValueError(f"n_samples must be >= 2, got {n_samples}")
        return np.linspace(0.0, self.duration, n_samples)

    def matrices(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Basis functions and their time derivatives at sample times.

        At ``t == duration`` the limit from the left is returned, so ``q(T)`` equals the
        last control point.

        Args:
            t: Sample times [s] in ``[0, duration]``, shape ``(n_t,)``.

        Returns:
            ``(B0, B1, B2)``, each of shape ``(n_t, n_control)``: ``B0[k, i] = N_i(t_k)``
            [-], ``B1`` its first derivative [1/s] and ``B2`` its second derivative
            [1/s^2]. ``q = B0 @ P``, ``qd = B1 @ P``, ``qdd = B2 @ P``.
        """
        t = self._validated_times(t)
        values, first, second = self._basis_splines
        b0 = values(t)
        b1 = first(t)
        b2 = second(t) if second is not None else np.zeros_like(b0)
        return b0, b1, b2

    def evaluate(
        self, control_points: np.ndarray, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions, velocities and accelerations at sample times.

        Args:
            control_points: Control points ``P``, shape ``(n_control, n_joints)``.
            t: Sample times [s] in ``[0, duration]``, shape ``(n_t,)``.

        Returns:
            ``(q, qd, qdd)``, each of shape ``(n_t, n_joints)``, in the joint units
            [rad or m], [.../s] and [.../s^2].
        """
        control_points = self._validated_control_points(control_points)
        b0, b1, b2 = self.matrices(t)
        return b0 @ control_points, b1 @ control_points, b2 @ control_points

    def rest_to_rest_guess(self, q_start: np.ndarray, q_end: np.ndarray) -> np.ndarray:
        """Control points of a smooth, monotone rest-to-rest motion.

        The first two control points equal ``q_start`` and the last two equal ``q_end``
        (so the motion starts and ends at rest); the others follow a smoothstep of their
        Greville abscissae. Since the control points are monotone per joint, so is the
        motion, and it stays inside the box spanned by ``q_start`` and ``q_end``.

        Args:
            q_start: Configuration at ``t = 0``, shape ``(n_joints,)``.
            q_end: Configuration at ``t = duration``, shape ``(n_joints,)``.

        Returns:
            Control points ``P``, shape ``(n_control, n_joints)``.
        """
        q_start = np.atleast_1d(np.asarray(q_start, dtype=float))
        q_end = np.atleast_1d(np.asarray(q_end, dtype=float))
        if q_start.ndim != 1 or q_end.shape != q_start.shape:
            raise ValueError(
                f"q_start and q_end must both have shape (n_joints,), got {q_start.shape} "
                f"and {q_end.shape}"
            )
        blend = _smoothstep(self.greville_abscissae() / self.duration)
        blend[:2] = 0.0
        blend[-2:] = 1.0
        return q_start[None, :] + blend[:, None] * (q_end - q_start)[None, :]

    def greville_abscissae(self) -> np.ndarray:
        """Knot averages where each control point has most influence, shape ``(n_control,)``."""
        p = self.degree
        windows = np.lib.stride_tricks.sliding_window_view(self.knots[1:-1], p)
        return windows[: self.n_control].mean(axis=1)

    def fit(self, t: np.ndarray, q: np.ndarray, rest_to_rest: bool = False) -> np.ndarray:
        """Least-squares control points reproducing sampled joint values.

        Args:
            t: Sample times [s] in ``[0, duration]``, shape ``(n_t,)``; the fit is unique
                when the samples cover every knot span (e.g. ``n_t >= n_control``, uniform).
            q: Joint values at ``t``, shape ``(n_t, n_joints)``.
            rest_to_rest: If True, the fit is constrained to zero velocity at both ends
                (``P[1] == P[0]`` and ``P[-2] == P[-1]``).

        Returns:
            Control points ``P``, shape ``(n_control, n_joints)``.
        """
        t = self._validated_times(t)
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[0] != t.size:
            raise ValueError(
                f"q must have shape (len(t), n_joints) = ({t.size}, n_joints), got {q.shape}"
            )
        b0, _, _ = self.matrices(t)
        # Rest-to-rest: P = E @ R, where E duplicates the first and last of the free rows.
        expand = np.eye(self.n_control)
        if rest_to_rest:
            expand = np.delete(expand, [1, self.n_control - 2], axis=1)
            expand[1, 0] = 1.0
            expand[self.n_control - 2, -1] = 1.0
        reduced, *_ = np.linalg.lstsq(b0 @ expand, q, rcond=None)
        return expand @ reduced

    def rest_to_rest_constraints(
        self,
        n_joints: int,
        q_start: np.ndarray | None = None,
        q_end: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Linear equality rows ``A @ x == b`` for a rest-to-rest motion.

        For a clamped spline ``qd(0) = p / u_{p+1} * (P[1] - P[0])`` and
        ``qd(T) = p / (T - u_{n_control - 1}) * (P[-1] - P[-2])``, so zero end velocities
        are the rows ``P[1] - P[0] = 0`` and ``P[-1] - P[-2] = 0``. Optionally the end
        configurations ``P[0] = q_start`` and ``P[-1] = q_end`` are appended.

        Args:
            n_joints: Number of joints.
            q_start: Optional configuration at ``t = 0``, shape ``(n_joints,)``.
            q_end: Optional configuration at ``t = duration``, shape ``(n_joints,)``.

        Returns:
            ``(A, b)`` with ``A`` of shape ``(n_rows, n_control * n_joints)`` acting on the
            control-point-major vector ``x = P.reshape(-1)`` and ``b`` of shape
            ``(n_rows,)``. Row order: start velocity (one row per joint), end velocity,
            then start and end positions if given.
        """
        if n_joints < 1:
            raise ValueError(f"n_joints must be >= 1, got {n_joints}")
        last = self.n_control - 1

        def selector(control_index: int) -> np.ndarray:
            # Rows picking P[control_index, :] out of x.
            rows = np.zeros((n_joints, self.n_control * n_joints))
            rows[:, control_index * n_joints : (control_index + 1) * n_joints] = np.eye(n_joints)
            return rows

        blocks = [selector(1) - selector(0), selector(last) - selector(last - 1)]
        rhs = [np.zeros(n_joints), np.zeros(n_joints)]
        for control_index, q_fixed, name in ((0, q_start, "q_start"), (last, q_end, "q_end")):
            if q_fixed is None:
                continue
            q_fixed = np.atleast_1d(np.asarray(q_fixed, dtype=float))
            if q_fixed.shape != (n_joints,):
                raise ValueError(f"{name} must have shape ({n_joints},), got {q_fixed.shape}")
            blocks.append(selector(control_index))
            rhs.append(q_fixed)
        return np.vstack(blocks), np.concatenate(rhs)

    def _validated_times(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1:
            raise ValueError(f"t must have shape (n_t,), got {t.shape}")
        # Round-off from computing sample times (e.g. k * dt) must not produce NaNs.
        slack = 1e-12 * self.duration
        if np.any(t < -slack) or np.any(t > self.duration + slack) or np.any(np.isnan(t)):
            raise ValueError(f"t must lie in [0, duration] = [0, {self.duration}]")
        return np.clip(t, 0.0, self.duration)

    def _validated_control_points(self, control_points: np.ndarray) -> np.ndarray:
        control_points = np.asarray(control_points, dtype=float)
        if control_points.ndim != 2 or control_points.shape[0] != self.n_control:
            raise ValueError(
                f"control_points must have shape (n_control, n_joints) = "
                f"({self.n_control}, n_joints), got {control_points.shape}"
            )
        return control_points
