"""Fictitious joints inserted into an arbitrary URDF, and model reduction by locking joints.

The DH route (:mod:`fictload.robot.fictitious`) needs a DH table. This module does the same for
any URDF: at a named revolute or prismatic joint it inserts zero-mass *fictitious joints*
(held at zero displacement) whose generalised forces are the joint's constraint loads, in
the sign convention of ``docs/conventions.md`` (the wrench the parent side exerts on the
child side).

Reporting frame rule. For a URDF joint with parent link P, origin O and unit axis a::

    J = P * O * R_align

where ``R_align`` is the rotation of smallest angle that takes z onto a (``R_align = I``
for a = z; a rotation by pi about x for a = -z). So J's origin is the joint origin and
J's z axis is the joint axis; the components ``fx fy fz mx my mz`` are along J's axes,
moments about J's origin. ``frame: child``: J moves with the joint,
``J_child = J * motion(q)`` with ``motion`` = Rz(q) (revolute) or Tz(q) (prismatic);
``frame: parent``: J at q = 0, fixed to P. The component the joint actuates (``mz`` of a
revolute joint, ``fz`` of a prismatic one) is not a constraint load and is refused.

Construction, for components c_1..c_k (in the order given), all fictitious joints with
``lower = upper = 0``, prismatic for forces, revolute for moments, axes through J's origin
along J's axes, massless helper links in between (``<joint>_fict_<c>_link``):

* child side: ``P --real--> <joint>_helper --fict c_1--> ... --fict c_k--> C``. The real
  joint keeps its origin, axis and limits. Fictitious joint m moves by
  ``A_m * motion(e_m, f_m) * B_m`` with ``A_1 = R_align`` (from the real joint's frame to
  J), ``B_k = R_align^-1`` (back to the real joint's frame, so that the original child
  link C sits exactly where it was), all other A, B identity. In URDF terms its origin is
  ``A_m B_m`` and its axis ``B_m^-1 e_m``: only the last joint's axis differs from e_m
  (it is ``R_align e_k``), and with a single component origin = I and axis = R_align e_1.
* parent side: ``P --fict c_1--> ... --fict c_k--> <joint>_fict_<c_k>_link --real--> C``.
  The first fictitious origin is ``O R_align`` (it sits at J), the others are identity,
  axes are e_m. The real joint gets origin ``R_align^-1`` and keeps its axis a (a is
  expressed in P * O, which is exactly the frame after that origin).

Either way, with the fictitious values at zero, every original link has its original
pose for all q, and the mass distribution is unchanged, so the real joints' torques are
those of the original model. ``ConstraintSite.parent_frame`` is P and
``ConstraintSite.offset`` is ``O R_align``.

Locking. :func:`reduce_model` locks joints at reference values with
``pinocchio.buildReducedModel`` (e.g. the 36-dof human model becomes torso + right arm)
and recomputes names, limits, fictitious rows and sites for the new velocity indices; its
``urdf`` text has the locked joints written as fixed joints at their reference values.

yourdfpy drops some URDF content on writing; this module puts back ``<mimic>``,
``<safety_controller>`` and ``<calibration>`` of joints, top-level elements it does not
model (``<transmission>``, ``<gazebo>``, ...) and leading comments. Mesh file names are
written exactly as read.
"""

from __future__ import annotations

import copy
import difflib
import io
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy
from lxml import etree

from ..exceptions import ConversionError, ExtensionError, ModelError
from ..files import write_text_atomic
from .dh import COMPONENTS
from .fictitious import ConstraintRow, FictitiousRequest, _check_words, parse_request
from .joint_terms import JointTerms
from .model import ConstraintSite, RobotModel, _joint_arrays
from .urdf import UNLIMITED
from .urdf_metadata import (
    RecordedConstraint,
    add_constraint_elements,
    read_constraint_elements,
    records_by_joint,
)
from .urdfdom import build_model, read_urdf_text

__all__ = [
    "FictitiousSite",
    "add_fictitious",
    "add_fictitious_file",
    "axis_alignment",
    "lock_all_but",
    "model_with_fictitious",
    "model_with_sites",
    "reduce_model",
]

