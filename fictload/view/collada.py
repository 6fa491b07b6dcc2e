"""Collada (``.dae``) meshes made safe for meshcat's viewer: one material per geometry.

meshcat's viewer loads a Collada file with three.js's ``ColladaLoader`` and merges every mesh
of the file into one geometry, one material slot per mesh. A Collada geometry whose
triangles use several materials (UR5's shoulder, upper arm and wrist bodies: two triangle
sets, two materials) becomes a mesh with a *list* of materials, and the merge puts that list
into a single slot, which three.js cannot draw: those bodies vanish and their end caps float
(measured on example-robot-data's UR5). :func:`split_materials` rewrites the file so that
every geometry has one primitive set -- one geometry per material, each instanced where the
original was, with the same material binding -- and the merge keeps every part. Vertex data
are copied, not changed; a file without multi-material geometries is returned as it is.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET

COLLADA_NS = "http://www.collada.org/2005/11/COLLADASchema"
PRIMITIVES = ("triangles", "polylist", "polygons", "lines", "linestrips", "trifans",
              "tristrips")
"""Collada's primitive-set elements (each names one material)."""


def _tag(name: str) -> str:
    return f"{{{COLLADA_NS}}}{name}"


def _primitives(mesh: ET.Element) -> list[ET.Element]:
    return [child for child in mesh if child.tag in {_tag(p) for p in PRIMITIVES}]


def _one_primitive(geometry: ET.Element, keep: int, suffix: str) -> ET.Element:
    """A copy of ``geometry`` with only its ``keep``-th primitive set; every id inside gets
    ``suffix`` (and the references to them follow), so no id repeats in the file."""
    out = copy.deepcopy(geometry)
    mesh = out.find(_tag("mesh"))
    for k, primitive in enumerate(_primitives(mesh)):
        if k != keep:
            mesh.remove(primitive)
    renamed = {}
    for element in out.iter():
        if element.get("id"):
            renamed[element.get("id")] = element.get("id") + suffix
            element.set("id", renamed[element.get("id")])
    for element in out.iter():
        reference = element.get("source")
        if reference and reference.startswith("#") and reference[1:] in renamed:
            element.set("source", "#" + renamed[reference[1:]])
    if out.get("name"):
        out.set("name", out.get("name") + suffix)
    return out


def split_materials(text: str) -> str:
    """The Collada document ``text`` with one primitive set (one material) per geometry.

    Args:
        text: A Collada 1.4/1.5 document.

    Returns:
        The rewritten document, or ``text`` itself when no geometry has several primitive
        sets (or the text is not a Collada document the rewrite understands).
    """
    ET.register_namespace("", COLLADA_NS)
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return text  # meshcat's loader will report it; nothing to repair here
    library = root.find(_tag("library_geometries"))
    if library is None:
        return text
    # A skin or morph names its geometry: those stay whole (URDF meshes have none).
    skinned = {element.get("source", "")[1:] for tag in ("skin", "morph")
               for element in root.iter(_tag(tag))}
    parts: dict[str, list[str]] = {}
    for index, geometry in reversed(list(enumerate(library))):
        mesh = geometry.find(_tag("mesh"))
        if (geometry.tag != _tag("geometry") or mesh is None or not geometry.get("id")
                or geometry.get("id") in skinned):
            continue
        count = len(_primitives(mesh))
        if count < 2:
            continue
        copies = [_one_primitive(geometry, k, f"__m{k}") for k in range(count)]
        library.remove(geometry)
        for offset, part in enumerate(copies):
            library.insert(index + offset, part)
        parts[geometry.get("id")] = [part.get("id") for part in copies]
    if not parts:
        return text
    for node in root.iter(_tag("node")):
        for position, child in reversed(list(enumerate(node))):
            url = child.get("url", "")
            if child.tag != _tag("instance_geometry") or url[1:] not in parts:
                continue
            node.remove(child)
            for offset, part in enumerate(parts[url[1:]]):
                instance = copy.deepcopy(child)
                instance.set("url", "#" + part)
                node.insert(position + offset, instance)
    return ET.tostring(root, encoding="unicode", xml_declaration=True)
