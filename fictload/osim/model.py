"""A fictload model as an OpenSim model file (``.osim``), written as plain XML.

The model goes through fictload's own loading (:func:`fictload.robot.loading.load_models`),
so a DH table, an extended table and a URDF give the same structure as everywhere else in
fictload: the URDF the Pinocchio model was built from (for a DH table, the one
:mod:`fictload.robot.urdf` writes; an extended table is exported without its fictitious
rows, see below) and the model's gravity. Mapping, URDF element by element:

* each ``<link>`` becomes a ``Body`` of the same name (mass, centre of mass, inertia about
  the centre of mass in the body frame: the URDF inertial frame's rotation is applied);
  the root link ``world``, if there is one, is OpenSim's ``ground``, any other root link
  is welded to it (``WeldJoint`` ``<root>_to_ground``);
* a ``revolute`` joint becomes a ``PinJoint``, a ``prismatic`` one a
  ``SliderJoint``, a ``fixed`` one a ``WeldJoint``, each named as the URDF joint, with one
  ``Coordinate`` named as the joint (so that fictload's joint names are the coordinate
  names of motion files, :mod:`fictload.planning.storage`), its range the joint limits
  (clamped);
* the joint frames are fictload's reporting frames J (:mod:`fictload.robot.urdf_fictitious`:
  ``J = P * O * R_align``, z along the joint axis): a ``PinJoint`` turns about z of its
  frames, so its parent frame is J at q = 0 and its child frame is J moving with the joint;
  a ``SliderJoint`` slides along x, so its frames are J turned by ``Ry(-pi/2)`` (x onto J's
  z). JointReaction's loads at a joint are then at J's origin;
* with ``actuators`` (the default) each coordinate gets a ``CoordinateActuator``
  ``<joint>_actuator`` of optimal force 1, so a control is the joint torque [N m] or force
  [N] (its control range is the effort limit when the model has one): an inverse dynamics
  result drives it directly (``AnalyzeTool`` with a controls file);
* visual geometry: ``<mesh>`` visuals become ``Mesh`` geometry on an offset frame at the
  visual's origin. OpenSim reads ``.stl``, ``.obj`` and ``.vtp``; for any other format the
  link's collision mesh is used when it is one of those, else the visual is left out with
  a warning. Boxes, spheres and cylinders become ``Brick``, ``Sphere`` and ``Cylinder``.
  Mesh paths are written absolute (``package://`` resolved against example-robot-data).

Simbody refuses a massless body after a moving joint when no mass is welded to it
("terminal massless body"; DH tables have such rows where several joints meet, e.g. the
human model's shoulder): such a body gets :data:`PLACEHOLDER_MASS` at its origin, said in a
comment in the file.

Fictitious joints are not exported: OpenSim's JointReaction reports the full reaction
wrench at every joint, so it needs none (an extended table is exported as the table it was
extended from, :meth:`~fictload.robot.dh.DHTable.without_fictitious`; a URDF's fictitious
joints are dropped with the original model of :func:`~fictload.robot.loading.load_models`).

Every number is written with all its digits (``repr``), so OpenSim computes with exactly
fictload's values. OpenSim writes 6 significant digits when it saves a model itself.
"""

from __future__ import annotations

import io
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree

from ..exceptions import ConversionError
from ..files import write_text_atomic
from ..robot.model import RobotModel
from ..robot.urdf_fictitious import axis_alignment

OPENSIM_VERSION = "40600"
"""``Version`` attribute of the ``OpenSimDocument`` (the 4.x file format)."""

MESH_FORMATS = (".stl", ".obj", ".vtp")
"""Mesh file suffixes OpenSim reads."""

GROUND = "ground"

PLACEHOLDER_MASS = 1e-10
"""Mass [kg] given to a massless body that Simbody refuses (at the body origin, i.e. on
the joint axis: it changes joint loads by about 1e-9 N)."""

