"""The constraint kinds of the transcription, one object each (after pink's ``Limit``s).

Every kind owns a block of rows ``lower <= value(x) <= upper`` (or ``value(x) = 0``) and
gives, from one description, the rows' names, their values and Jacobian at an
:class:`~fictload.planning.evaluation.Evaluation`, and their curvature: the multiplier-
weighted sum of their Hessians. The transcription stacks the blocks in the order it holds
them; a row's name, value and multiplier cannot fall out of step because one object
produces all three.

Curvature comes in two parts (:class:`Curvature`): weights on the torques' Hessians,
which the transcription turns into one batch of RNEA derivatives for all kinds
together, and a matrix for everything else.

All rows are scaled to be O(1) (torques by their limit, the path by its tolerance, ...).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from .evaluation import Evaluation
from .kinematics import point_hessian

BIG = 1e20  # "no bound" for the solvers (ProxSuite wants finite numbers)

RowName = tuple[str, str, int]  # (kind, joint or '', sample index)


def smooth_pos(x: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """``max(x, 0)`` smoothed as ``(x + sqrt(x^2 + s^2)) / 2`` and its derivative."""
    root = np.sqrt(x * x + s * s)
    return 0.5 * (x + root), 0.5 * (1.0 + x / root)


@dataclass(frozen=True)
class Rows:
    """Values, Jacobian and bounds of a block of rows.

    Attributes:
        value: ``c(x)``, shape (m,).
        jacobian: ``dc/dx``, shape (m, n).
        lower, upper: Bounds, each (m,) (``+-BIG``: none).
    """

    value: np.ndarray
    jacobian: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @staticmethod
    def stack(blocks: list[Rows], n: int) -> Rows:
        """The blocks one after the other (``n``: number of variables)."""
        if not blocks:
            return Rows(np.zeros(0), np.zeros((0, n)), np.zeros(0), np.zeros(0))
        return Rows(*(np.concatenate([getattr(b, f) for b in blocks])
                      for f in ("value", "jacobian", "lower", "upper")))


def _rows(value: np.ndarray, jacobian: np.ndarray, lower, upper) -> Rows:
    return Rows(value, jacobian, np.broadcast_to(lower, value.shape),
                np.broadcast_to(upper, value.shape))


@dataclass(frozen=True)
class Curvature:
    """``sum_r z_r grad^2 c_r`` of a block, in two parts.

    Attributes:
        torque: Coefficients on ``grad^2 tau_i(t_k)``, shape (N, nv), or None.
        matrix: The rest, (n, n), or None.
    """

    torque: np.ndarray | None = None
    matrix: np.ndarray | None = None


class ConstraintKind(abc.ABC):
    """One kind of constraint rows of the transcription.

    Attributes:
        gauss_newton: Whether the Gauss–Newton SQP adds :meth:`curvature` to every
            step: then it is a matrix only, needing no dynamics second derivatives
            (the path tube). Otherwise the curvature enters only the exact Hessian.
    """

    gauss_newton: bool = False

    @abc.abstractmethod
    def names(self) -> list[RowName]:
        """(kind, joint or '', sample index) of every row, in row order."""

    @abc.abstractmethod
    def rows(self, e: Evaluation) -> Rows:
        """Values, Jacobian and bounds at the evaluation."""

    def curvature(self, e: Evaluation, z: np.ndarray) -> Curvature:
        """``sum_r z_r grad^2 c_r`` with ``z`` this block's multipliers (default: none)."""
        return Curvature()


def velocity_jacobian(B1: np.ndarray, free: np.ndarray, index: int) -> np.ndarray:
    """d q'_index(t_k) / d x, (N, n) (``x`` control-point-major over the ``free`` joints)."""
    out = np.zeros((B1.shape[0], B1.shape[1], len(free)))
    out[:, :, int(np.flatnonzero(free == index)[0])] = B1
    return out.reshape(B1.shape[0], -1)


