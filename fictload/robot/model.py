"""Pinocchio models of DH tables (original or extended) and of URDF files.

:class:`RobotModel` bundles what the dynamics, the verification and the planner need:
the Pinocchio model with the table's gravity, the exact URDF text it was built from,
joint limits, actuator limits, joint terms, and which velocity indices are fictitious
(and what they measure).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import ConversionError, ModelError
from .dh import DHTable
from .fictitious import (
    ConstraintRow,
    FictitiousRequest,
    constraint_map,
    extend,
    reporting_offset,
    site_parent_link,
)
from .joint_terms import JointTerms
from .urdf import UNLIMITED, table_to_urdf_string
from .urdfdom import build_model, read_urdf_text


@dataclass(frozen=True, eq=False)
class ConstraintSite:
    """Where and how a real joint's constraint loads are reported.

    The reporting frame J in the world is ``oMf[parent_frame] * offset`` on the parent
    side, times the joint's own motion ``motion(q[index])`` on the child side.

    Attributes:
        joint: Real joint name.
        index: Velocity index of the real joint.
        joint_type: ``"revolute"`` or ``"prismatic"``.
        frame: ``"child"`` or ``"parent"``.
        parent_frame: Pinocchio frame on the parent side of the joint.
        offset: Placement of J (at q = 0) in ``parent_frame``.
        rows: The fictitious rows measuring this joint, in velocity order.
    """

    joint: str
    index: int
    joint_type: str
    frame: str
    parent_frame: str
    offset: pin.SE3
    rows: tuple[ConstraintRow, ...]

    @property
    def components(self) -> tuple[str, ...]:
        """Measured components, in row order."""
        return tuple(r.component for r in self.rows)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A Pinocchio model plus the fictload metadata around it.

    Attributes:
        model: Pinocchio model (gravity set), one velocity per joint.
        urdf: The exact URDF text the model was built from.
        names: Joint names in velocity order, shape (nv,).
        lower: Lower joint limits [rad or m], shape (nv,).
        upper: Upper joint limits [rad or m], shape (nv,).
        effort: Actuator limits |tau| [N m or N], ``inf`` where unlimited, shape (nv,).
        fictitious: Fictitious rows (velocity index, joint measured, component).
        sites: Reporting frames of the joints whose loads are measured, by joint name.
        table: The (possibly extended) DH table, if the model came from one.
        joint_terms: Passive joint torques T(q, q') (damping, stiffness, Coulomb), or
            ``None`` when the model has none.
    """

    model: pin.Model
    urdf: str
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    effort: np.ndarray
    fictitious: tuple[ConstraintRow, ...] = ()
    sites: dict[str, ConstraintSite] = field(default_factory=dict)
    table: DHTable | None = None
    joint_terms: JointTerms | None = None

    @property
    def nv(self) -> int:
        """Number of joint velocities (real and fictitious)."""
        return self.model.nv

    @property
    def fictitious_indices(self) -> np.ndarray:
        """Velocity indices of fictitious joints, shape (f,)."""
        return np.array([r.row for r in self.fictitious], dtype=int)

    @property
    def real_indices(self) -> np.ndarray:
        """Velocity indices of real joints, shape (n,)."""
        fict = set(self.fictitious_indices.tolist())
        return np.array([i for i in range(self.nv) if i not in fict], dtype=int)

    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of a link or frame; :class:`ModelError` if unknown."""
        if not self.model.existFrame(name):
            import difflib

            names = [f.name for f in self.model.frames]
            close = difflib.get_close_matches(name, names, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ModelError(f"no link or frame '{name}' in model '{self.model.name}'{hint}")
        return self.model.getFrameId(name)

    def site(self, joint: str, frame: str = "child") -> ConstraintSite:
        """Reporting frame of a real joint: its fictitious site, or one made from the table.

        Raises:
            ModelError: Unknown joint, or a URDF model without a site for it.
        """
        if joint in self.sites and self.sites[joint].frame == frame:
            return self.sites[joint]
        self.velocity_index(joint)
        if self.table is None:
            raise ModelError(f"joint {joint}: no reporting frame known (add fictitious "
                             "joints to the URDF first)")
        # Fictitious rows measure in their own frame only, so another frame gets none.
        return dh_site(self.table, joint, frame)

    def velocity_index(self, joint: str) -> int:
        """Velocity index of a joint by name; :class:`ModelError` if unknown."""
        if joint not in self.names:
            import difflib

            close = difflib.get_close_matches(joint, self.names, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ModelError(f"no joint '{joint}' in model '{self.model.name}'{hint}")
        return self.names.index(joint)


def _joint_arrays(model: pin.Model) -> tuple[tuple[str, ...], list[int]]:
    names, idx = [], []
    for jid in range(1, model.njoints):
        if model.nvs[jid] != 1 or model.nqs[jid] != 1:
            raise ConversionError(f"joint {model.names[jid]} has nq={model.nqs[jid]}, "
                                  f"nv={model.nvs[jid]}; fictload models need 1-DOF joints "
                                  "(revolute with limits or prismatic, never continuous)")
        names.append(model.names[jid])
        idx.append(model.idx_vs[jid])
    if idx != list(range(len(idx))):
        raise ConversionError("joint velocity indices are not in chain order")
    return tuple(names), idx


def model_from_table(table: DHTable,
                     requests: Iterable[FictitiousRequest] = ()) -> RobotModel:
    """Pinocchio model of a DH table, extended first by ``requests`` if any.

    Raises:
        ExtensionError: A request cannot be realised.
        ConversionError: Pinocchio rejects the generated URDF.
    """
    requests = list(requests)
    if requests:
        table = extend(table, requests)
    urdf = table_to_urdf_string(table)
    model = build_model(urdf, f"the URDF of table '{table.name}'")
    model.gravity = pin.Motion(np.asarray(table.gravity, float), np.zeros(3))
    names, _ = _joint_arrays(model)
    if list(names) != table.names:
        raise ConversionError(f"URDF joint order {names} differs from table {table.names}")

    def arr(attr: str) -> np.ndarray:
        return np.array([getattr(j, attr) for j in table.joints], dtype=float)

    effort = np.array([j.effort if j.effort is not None else np.inf for j in table.joints])
    rows = tuple(constraint_map(table))
    terms = JointTerms(len(table.joints), damping=arr("damping"), stiffness=arr("stiffness"),
                       q_rest=arr("rest"), coulomb=arr("coulomb"),
                       coulomb_velocity=arr("coulomb_velocity"))
    return RobotModel(
        model=model, urdf=urdf, names=names, lower=arr("lower"), upper=arr("upper"),
        effort=effort, fictitious=rows, sites=_dh_sites(table, rows), table=table,
        joint_terms=terms if not terms.is_zero else None,
    )


def _dh_sites(table: DHTable, rows: Sequence[ConstraintRow]) -> dict[str, ConstraintSite]:
    sites: dict[str, ConstraintSite] = {}
    for joint_name in dict.fromkeys(r.joint for r in rows):
        mine = tuple(r for r in rows if r.joint == joint_name)
        sites[joint_name] = dh_site(table, joint_name, mine[0].frame, mine)
    return sites


def dh_site(table: DHTable, joint_name: str, frame: str = "child",
            rows: tuple[ConstraintRow, ...] = ()) -> ConstraintSite:
    """Reporting frame of any real joint of a DH table (with or without fictitious rows)."""
    index = table.index(joint_name)
    joint = table.joints[index]
    return ConstraintSite(
        joint=joint_name, index=index, joint_type=joint.type, frame=frame,
        parent_frame=site_parent_link(table, joint_name),
        offset=pin.SE3(reporting_offset(table.convention, joint)), rows=rows)


def model_from_urdf(path: str | Path) -> RobotModel:
    """Pinocchio model of a URDF file (no fictitious joints; gravity -9.81 z).

    Raises:
        ConversionError: The file does not parse or has multi-DOF joints.
    """
    path = Path(path)
    text = read_urdf_text(path)
    model = build_model(text, str(path))
    names, _ = _joint_arrays(model)
    effort = np.where(model.effortLimit >= UNLIMITED, np.inf, model.effortLimit)
    return RobotModel(model=model, urdf=text, names=names,
                      lower=np.array(model.lowerPositionLimit),
                      upper=np.array(model.upperPositionLimit), effort=np.array(effort))