MOVABLE = ("revolute", "prismatic")
_UNIT = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]),
         "z": np.array([0.0, 0.0, 1.0])}
_KEPT_JOINT_TAGS = ("mimic", "safety_controller", "calibration")
_YOURDFPY_TOP_TAGS = ("link", "joint", "material")

RequestLike = FictitiousRequest | str
URDFSource = str | os.PathLike | yourdfpy.URDF | yourdfpy.Robot


# --------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------


def axis_alignment(axis: Sequence[float]) -> np.ndarray:
    """The rotation of smallest angle that takes z onto ``axis``, shape (3, 3).

    For ``axis`` = -z (angle pi, axis not unique) it is the rotation by pi about x.
    Canonical axes (±x, ±y, ±z) give matrices with exact 0/±1 entries.

    Args:
        axis: Joint axis, shape (3,), any non-zero length.

    Raises:
        ValueError: Zero-length axis.
    """
    a = np.asarray(axis, dtype=float)
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:
        raise ValueError(f"axis {a.tolist()} has zero length")
    a = a / norm
    v = np.array([-a[1], a[0], 0.0])  # z x a
    s, c = float(np.hypot(a[0], a[1])), float(a[2])
    if s == 0.0:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = v / s
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    # Rodrigues with cos = c, sin = s.
    return c * np.eye(3) + s * skew + (1.0 - c) * np.outer(k, k)