class TorqueLimits(ConstraintKind):
    """``-1 <= tau_i(t_k) / tau_max_i <= 1`` for every limited joint i.

    Args:
        joints: Names of the limited joints.
        indices: Their velocity indices, shape (m,).
        effort: Their limits [N m], shape (m,).
        samples: Number of samples N.
    """

    def __init__(self, joints: list[str], indices: np.ndarray, effort: np.ndarray,
                 samples: int) -> None:
        self.joints, self.indices, self.effort = joints, indices, effort
        self.samples = samples

    def names(self) -> list[RowName]:
        return [("torque", j, k) for j in self.joints for k in range(self.samples)]

    def rows(self, e: Evaluation) -> Rows:
        blocks = []
        for i, limit in zip(self.indices, self.effort, strict=True):
            scale = 1.0 / limit
            blocks.append(_rows(e.tau[:, i] * scale, e.torque_jacobian(i) * scale, -1.0, 1.0))
        return Rows.stack(blocks, len(e.x))

    def curvature(self, e: Evaluation, z: np.ndarray) -> Curvature:
        weights = np.zeros_like(e.tau)
        for block, (i, limit) in enumerate(zip(self.indices, self.effort, strict=True)):
            weights[:, i] += z[block * self.samples:(block + 1) * self.samples] / limit
        return Curvature(torque=weights)


class TorqueSpeedCurves(ConstraintKind):
    """Eq. 14: ``+-tau_i / stall + max(+-q'_i, 0) / speed <= 1`` (max smoothed).

    Args:
        curves: ``(joint name, velocity index, curve)`` per joint (curve: ``stall``,
            ``speed``).
        B1: First-derivative basis matrix at the samples, (N, nc).
        free: Velocity indices of the variables' joints.
    """

    def __init__(self, curves: list[tuple[str, int, object]], B1: np.ndarray,
                 free: np.ndarray) -> None:
        self.curves, self.samples = curves, B1.shape[0]
        self.dvel = {i: velocity_jacobian(B1, free, i) for _, i, _ in curves}

    def names(self) -> list[RowName]:
        return [("torque_speed", j, k) for j, _, _ in self.curves
                for _ in range(2) for k in range(self.samples)]

    def rows(self, e: Evaluation) -> Rows:
        blocks = []
        for _, i, curve in self.curves:
            smooth = 1e-3 * curve.speed
            up, dup = smooth_pos(e.v[:, i], smooth)
            down, ddown = smooth_pos(-e.v[:, i], smooth)
            dvel = self.dvel[i]
            dtau = e.torque_jacobian(i) / curve.stall
            blocks.append(_rows(e.tau[:, i] / curve.stall + up / curve.speed,
                                dtau + (dup / curve.speed)[:, None] * dvel, -BIG, 1.0))
            blocks.append(_rows(-e.tau[:, i] / curve.stall + down / curve.speed,
                                -dtau - (ddown / curve.speed)[:, None] * dvel, -BIG, 1.0))
        return Rows.stack(blocks, len(e.x))

    def curvature(self, e: Evaluation, z: np.ndarray) -> Curvature:
        N = self.samples
        weights = np.zeros_like(e.tau)
        matrix = np.zeros((len(e.x), len(e.x)))
        for block, (_, i, curve) in enumerate(self.curves):
            up, down = z[2 * N * block:2 * N * (block + 1)].reshape(2, N)
            weights[:, i] += (up - down) / curve.stall
            smooth = 1e-3 * curve.speed
            bend = 0.5 * smooth**2 / (e.v[:, i]**2 + smooth**2) ** 1.5  # smooth_pos''
            dvel = self.dvel[i]
            matrix += np.einsum("k,kn,km->nm", (up + down) * bend / curve.speed, dvel, dvel)
        return Curvature(torque=weights, matrix=matrix)