_SLIDER_FRAME = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
"""Ry(-pi/2): takes x onto z, so a SliderJoint (along x) slides along J's z."""


def body_fixed_xyz(rotation: np.ndarray) -> tuple[float, float, float]:
    """OpenSim's frame orientation of a rotation (3, 3): body-fixed X-Y-Z Euler angles
    [rad], ``R = Rx(a) Ry(b) Rz(c)``; at gimbal lock (b = +/-pi/2) c is 0."""
    R = np.asarray(rotation, dtype=float)
    b = math.atan2(R[0, 2], math.hypot(R[1, 2], R[2, 2]))
    if math.hypot(R[1, 2], R[2, 2]) > 1e-12:
        return math.atan2(-R[1, 2], R[2, 2]), b, math.atan2(-R[0, 1], R[0, 0])
    return math.atan2(R[2, 1], R[1, 1]), b, 0.0


def _vec(values: Sequence[float]) -> str:
    return " ".join(repr(float(v)) for v in values)


def _sub(parent: etree._Element, tag: str, text: str | None = None,
         **attrib: str) -> etree._Element:
    element = etree.SubElement(parent, tag, attrib=attrib)
    if text is not None:
        element.text = text
    return element


@dataclass(frozen=True)
class OsimExport:
    """What :func:`osim_document` wrote.

    Attributes:
        text: The ``.osim`` XML text.
        bodies: Body names, in file order.
        joints: ``(name, OpenSim joint type)`` in file order.
        coordinates: Coordinate names (the real joints), in file order.
        skipped_visuals: Visuals left out (``link: file`` of an unreadable mesh format).
    """

    text: str
    bodies: tuple[str, ...]
    joints: tuple[tuple[str, str], ...]
    coordinates: tuple[str, ...]
    skipped_visuals: tuple[str, ...] = ()