def _homogeneous(rotation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    return out


def _motion(joint_type: str, axis: np.ndarray, value: float) -> np.ndarray:
    """Transform of a joint about / along unit ``axis`` by ``value`` [rad or m], (4, 4)."""
    out = np.eye(4)
    if joint_type == "revolute":
        out[:3, :3] = pin.AngleAxis(value, axis).matrix()
    else:
        out[:3, 3] = value * axis
    return out


def _clean(x: np.ndarray) -> np.ndarray:
    """Floating-point dust (|x| < 1e-15) to exact zeros, for readable axes."""
    x = np.array(x, dtype=float)
    x[np.abs(x) < 1e-15] = 0.0
    return x


# --------------------------------------------------------------------------------------
# Sites
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FictitiousSite:
    """One joint's fictitious joints in a URDF, independent of velocity indices.

    Attributes:
        joint: Real joint name.
        joint_type: ``"revolute"`` or ``"prismatic"``.
        frame: ``"child"`` or ``"parent"``.
        parent_link: Parent link P of the real joint.
        offset: Reporting frame J at q = 0 in P, ``O R_align``, shape (4, 4).
        components: Measured components, in chain order.
        names: Fictitious joint names ``<joint>_fict_<component>``, in chain order.
    """

    joint: str
    joint_type: str
    frame: str
    parent_link: str
    offset: np.ndarray
    components: tuple[str, ...]
    names: tuple[str, ...]

    def constraint_site(self, names: Sequence[str], with_rows: bool = True) -> ConstraintSite:
        """The :class:`ConstraintSite` for a model whose joints are ``names``.

        Args:
            names: Joint names of the Pinocchio model, in velocity order.
            with_rows: ``False`` for a model without the fictitious joints (the original
                model, used as an oracle): the site then has no rows.
        """
        names = list(names)
        rows = tuple(ConstraintRow(names.index(n), n, self.joint, c, self.frame)
                     for n, c in zip(self.names, self.components, strict=True)) \
            if with_rows else ()
        return ConstraintSite(joint=self.joint, index=names.index(self.joint),
                              joint_type=self.joint_type, frame=self.frame,
                              parent_frame=self.parent_link, offset=pin.SE3(self.offset),
                              rows=rows)


def _actuated(joint_type: str) -> str:
    return "mz" if joint_type == "revolute" else "fz"


def _five(joint_type: str) -> tuple[str, ...]:
    return tuple(c for c in COMPONENTS if c != _actuated(joint_type))


def _hint(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _as_request(request: RequestLike) -> FictitiousRequest:
    if isinstance(request, str):
        return parse_request(request)
    _check_words(request)
    return request


# --------------------------------------------------------------------------------------
# Reading and writing URDF
# --------------------------------------------------------------------------------------


@dataclass
class _Document:
    """A parsed URDF: yourdfpy's robot plus what yourdfpy does not keep."""

    robot: yourdfpy.Robot
    source: str
    extras: list[etree._Element]  # top-level elements yourdfpy ignores
    comments: list[str]  # leading comments
    joint_tags: dict[str, list[etree._Element]]  # per joint: mimic, safety_controller, ...
    constraints: dict[str, RecordedConstraint] = field(default_factory=dict)


def _parse_text(text: str, source: str) -> _Document:
    data = text.encode() if isinstance(text, str) else text
    try:
        root = etree.fromstring(data, parser=etree.XMLParser(remove_blank_text=True))
    except etree.XMLSyntaxError as exc:
        raise ConversionError(f"{source}: not a valid URDF (XML error: {exc})") from None
    if root.tag != "robot":
        raise ConversionError(f"{source}: not a valid URDF (root element is <{root.tag}>, "
                              "expected <robot>)")
    build_model(text if isinstance(text, str) else data.decode(), source)  # urdfdom's word first
    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False,
                                  load_meshes=False, filename_handler=_same_name)
    except Exception as exc:  # yourdfpy raises bare KeyError / AttributeError / ValueError
        raise ConversionError(f"{source}: not a valid URDF ({type(exc).__name__}: "
                              f"{' '.join(str(exc).split())})") from None
    urdf.validate()
    if urdf.errors:
        raise ConversionError(f"{source}: not a valid URDF ({urdf.errors[0]})")
    extras, comments, seen_element = [], [], False
    for child in root:
        if isinstance(child, etree._Comment):
            if not seen_element:
                comments.append(child.text or "")
        else:
            seen_element = True
            if child.tag not in _YOURDFPY_TOP_TAGS:
                extras.append(copy.deepcopy(child))
    joint_tags = {j.get("name"): [copy.deepcopy(e) for e in j if e.tag in _KEPT_JOINT_TAGS]
                  for j in root.findall("joint")}
    constraints = {r.name: r for r in read_constraint_elements(root, source)}
    return _Document(urdf.robot, source, extras, comments, joint_tags, constraints)


def _same_name(name: str) -> str:
    """yourdfpy filename handler that keeps mesh references as written."""
    return name


def _read(source_obj: URDFSource, source: str | None) -> _Document:
    if isinstance(source_obj, yourdfpy.URDF | yourdfpy.Robot):
        robot = source_obj.robot if isinstance(source_obj, yourdfpy.URDF) else source_obj
        label = source or f"robot '{robot.name}'"
        return _Document(copy.deepcopy(robot), label, [], [], {})
    is_file_name = isinstance(source_obj, str) and not source_obj.lstrip().startswith("<") \
        and Path(source_obj).is_file()
    if isinstance(source_obj, os.PathLike) or is_file_name:
        path = Path(source_obj)
        return _parse_text(read_urdf_text(path), source or str(path))
    if isinstance(source_obj, str):
        if not source_obj.lstrip().startswith("<"):
            raise ConversionError(f"{source or 'URDF text'}: neither URDF text nor an "
                                  f"existing file ({source_obj[:60]!r})")
        return _parse_text(source_obj, source or "URDF text")
    raise TypeError(f"expected URDF text, a path or a yourdfpy URDF/Robot, got "
                    f"{type(source_obj).__name__}")


def _optional_attributes(element: etree._Element, tag: str, values: Mapping) -> None:
    attrib = {k: (v if isinstance(v, str) else repr(float(v)))
              for k, v in values.items() if v is not None}
    etree.SubElement(element, tag, attrib=attrib)


def _write(doc: _Document, header: Sequence[str] = ()) -> str:
    """URDF text of ``doc``: yourdfpy's writer plus what it leaves out."""
    urdf = yourdfpy.URDF(robot=doc.robot, build_scene_graph=False, load_meshes=False,
                         filename_handler=_same_name)
    tree = urdf.write_xml()
    root = tree.getroot()
    joints = {j.name: j for j in doc.robot.joints}
    for element in root.findall("joint"):
        name = element.get("name")
        if name in doc.joint_tags:
            element.extend(copy.deepcopy(e) for e in doc.joint_tags[name])
            continue
        joint = joints[name]  # a robot given as an object: write what yourdfpy skips
        if joint.mimic is not None:
            _optional_attributes(element, "mimic", vars(joint.mimic))
        if joint.safety_controller is not None:
            _optional_attributes(element, "safety_controller", vars(joint.safety_controller))
        if joint.calibration is not None:
            _optional_attributes(element, "calibration", vars(joint.calibration))
    for i, line in enumerate([*doc.comments, *header]):
        root.insert(i, etree.Comment(line.replace("--", "- -")))
    root.extend(copy.deepcopy(e) for e in doc.extras)
    add_constraint_elements(root, doc.constraints)
    return etree.tostring(tree, pretty_print=True, xml_declaration=True,
                          encoding="utf-8").decode()


# --------------------------------------------------------------------------------------
# Insertion
# --------------------------------------------------------------------------------------


def _joint_axis(joint: yourdfpy.Joint) -> np.ndarray:
    axis = np.array([1.0, 0.0, 0.0] if joint.axis is None else joint.axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:
        raise ExtensionError(f"joint {joint.name} has a zero-length axis")
    return axis / norm


def _origin(joint: yourdfpy.Joint) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.array(joint.origin, dtype=float)


def _check_request(doc: _Document, request: FictitiousRequest) -> tuple[str, ...]:
    """Validate one request against the robot; returns the components to insert."""
    joints = {j.name: j for j in doc.robot.joints}
    joint = joints.get(request.at)
    if request.at in {r.joint for r in doc.constraints.values()}:
        raise ExtensionError(f"{doc.source}: joint {request.at} already has fictitious "
                             "joints recorded in the file; request other joints, or start "
                             "from the URDF without them")
    if joint is None:
        movable = [j.name for j in doc.robot.joints if j.type in MOVABLE]
        raise ExtensionError(f"{doc.source}: no joint '{request.at}'"
                             f"{_hint(request.at, movable)}")
    if "_fict_" in joint.name:
        raise ExtensionError(f"{doc.source}: joint {joint.name} is itself fictitious; "
                             "request loads at a real joint")
    if joint.type not in MOVABLE:
        why = {"continuous": "a continuous joint has nq = 2 in Pinocchio; declare it "
                             "revolute with limits",
               "fixed": "a fixed joint has no degree of freedom whose loads fictload "
                        "reports"}.get(joint.type, "fictload handles 1-DOF joints only")
        raise ExtensionError(f"{doc.source}: joint {joint.name} is {joint.type}: {why}; "
                             "fictitious joints go at revolute or prismatic joints")
    components = request.components or _five(joint.type)
    actuated = _actuated(joint.type)
    if actuated in components:
        what = "torque about" if joint.type == "revolute" else "force along"
        raise ExtensionError(
            f"{doc.source}: component {actuated} at joint {joint.name} is what the "
            f"{joint.type} joint itself actuates (its {what} the joint axis, J's z), not a "
            f"constraint load; ask for some of {', '.join(_five(joint.type))}")
    return tuple(components)


def _fictitious_joint(name: str, component: str, parent: str, child: str,
                      origin: np.ndarray, axis: np.ndarray) -> yourdfpy.Joint:
    return yourdfpy.Joint(
        name=name, type="prismatic" if component.startswith("f") else "revolute",
        parent=parent, child=child, origin=origin, axis=_clean(axis),
        limit=yourdfpy.Limit(effort=UNLIMITED, velocity=UNLIMITED, lower=0.0, upper=0.0))


def _insert(doc: _Document, joint_name: str, components: Sequence[str],
            side: str) -> FictitiousSite:
    """Insert one joint's fictitious chain into ``doc.robot`` (in place)."""
    robot = doc.robot
    position = next(i for i, j in enumerate(robot.joints) if j.name == joint_name)
    real = robot.joints[position]
    parent, child = real.parent, real.child
    origin, axis = _origin(real), _joint_axis(real)
    align = axis_alignment(axis)
    align4, unalign4 = _homogeneous(align), _homogeneous(align.T)
    names = tuple(f"{joint_name}_fict_{c}" for c in components)
    links = [f"{n}_link" for n in names]
    # Child side: the real joint ends at the helper, the last fictitious joint at C.
    new_links = [f"{joint_name}_helper", *links[:-1]] if side == "child" else links
    taken = {j.name for j in robot.joints} | {link.name for link in robot.links}
    clash = next((n for n in [*names, *new_links] if n in taken), None)
    if clash is not None:
        raise ExtensionError(f"{doc.source}: cannot add fictitious joints at {joint_name}: "
                             f"the URDF already has a joint or link named '{clash}'")
    units = [_UNIT[c[1]] for c in components]
    last = len(components) - 1
    chain = []
    if side == "child":
        for m, comp in enumerate(components):
            # Joint m moves by A_m motion(e_m) B_m: origin A_m B_m, axis B_m^-1 e_m.
            a_m = align4 if m == 0 else np.eye(4)
            b_m = unalign4 if m == last else np.eye(4)
            chain.append(_fictitious_joint(names[m], comp, new_links[m],
                                           child if m == last else new_links[m + 1],
                                           a_m @ b_m, b_m[:3, :3].T @ units[m]))
        real.child = new_links[0]
        robot.joints[position + 1:position + 1] = chain
    else:
        for m, comp in enumerate(components):
            chain.append(_fictitious_joint(names[m], comp, parent if m == 0 else links[m - 1],
                                           links[m], origin @ align4 if m == 0 else np.eye(4),
                                           units[m]))
        # The real joint now starts at J = P O R_align: origin R_align^-1, axis unchanged.
        real.parent, real.origin = links[-1], unalign4
        robot.joints[position:position] = chain
    robot.links.extend(yourdfpy.Link(name=n) for n in new_links)
    site = FictitiousSite(joint=joint_name, joint_type=real.type, frame=side,
                          parent_link=parent, offset=origin @ align4,
                          components=tuple(components), names=names)
    doc.constraints.update(_records(site))
    return site


def _records(site: FictitiousSite) -> dict[str, RecordedConstraint]:
    return {n: RecordedConstraint(n, site.joint, c, site.frame, site.parent_link, site.offset)
            for n, c in zip(site.names, site.components, strict=True)}


def _recorded_sites(doc: _Document) -> tuple[FictitiousSite, ...]:
    """The fictitious joints the file itself records (a URDF written by fictload)."""
    joints = {j.name: j for j in doc.robot.joints}
    sites = []
    for joint, records in records_by_joint(doc.constraints.values()).items():
        real = joints.get(joint)
        first = records[0]
        bad = next((r.name for r in records if r.name not in joints
                    or joints[r.name].type not in MOVABLE), None)
        if real is None or real.type not in MOVABLE or bad is not None:
            raise ConversionError(f"{doc.source}: <fictload:constraint> of joint "
                                  f"{bad or first.name} refers to joint {joint}, which is not "
                                  "a revolute or prismatic joint of the file",
                                  source=doc.source, field=bad or first.name)
        if any(r.frame != first.frame or r.parent_link != first.parent_link
               or not np.allclose(r.offset, first.offset, atol=1e-9) for r in records):
            raise ConversionError(f"{doc.source}: the fictitious joints of {joint} record "
                                  "different reporting frames", source=doc.source, field=joint)
        sites.append(FictitiousSite(joint=joint, joint_type=real.type, frame=first.frame,
                                    parent_link=first.parent_link, offset=first.offset,
                                    components=tuple(r.component for r in records),
                                    names=tuple(r.name for r in records)))
    return tuple(sites)


def _plan(doc: _Document, requests: Iterable[RequestLike]
          ) -> list[tuple[FictitiousRequest, tuple[str, ...]]]:
    """Validate every request before anything is changed."""
    plan, seen = [], set()
    for request in map(_as_request, requests):
        if request.at in seen:
            raise ExtensionError(f"{doc.source}: joint {request.at} requested twice; give "
                                 "all its components in one request")
        seen.add(request.at)
        plan.append((request, _check_request(doc, request)))
    return plan


def _header(sites: Sequence[FictitiousSite]) -> list[str]:
    if not sites:
        return []
    entries = ", ".join(f"{n} = {s.joint} {c} ({s.frame})" for s in sites
                        for n, c in zip(s.names, s.components, strict=True))
    return [" fictitious joints added by fictload (zero mass, held at 0; their efforts are "
            "the constraint loads in J = parent link * joint origin * R_align, z along the "
            f"joint axis): {entries} "]


def add_fictitious(urdf_text_or_robot: URDFSource, requests: Iterable[RequestLike],
                   source: str | None = None) -> tuple[str, tuple[FictitiousSite, ...]]:
    """Insert fictitious joints at named joints of a URDF.

    Args:
        urdf_text_or_robot: URDF text (a ``str`` starting with ``<``), a file path
            (``pathlib.Path`` or ``str``), or a ``yourdfpy.URDF`` / ``yourdfpy.Robot``
            (not modified).
        requests: :class:`~fictload.robot.fictitious.FictitiousRequest` objects or strings
            ``JOINT[:c1,c2,...[:parent|child]]``; no components means all five
            constraint components.
        source: Name used in error messages (default: the file name or "URDF text").

    Returns:
        The new URDF text, and one :class:`FictitiousSite` per request, in request order.

    Raises:
        ConversionError: The URDF does not parse.
        ExtensionError: Unknown joint or component, actuated component, unsupported
            joint type, a joint requested twice, or a name clash.
    """
    doc = _read(urdf_text_or_robot, source)
    plan = _plan(doc, requests)
    sites = tuple(_insert(doc, r.at, comps, r.frame) for r, comps in plan)
    return _write(doc, _header(sites)), sites


# --------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------


def _model(text: str, source: str, sites: Sequence[FictitiousSite],
           with_rows: bool) -> RobotModel:
    """RobotModel of URDF text (gravity -9.81 z, as :func:`~.model.model_from_urdf`)."""
    model = build_model(text, source)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    names, _ = _joint_arrays(model)
    effort = np.where(model.effortLimit >= UNLIMITED, np.inf, model.effortLimit)
    built = {s.joint: s.constraint_site(names, with_rows) for s in sites}
    rows = tuple(sorted((r for s in built.values() for r in s.rows), key=lambda r: r.row))
    return RobotModel(model=model, urdf=text, names=names,
                      lower=np.array(model.lowerPositionLimit),
                      upper=np.array(model.upperPositionLimit), effort=np.array(effort),
                      fictitious=rows, sites=built)


def _build(path: str | os.PathLike, requests: Iterable[RequestLike], insert: bool,
           lock: Sequence[str], keep: Sequence[str] | None,
           reference: Mapping[str, float] | None) -> RobotModel:
    path = Path(path)
    original = read_urdf_text(path)
    doc = _parse_text(original, str(path))
    recorded = _recorded_sites(doc)
    # The oracle model is built from the file as it is, not from our rewrite of it; joints
    # the file records as fictitious are fixed in it (held at zero, they move nothing).
    oracle = original if not recorded else _write(_fixed(copy.deepcopy(doc), {
        name: 0.0 for site in recorded for name in site.names}))
    plan = _plan(doc, requests)
    inserted = tuple(_insert(doc, r.at, comps, r.frame) for r, comps in plan)
    text = oracle
    if insert:
        text = _write(doc, _header(inserted)) if inserted else original
    robot = _model(text, str(path), recorded + inserted, with_rows=insert)
    if lock or keep is not None:
        robot = reduce_model(robot, lock, keep=keep, reference=reference)
    return robot


def model_with_fictitious(path: str | os.PathLike, requests: Iterable[RequestLike],
                          lock: Sequence[str] = (), *, keep: Sequence[str] | None = None,
                          reference: Mapping[str, float] | None = None) -> RobotModel:
    """Pinocchio model of a URDF file with fictitious joints, optionally reduced.

    Args:
        path: URDF file.
        requests: Fictitious-joint requests (see :func:`add_fictitious`).
        lock: Real joints to lock (see :func:`reduce_model`).
        keep: Alternatively, the real joints to keep; all others are locked.
        reference: Lock values [rad or m] by joint name; default 0.

    Returns:
        The model with ``names`` in velocity order, ``fictitious`` rows and ``sites``
        filled (gravity -9.81 z, no joint terms).

    Raises:
        ConversionError: The file does not parse or has multi-DOF joints.
        ExtensionError: A request cannot be realised or is at a locked joint.
        ModelError: Unknown joint in ``lock`` / ``keep`` / ``reference``.
    """
    return _build(path, requests, True, lock, keep, reference)


def model_with_sites(path: str | os.PathLike, requests: Iterable[RequestLike],
                     lock: Sequence[str] = (), *, keep: Sequence[str] | None = None,
                     reference: Mapping[str, float] | None = None) -> RobotModel:
    """The ORIGINAL model of a URDF file, with the reporting frames of ``requests``.

    No joint is inserted; the sites have no rows, so
    :class:`~fictload.mechanics.constraints.ConstraintLoadSolver` reports the full wrench in J
    from Pinocchio's ``data.f`` — the independent oracle for
    :func:`model_with_fictitious` (e.g. as ``original`` of
    :class:`~fictload.mechanics.verify.Verifier`). Arguments as :func:`model_with_fictitious`.
    """
    return _build(path, requests, False, lock, keep, reference)


def add_fictitious_file(in_path: str | os.PathLike, requests: Iterable[RequestLike],
                        out_path: str | os.PathLike | None = None, *,
                        lock: Sequence[str] = (), keep: Sequence[str] | None = None,
                        reference: Mapping[str, float] | None = None) -> str:
    """Extend a URDF file, check the result fully, then write it.

    The extended (and, with ``lock`` / ``keep``, reduced: locked joints become fixed
    joints at their reference values) URDF is built into a fictload model before
    ``out_path`` is touched, so an error leaves no file behind.

    Args:
        in_path: Input URDF file.
        requests: Fictitious-joint requests (see :func:`add_fictitious`).
        out_path: Where to write the result; ``None`` writes nothing.
        lock: Real joints to lock (see :func:`reduce_model`).
        keep: Alternatively, the real joints to keep.
        reference: Lock values [rad or m] by joint name; default 0.

    Returns:
        The URDF text written (or that would be written).

    Raises:
        ConversionError, ExtensionError, ModelError: as :func:`model_with_fictitious`,
            and ConversionError if ``out_path`` cannot be written.
    """
    text = model_with_fictitious(in_path, requests, lock, keep=keep, reference=reference).urdf
    if out_path is not None:
        try:
            write_text_atomic(out_path, text)
        except OSError as exc:
            raise ConversionError(f"{out_path}: cannot write ({exc.strerror})") from None
    return text


# --------------------------------------------------------------------------------------
# Locking
# --------------------------------------------------------------------------------------


def lock_all_but(robot: RobotModel | Sequence[str], keep: Iterable[str]) -> tuple[str, ...]:
    """The real joints to lock so that only ``keep`` (and their fictitious joints) move.

    Args:
        robot: A model, or joint names.
        keep: Real joint names to keep.

    Returns:
        Joint names to lock, in velocity order.

    Raises:
        ModelError: A name in ``keep`` is not a joint.
    """
    names = list(robot.names) if isinstance(robot, RobotModel) else list(robot)
    fictitious = ({r.name for r in robot.fictitious} if isinstance(robot, RobotModel)
                  else {n for n in names if "_fict_" in n})
    keep = list(keep)
    for name in keep:
        if name not in names:
            raise ModelError(f"cannot keep joint '{name}': no such joint{_hint(name, names)}")
    return tuple(n for n in names if n not in keep and n not in fictitious)


def _check_lock(robot: RobotModel, lock: Sequence[str],
                reference: Mapping[str, float]) -> None:
    fictitious = {r.name for r in robot.fictitious}
    for name in lock:
        if name not in robot.names:
            raise ModelError(f"cannot lock joint '{name}': no such joint in model "
                             f"'{robot.model.name}'{_hint(name, robot.names)}")
        if name in fictitious:
            raise ModelError(f"cannot lock joint {name}: it is fictitious; drop its "
                             "component from the request instead")
        if name in robot.sites:
            raise ExtensionError(f"fictitious joints requested at joint {name}, which is "
                                 "locked; keep the joint or drop the request")
    for name in reference:
        if name not in lock:
            raise ModelError(f"reference value for joint '{name}', which is not locked"
                             f"{_hint(name, lock)}")


def _locked_urdf(robot: RobotModel, values: Mapping[str, float]) -> str:
    """URDF text of ``robot`` with the joints in ``values`` fixed at those values."""
    doc = _fixed(_read(robot.urdf, f"model '{robot.model.name}'"), values)
    listing = ", ".join(f"{n} = {v:.17g}" for n, v in values.items())
    return _write(doc, [f" locked by fictload (fixed joints at these values, rad or m): "
                        f"{listing} "])


def _fixed(doc: _Document, values: Mapping[str, float]) -> _Document:
    """``doc`` (changed in place) with the joints in ``values`` fixed at those values."""
    for joint in doc.robot.joints:
        if joint.name in values:
            joint.origin = _origin(joint) @ _motion(joint.type, _joint_axis(joint),
                                                    values[joint.name])
            joint.type, joint.axis, joint.limit, joint.dynamics = "fixed", None, None, None
            joint.mimic = joint.safety_controller = joint.calibration = None
            doc.joint_tags[joint.name] = []
            doc.constraints.pop(joint.name, None)
    return doc


def reduce_model(robot: RobotModel, lock: Sequence[str] = (), *,
                 keep: Sequence[str] | None = None,
                 reference: Mapping[str, float] | None = None) -> RobotModel:
    """Lock joints of a model at reference values (``pinocchio.buildReducedModel``).

    Works on models from URDF files (with or without fictitious joints) and from DH
    tables (:func:`fictload.robot.model.model_from_table`). Names, limits, efforts, joint
    terms, fictitious rows and sites are recomputed for the reduced model's velocity
    indices. The result has no DH table (its rows no longer match the model); its
    ``urdf`` has the locked joints as fixed joints at their reference values.

    Args:
        robot: Model to reduce.
        lock: Real joints to lock.
        keep: Alternatively, the real joints to keep (all other real joints are locked);
            give ``lock`` or ``keep``, not both.
        reference: Lock values [rad or m] by joint name; joints not listed lock at 0.

    Returns:
        The reduced model (the same object if nothing is locked).

    Raises:
        ModelError: Unknown joint, a fictitious joint in ``lock``, ``reference`` for a
            joint that is not locked, or both ``lock`` and ``keep``.
        ExtensionError: A locked joint has fictitious joints (a request on it).
    """
    if keep is not None:
        if lock:
            raise ModelError("give joints to lock or joints to keep, not both")
        lock = lock_all_but(robot, keep)
    lock = list(dict.fromkeys(lock))
    reference = dict(reference or {})
    _check_lock(robot, lock, reference)
    if not lock:
        return robot
    model = robot.model
    q_ref = pin.neutral(model)
    for name in lock:
        q_ref[model.idx_qs[model.getJointId(name)]] = float(reference.get(name, 0.0))
    reduced = pin.buildReducedModel(model, [model.getJointId(n) for n in lock], q_ref)
    reduced.gravity = pin.Motion(model.gravity)
    names, _ = _joint_arrays(reduced)
    old = [robot.names.index(n) for n in names]
    fictitious = tuple(replace(r, row=names.index(r.name)) for r in robot.fictitious)
    sites = {j: replace(s, index=names.index(j),
                        rows=tuple(replace(r, row=names.index(r.name)) for r in s.rows))
             for j, s in robot.sites.items()}
    terms = robot.joint_terms
    if terms is not None:
        terms = JointTerms(len(names), damping=terms.damping[old],
                           stiffness=terms.stiffness[old], q_rest=terms.q_rest[old],
                           coulomb=terms.coulomb[old],
                           coulomb_velocity=terms.coulomb_velocity[old])
    values = {n: float(q_ref[model.idx_qs[model.getJointId(n)]]) for n in lock}
    return RobotModel(model=reduced, urdf=_locked_urdf(robot, values), names=names,
                      lower=robot.lower[old], upper=robot.upper[old],
                      effort=robot.effort[old], fictitious=fictitious, sites=sites,
                      table=None, joint_terms=terms)