class PathTube(ConstraintKind):
    """Eq. 16's ball ``|x - path| <= eps`` through its inscribed box.

    Along the m directions the end effector can move in, each component of
    ``x(q_k) - path_k`` within ``eps / sqrt(m)``: a squared-norm row has a vanishing
    gradient on the path and curvature ``2 / eps^2``, which Gauss–Newton steps cannot
    see; the box linearises like the kinematics. With free timing, the directions are
    across the line and one more row per sample keeps the point's progress along it
    in [0, 1] (start and end pinned within the half-width).

    Args:
        path: The task's path.
        points: Path points at the samples (timed paths) [m], shape (N, 3).
        basis: The constrained unit directions, shape (m, 3).
        half: The box half-width [m].
        B0: Basis matrix at the samples, (N, nc).
        free: Velocity indices of the variables' joints.
        ancestors: :func:`~fictload.planning.kinematics.ancestry` of the model.
    """

    gauss_newton = True

    def __init__(self, path, points: np.ndarray, basis: np.ndarray, half: float,
                 B0: np.ndarray, free: np.ndarray, ancestors: np.ndarray) -> None:
        self.path, self.points, self.basis, self.half = path, points, basis, half
        self.B0, self.free, self.ancestors = B0, free, ancestors
        self.samples = B0.shape[0]
        self.free_timing = path.timing == "free"

    def names(self) -> list[RowName]:
        names = [("path", "", k) for k in range(self.samples) for _ in self.basis]
        if self.free_timing:
            names += [("path", "", k) for k in range(self.samples)]
        return names

    def rows(self, e: Evaluation) -> Rows:
        basis, half, n = self.basis, self.half, len(e.x)
        across = np.einsum("mi,kin->kmn", basis, e.dposition).reshape(-1, n) / half
        if not self.free_timing:
            diff = e.position - self.points
            return _rows((diff @ basis.T).reshape(-1) / half, across, -1.0, 1.0)
        start, end = self.path.points[0], self.path.points[-1]
        length = float(np.linalg.norm(end - start))
        rel = e.position - start
        axis = (end - start) / length
        slack = half / length
        low, high = np.zeros(len(rel)), np.ones(len(rel))
        low[0], high[0], low[-1], high[-1] = -slack, slack, 1.0 - slack, 1.0 + slack
        return Rows.stack([
            _rows((rel @ basis.T).reshape(-1) / half, across, -1.0, 1.0),
            _rows(rel @ axis / length, np.einsum("i,kin->kn", axis, e.dposition) / length,
                  low, high)], n)

    def curvature(self, e: Evaluation, z: np.ndarray) -> Curvature:
        """The end-effector point's exact Hessian (:func:`point_hessian`, from the joint
        Jacobians the evaluation holds) chained through B0."""
        N, m = self.samples, len(self.basis)
        weights = z[:N * m].reshape(N, m) @ self.basis / self.half  # (N, 3)
        if self.free_timing:
            axis = self.path.points[-1] - self.path.points[0]
            length = np.linalg.norm(axis)
            weights = weights + np.outer(z[N * m:N * m + N], axis / length**2)
        cols, nc = self.free, self.B0.shape[1]
        _, hess = point_hessian(e.twists, e.position, self.ancestors)  # (N, 3, nv, nv)
        per_sample = np.einsum("ki,kijl->kjl", weights, hess)[:, cols][:, :, cols]
        out = np.einsum("kc,kd,kij->cidj", self.B0, self.B0, per_sample)
        return Curvature(matrix=out.reshape(nc * len(cols), nc * len(cols)))


class Orientation(ConstraintKind):
    """The end-effector axis stays in a cone of half-angle tol around a direction d.

    Its components across d within ``sin(tol) / sqrt(m)``, and it points along d, not
    against it. The rows' curvature is left out (zero).

    Args:
        direction: d, a unit vector, shape (3,).
        tolerance: The half-angle [rad].
        basis: Unit vectors across d the axis can move along, shape (m, 3).
        samples: Number of samples N.
    """

    def __init__(self, direction: np.ndarray, tolerance: float, basis: np.ndarray,
                 samples: int) -> None:
        self.direction, self.basis, self.samples = direction, basis, samples
        self.half = np.sin(tolerance) / np.sqrt(max(len(basis), 1))

    def names(self) -> list[RowName]:
        return ([("orientation", "", k) for k in range(self.samples) for _ in self.basis]
                + [("orientation", "", k) for k in range(self.samples)])

    def rows(self, e: Evaluation) -> Rows:
        basis, half, d = self.basis, self.half, self.direction
        return Rows.stack([
            _rows((e.axis @ basis.T).reshape(-1) / half,
                  np.einsum("mi,kin->kmn", basis, e.daxis).reshape(-1, len(e.x)) / half,
                  -1.0, 1.0),
            _rows(e.axis @ d, np.einsum("i,kin->kn", d, e.daxis), 0.0, BIG)], len(e.x))