class _Writer:
    """Builds the ``<Model>`` element from a yourdfpy robot."""

    def __init__(self, robot: yourdfpy.Robot, source: str, package_dirs: Sequence[Path],
                 base_dir: Path | None):
        self.robot, self.source = robot, source
        self.package_dirs, self.base_dir = list(package_dirs), base_dir
        self.links = {link.name: link for link in robot.links}
        self.skipped: list[str] = []

    # -- geometry ---------------------------------------------------------------------
    def mesh_path(self, filename: str) -> Path | None:
        """An absolute path for a URDF mesh reference, or ``None`` if no file is found."""
        if filename.startswith("package://"):
            relative = filename[len("package://"):]
            candidates = [Path(d) / relative for d in self.package_dirs]
        elif filename.startswith("file://"):
            candidates = [Path(filename[len("file://"):])]
        else:
            path = Path(filename)
            candidates = [path if path.is_absolute() or self.base_dir is None
                          else self.base_dir / path]
        return next((c.resolve() for c in candidates if c.is_file()), None)

    def readable_mesh(self, link: yourdfpy.Link, visual) -> tuple[Path, np.ndarray,
                                                                  np.ndarray] | None:
        """The mesh file, scale (3,) and origin (4, 4) to draw a mesh visual with."""
        def usable(element) -> tuple[Path, np.ndarray, np.ndarray] | None:
            mesh = element.geometry.mesh
            path = self.mesh_path(mesh.filename)
            if path is None or path.suffix.lower() not in MESH_FORMATS:
                return None
            scale = np.ones(3) if mesh.scale is None else np.broadcast_to(
                np.asarray(mesh.scale, dtype=float), (3,))
            origin = np.eye(4) if element.origin is None else np.asarray(element.origin)
            return path, scale, origin

        found = usable(visual)
        if found is None:  # e.g. COLLADA visuals: the collision mesh is an STL
            found = next((m for c in link.collisions if c.geometry.mesh is not None
                          and (m := usable(c)) is not None), None)
        if found is None:
            self.skipped.append(f"{link.name}: {visual.geometry.mesh.filename}")
        return found

    def geometry(self, body: etree._Element, link: yourdfpy.Link) -> None:
        """Offset frames carrying the link's visuals (a ``<components>`` list)."""
        frames = []
        for k, visual in enumerate(link.visuals):
            g = visual.geometry
            origin = np.eye(4) if visual.origin is None else np.asarray(visual.origin)
            if g.mesh is not None:
                found = self.readable_mesh(link, visual)
                if found is None:
                    continue
                path, scale, origin = found
                element = etree.Element("Mesh", name="mesh")
                _sub(element, "scale_factors", _vec(scale))
                _sub(element, "mesh_file", str(path))
            elif g.box is not None:
                element = etree.Element("Brick", name="box")
                _sub(element, "half_lengths", _vec(np.asarray(g.box.size) / 2.0))
            elif g.sphere is not None:
                element = etree.Element("Sphere", name="sphere")
                _sub(element, "radius", repr(float(g.sphere.radius)))
            elif g.cylinder is not None:  # OpenSim's cylinder is along y, URDF's along z
                element = etree.Element("Cylinder", name="cylinder")
                _sub(element, "radius", repr(float(g.cylinder.radius)))
                _sub(element, "half_height", repr(float(g.cylinder.length) / 2.0))
                turn = np.eye(4)
                turn[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
                origin = origin @ turn
            else:
                continue
            if visual.material is not None and visual.material.color is not None:
                appearance = _sub(element, "Appearance")
                rgba = np.asarray(visual.material.color.rgba, dtype=float)
                _sub(appearance, "opacity", repr(float(rgba[3])))
                _sub(appearance, "color", _vec(rgba[:3]))
            element.insert(0, etree.Element("socket_frame"))
            element[0].text = ".."
            frame = etree.Element("PhysicalOffsetFrame", name=f"{link.name}_visual_{k}")
            _sub(frame, "socket_parent", "..")
            _sub(frame, "translation", _vec(origin[:3, 3]))
            _sub(frame, "orientation", _vec(body_fixed_xyz(origin[:3, :3])))
            _sub(frame, "attached_geometry").append(element)
            frames.append(frame)
        if frames:
            components = _sub(body, "components")
            for frame in frames:
                components.append(frame)

    # -- bodies and joints -------------------------------------------------------------
    def body(self, parent: etree._Element, link: yourdfpy.Link, placeholder: bool) -> None:
        body = _sub(parent, "Body", name=link.name)
        self.geometry(body, link)
        inertial = link.inertial
        mass, com, inertia = 0.0, np.zeros(3), np.zeros((3, 3))
        if inertial is not None:
            origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin)
            R = origin[:3, :3]
            mass = float(inertial.mass or 0.0)
            com = origin[:3, 3]
            inertia = R @ np.asarray(inertial.inertia, dtype=float) @ R.T
        if mass < 0.0:
            raise ConversionError(f"{self.source}: link {link.name}: negative mass {mass}")
        if placeholder:
            body.append(etree.Comment(f" massless in the model: {PLACEHOLDER_MASS:g} kg at "
                                      "the body origin, as Simbody needs mass after a joint "))
            mass = PLACEHOLDER_MASS
        _sub(body, "mass", repr(mass))
        _sub(body, "mass_center", _vec(com))
        _sub(body, "inertia", _vec([inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                    inertia[0, 1], inertia[0, 2], inertia[1, 2]]))

    @staticmethod
    def frame_path(link: str) -> str:
        return f"/{GROUND}" if link in ("world", GROUND) else f"/bodyset/{link}"

    def joint(self, parent: etree._Element, name: str, kind: str, parent_link: str,
              child_link: str, in_parent: np.ndarray, in_child: np.ndarray,
              coordinate: etree._Element | None = None) -> None:
        joint = _sub(parent, kind, name=name)
        _sub(joint, "socket_parent_frame", f"{parent_link}_offset")
        _sub(joint, "socket_child_frame", f"{child_link}_offset")
        if coordinate is not None:
            _sub(joint, "coordinates").append(coordinate)
        frames = _sub(joint, "frames")
        for link, pose in ((parent_link, in_parent), (child_link, in_child)):
            frame = _sub(frames, "PhysicalOffsetFrame", name=f"{link}_offset")
            _sub(frame, "socket_parent", self.frame_path(link))
            _sub(frame, "translation", _vec(pose[:3, 3]))
            _sub(frame, "orientation", _vec(body_fixed_xyz(pose[:3, :3])))


