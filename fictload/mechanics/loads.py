"""External loads applied to a manipulator.

Convention (``docs/conventions.md``): an external load acts ON the manipulator. A force
``F`` [N] and a moment ``M`` [N m] are applied at a point of a link, and the actuator torques
follow the paper's eq. 7::

    tau = M(q) qdd + V(q, qd) + G(q) - sum_k J_k(q)^T [F_k; M_k] + T(q, qd)

where ``J_k`` is the Jacobian of the application point (linear rows) and of the link
orientation (angular rows), both with world-aligned components.

Two ways of giving the components are supported:

* ``expressed_in="world"``: the components of ``F`` and ``M`` are fixed in the world frame
  (a hanging weight, a constant push). The point still moves with the link.
* ``expressed_in="local"``: the components are fixed in the named link frame and rotate with
  it (a thruster, a tool reaction).

:func:`resolve_loads` looks every load up in a :class:`pinocchio.Model` once, so the
per-sample loops of :mod:`fictload.mechanics.dynamics` do no string look-ups.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

__all__ = ["ExpressedIn", "ExternalLoad", "ResolvedLoad", "resolve_loads"]

ExpressedIn = Literal["world", "local"]
_EXPRESSED_IN_CHOICES = ("world", "local")


def _as_vector3(value: object, field: str) -> tuple[float, float, float]:
    """Check that ``value`` is three finite numbers and return them as a tuple.

    A tuple (not an array) keeps the frozen dataclass hashable and comparable with ``==``.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"ExternalLoad.{field} must be 3 numbers, got {value!r}") from error
    if array.shape != (3,):
        raise ValueError(
            f"ExternalLoad.{field} must have shape (3,), got shape {array.shape} ({value!r})"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"ExternalLoad.{field} must be finite, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


@dataclass(frozen=True)
class ExternalLoad:
    """A constant force and moment applied ON the manipulator at a point of one link.

    Attributes:
        frame: Name of a Pinocchio frame of the model (typically a link name, e.g.
            ``"wrist_3_link"``). The load acts on the body that carries this frame.
        point: Application point [m], shape (3,), coordinates in ``frame``. The moment
            ``moment`` is a pure couple added at that point.
        force: Force [N], shape (3,).
        moment: Moment (couple) [N m], shape (3,).
        expressed_in: ``"world"`` if the components of ``force`` and ``moment`` are fixed in
            the world frame, ``"local"`` if they are fixed in ``frame`` and rotate with it.

    Any length-3 array-like is accepted for ``point``, ``force`` and ``moment``; it is stored
    as a tuple of floats.

    Raises:
        ValueError: If a field is malformed; the message names the field.
    """

    frame: str
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    expressed_in: ExpressedIn = "world"

    def __post_init__(self) -> None:
        if not isinstance(self.frame, str) or not self.frame:
            raise ValueError(
                f"ExternalLoad.frame must be a non-empty frame name, got {self.frame!r}"
            )
        if self.expressed_in not in _EXPRESSED_IN_CHOICES:
            raise ValueError(
                f"ExternalLoad.expressed_in must be 'world' or 'local', got {self.expressed_in!r}"
            )
        # Frozen dataclass: normalise through object.__setattr__.
        for field in ("point", "force", "moment"):
            object.__setattr__(self, field, _as_vector3(getattr(self, field), field))


@dataclass(frozen=True, eq=False)
class ResolvedLoad:
    """An :class:`ExternalLoad` looked up in one model, ready for the inner loops.

    Attributes:
        load: The original load description.
        frame_id: Index of ``load.frame`` in ``model.frames``.
        joint_id: Index of the joint that carries the frame (``model.frames[i].parentJoint``),
            always >= 1 (a load on the fixed base would not act on the manipulator).
        point_in_joint: Application point [m], shape (3,), in the joint frame.
        force_local: Force [N], shape (3,). For ``"local"`` loads: components in the joint
            frame (constant). For ``"world"`` loads: world components (unchanged).
        moment_local: Moment [N m], shape (3,), same rule as ``force_local``.
        world_fixed: True for ``expressed_in == "world"``: the joint-frame components depend
            on the configuration and must be rotated for every sample.
    """

    load: ExternalLoad
    frame_id: int
    joint_id: int
    point_in_joint: np.ndarray
    force_local: np.ndarray
    moment_local: np.ndarray
    world_fixed: bool

    def local_wrench(self) -> np.ndarray:
        """Spatial force at the joint origin, joint-frame components, for a ``"local"`` load.

        Returns:
            ``[f; p x f + m]`` (linear first) [N, N m], shape (6,), as Pinocchio's ``fext``.

        Raises:
            ValueError: For a world-fixed load, whose local wrench depends on q.
        """
        if self.world_fixed:
            raise ValueError("local_wrench() is constant only for expressed_in='local' loads")
        return np.concatenate(
            [self.force_local, np.cross(self.point_in_joint, self.force_local) + self.moment_local]
        )


def resolve_loads(model: pin.Model, loads: Iterable[ExternalLoad]) -> tuple[ResolvedLoad, ...]:
    """Look loads up in a model once.

    Args:
        model: The Pinocchio model the loads will be used with.
        loads: External loads; an empty iterable is fine.

    Returns:
        One :class:`ResolvedLoad` per load, in the same order.

    Raises:
        ValueError: If an element is not an :class:`ExternalLoad`, if ``frame`` is not a frame
            of the model, or if the frame is attached to the fixed base (joint 0).
    """
    resolved = []
    for index, load in enumerate(loads):
        if not isinstance(load, ExternalLoad):
            raise ValueError(f"loads[{index}] must be an ExternalLoad, got {type(load).__name__}")
        if not model.existFrame(load.frame):
            raise ValueError(
                f"ExternalLoad.frame {load.frame!r} (loads[{index}]) is not a frame of model "
                f"{model.name!r}; known frames: {_frame_names(model)}"
            )
        frame_id = model.getFrameId(load.frame)
        frame = model.frames[frame_id]
        joint_id = int(frame.parentJoint)
        if joint_id == 0:
            raise ValueError(
                f"ExternalLoad.frame {load.frame!r} (loads[{index}]) is fixed to the base: a "
                "load there does not act on the manipulator"
            )
        # Frame placement in its joint frame: jMf. The point moves rigidly with the joint.
        joint_M_frame = frame.placement
        rotation = joint_M_frame.rotation
        point_in_joint = joint_M_frame.act(np.asarray(load.point))
        world_fixed = load.expressed_in == "world"
        if world_fixed:
            force, moment = np.asarray(load.force), np.asarray(load.moment)
        else:
            force = rotation @ np.asarray(load.force)
            moment = rotation @ np.asarray(load.moment)
        resolved.append(
            ResolvedLoad(
                load=load,
                frame_id=int(frame_id),
                joint_id=joint_id,
                point_in_joint=_read_only(point_in_joint),
                force_local=_read_only(force),
                moment_local=_read_only(moment),
                world_fixed=world_fixed,
            )
        )
    return tuple(resolved)


def _frame_names(model: pin.Model, limit: int = 12) -> Sequence[str]:
    names = [frame.name for frame in model.frames]
    return names if len(names) <= limit else [*names[:limit], "..."]


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array