class ConstraintLoadBounds(ConstraintKind):
    """``|F|^2 / limit^2 <= 1`` per bounded constraint force or moment (fictitious rows).

    Args:
        bounds: ``(joint, "force" | "moment", fictitious velocity rows, limit)`` each.
        samples: Number of samples N.
    """

    def __init__(self, bounds: list[tuple[str, str, list[int], float]], samples: int) -> None:
        self.bounds, self.samples = bounds, samples

    def names(self) -> list[RowName]:
        return [(f"constraint_{kind}", joint, k) for joint, kind, _, _ in self.bounds
                for k in range(self.samples)]

    def rows(self, e: Evaluation) -> Rows:
        blocks = []
        for _, _, rows, limit in self.bounds:
            vals = e.tau[:, rows]
            blocks.append(_rows(
                np.sum(vals**2, axis=1) / limit**2,
                2.0 * np.einsum("ki,kin->kn", vals, e.dtau[:, e.positions(rows)]) / limit**2,
                -BIG, 1.0))
        return Rows.stack(blocks, len(e.x))

    def curvature(self, e: Evaluation, z: np.ndarray) -> Curvature:
        """Through the torques, plus the Gauss–Newton part ``2 / limit^2 sum J'J``."""
        N = self.samples
        weights = np.zeros_like(e.tau)
        matrix = np.zeros((len(e.x), len(e.x)))
        for block, (_, _, rows, limit) in enumerate(self.bounds):
            zb = z[block * N:(block + 1) * N]
            ridx = e.positions(rows)
            weights[:, rows] += 2.0 * zb[:, None] * e.tau[:, rows] / limit**2
            matrix += 2.0 / limit**2 * np.einsum("k,krn,krm->nm", zb, e.dtau[:, ridx],
                                                 e.dtau[:, ridx])
        return Curvature(torque=weights, matrix=matrix)


class RestToRest(ConstraintKind):
    """Linear equalities ``A x = 0``: P1 = P0 and P_{nc-1} = P_{nc-2} for every joint.

    Zero velocity and (for cubic splines) zero acceleration at both ends; no curvature.
    The solvers get them as linear equalities (:meth:`matrix`).

    Args:
        joints: Names of the variables' joints, in column order.
        control_points: nc.
    """

    def __init__(self, joints: list[str], control_points: int) -> None:
        self.joints, self.nc = joints, control_points

    def names(self) -> list[RowName]:
        """("rest_to_rest", joint, control point) of every row (the later point of each
        merged pair), in row order."""
        return [("rest_to_rest", j, second) for _, second in self._pairs() for j in self.joints]

    def rows(self, e: Evaluation) -> Rows:
        A, b = self.matrix()
        return Rows(A @ e.x - b, A, np.zeros(len(b)), np.zeros(len(b)))

    def _pairs(self) -> tuple[tuple[int, int], tuple[int, int]]:
        return (0, 1), (self.nc - 2, self.nc - 1)

    def matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """A (m, n) and b (m,) of ``A x = b``."""
        nf = len(self.joints)
        n = self.nc * nf
        rows = []
        for first, second in self._pairs():
            for j in range(nf):
                row = np.zeros(n)
                row[first * nf + j], row[second * nf + j] = -1.0, 1.0
                rows.append(row)
        return np.array(rows), np.zeros(len(rows))