def _mass(link: yourdfpy.Link) -> float:
    return 0.0 if link.inertial is None else float(link.inertial.mass or 0.0)


def _placeholder_bodies(robot: yourdfpy.Robot) -> set[str]:
    """Massless links that Simbody would refuse: the child of a moving joint with no
    massive link welded directly to it (Simbody calls it a 'terminal massless body' when
    another massless body or nothing follows; measured: a massive body one weld away is
    enough, two welds away is not)."""
    links = {link.name: link for link in robot.links}
    welded: dict[str, list[str]] = {}
    for j in robot.joints:
        if j.type == "fixed":
            welded.setdefault(j.parent, []).append(j.child)
    return {j.child for j in robot.joints
            if j.type != "fixed" and _mass(links[j.child]) == 0.0
            and not any(_mass(links[c]) > 0.0 for c in welded.get(j.child, ()))}


def _coordinate(name: str, lower: float, upper: float) -> etree._Element:
    coordinate = etree.Element("Coordinate", name=name)
    _sub(coordinate, "default_value", "0")
    _sub(coordinate, "default_speed_value", "0")
    _sub(coordinate, "range", _vec([lower, upper]))
    _sub(coordinate, "clamped", "true")
    _sub(coordinate, "locked", "false")
    return coordinate


def _homogeneous(rotation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    return out


def osim_document(robot: RobotModel, *, source: str = "model",
                  actuators: bool = True, package_dirs: Sequence[str | os.PathLike] = (),
                  base_dir: str | os.PathLike | None = None) -> OsimExport:
    """The ``.osim`` text of a model without fictitious joints (see the module docstring).

    Args:
        robot: The *original* model of :func:`~fictload.robot.loading.load_models`.
        source: Name of the model's file, for messages and the ``credits``.
        actuators: Add a ``CoordinateActuator`` (optimal force 1) per coordinate.
        package_dirs: Folders that ``package://`` mesh paths resolve against.
        base_dir: Folder that relative mesh paths resolve against (the URDF's folder).

    Raises:
        ConversionError: A joint type OpenSim's PinJoint / SliderJoint / WeldJoint cannot
            express (floating, planar), a closed loop, a name OpenSim reserves.
    """
    if robot.fictitious:
        raise ConversionError(f"{source}: export the model without fictitious joints (the "
                              "original of load_models): JointReaction needs none")
    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(robot.urdf.encode()), build_scene_graph=False,
                                  load_meshes=False, filename_handler=lambda name: name)
    except Exception as exc:  # yourdfpy raises bare KeyError / ValueError
        raise ConversionError(f"{source}: cannot read the model's URDF ({exc})") from None
    writer = _Writer(urdf.robot, source, [Path(d) for d in package_dirs],
                     None if base_dir is None else Path(base_dir))
    children = [j.child for j in urdf.robot.joints]
    doubled = sorted({c for c in children if children.count(c) > 1})
    if doubled:
        raise ConversionError(f"{source}: link {doubled[0]} has several parent joints (a "
                              "closed loop); OpenSim's tree of joints cannot hold it")
    if GROUND in writer.links:
        raise ConversionError(f"{source}: a link is named '{GROUND}', which OpenSim reserves "
                              "for the world; rename it")
    roots = [name for name in writer.links if name not in children]
    effort = dict(zip(robot.names, robot.effort, strict=True))

    document = etree.Element("OpenSimDocument", Version=OPENSIM_VERSION)
    model = _sub(document, "Model", name=urdf.robot.name or "model")
    _sub(model, "credits", f"Written by fictload export-osim from {source}")
    _sub(model, "length_units", "meters")
    _sub(model, "force_units", "N")
    _sub(model, "gravity", _vec(np.asarray(robot.model.gravity.linear)))
    _sub(model, "Ground", name=GROUND)
    bodyset = _sub(_sub(model, "BodySet", name="bodyset"), "objects")
    jointset = _sub(_sub(model, "JointSet", name="jointset"), "objects")
    bodies = [n for n in writer.links if n != "world"]
    placeholders = _placeholder_bodies(urdf.robot)
    for name in bodies:
        writer.body(bodyset, writer.links[name], name in placeholders)
    joints: list[tuple[str, str]] = []
    for root in roots:
        if root != "world":
            joints.append((f"{root}_to_ground", "WeldJoint"))
            writer.joint(jointset, f"{root}_to_ground", "WeldJoint", "world", root,
                         np.eye(4), np.eye(4))
    coordinates: list[str] = []
    for j in urdf.robot.joints:
        origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)
        if j.type == "fixed":
            kind, in_parent, in_child, coordinate = "WeldJoint", origin, np.eye(4), None
        elif j.type in ("revolute", "prismatic"):  # fictload's models have no others
            axis = np.array([0.0, 0.0, 1.0]) if j.axis is None else np.asarray(j.axis, float)
            align = axis_alignment(axis)
            if j.type == "prismatic":
                kind, align = "SliderJoint", align @ _SLIDER_FRAME
            else:
                kind = "PinJoint"
            in_parent, in_child = origin @ _homogeneous(align), _homogeneous(align)
            coordinate = _coordinate(j.name, float(j.limit.lower), float(j.limit.upper))
            coordinates.append(j.name)
        else:
            raise ConversionError(f"{source}: joint {j.name} is {j.type}; OpenSim export "
                                  "handles revolute, prismatic and fixed joints")
        joints.append((j.name, kind))
        writer.joint(jointset, j.name, kind, j.parent, j.child, in_parent, in_child,
                     coordinate)
    if actuators and coordinates:
        forces = _sub(_sub(model, "ForceSet", name="forceset"), "objects")
        for name in coordinates:
            actuator = _sub(forces, "CoordinateActuator", name=f"{name}_actuator")
            _sub(actuator, "coordinate", name)
            _sub(actuator, "optimal_force", "1")
            limit = float(effort.get(name, math.inf))
            if math.isfinite(limit) and limit > 0:
                _sub(actuator, "min_control", repr(-limit))
                _sub(actuator, "max_control", repr(limit))
            else:
                _sub(actuator, "min_control", "-Inf")
                _sub(actuator, "max_control", "Inf")
    if writer.skipped:
        warnings.warn(f"{source}: {len(writer.skipped)} visual(s) left out, their mesh "
                      f"format is not one OpenSim reads ({', '.join(MESH_FORMATS)}) and the "
                      f"link has no such collision mesh: {writer.skipped[0]}", stacklevel=2)
    text = etree.tostring(document, pretty_print=True, xml_declaration=True,
                          encoding="UTF-8").decode()
    return OsimExport(text, tuple(bodies), tuple(joints), tuple(coordinates),
                      tuple(writer.skipped))


def write_osim(robot: RobotModel, path: str | os.PathLike, **options) -> OsimExport:
    """Write :func:`osim_document` to ``path`` atomically; returns what was written.

    Raises:
        ConversionError: See :func:`osim_document`.
        FileError: ``path`` cannot be written.
    """
    export = osim_document(robot, **options)
    write_text_atomic(Path(path), export.text)
    return export
