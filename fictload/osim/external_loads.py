"""fictload's external loads as an OpenSim ``ExternalLoads`` file and its ``.mot`` data.

Each :class:`~fictload.mechanics.loads.ExternalLoad` becomes an ``ExternalForce`` named
``load_<k>`` applied to the body of its link (the exported model's bodies are the URDF
links, :mod:`fictload.osim.model`): the force and the couple are expressed in ``ground``
for ``expressed_in: world`` loads and in the link's body for ``local`` ones; the point is
expressed in the link's body. The data file has the columns ``load_<k>_force_vx|y|z``
[N], ``load_<k>_point_px|y|z`` [m] and ``load_<k>_torque_x|y|z`` [N m], and two rows
(the loads are constant) at the start and the end of ``times``.

OpenSim applies an ExternalForce as a force at the point plus the couple, which is
fictload's convention (a load acts ON the manipulator), so no sign changes.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from lxml import etree

from ..exceptions import ConversionError
from ..files import write_text_atomic
from ..mechanics.loads import ExternalLoad
from ..planning.storage import storage_text
from .model import GROUND, OPENSIM_VERSION


def _frame_link(load: ExternalLoad, links: Sequence[str], source: str) -> str:
    if load.frame not in links:
        raise ConversionError(f"{source}: load on '{load.frame}', which is no link of the "
                              f"exported model (links: {', '.join(links)})")
    return load.frame


def external_loads_files(loads: Sequence[ExternalLoad], links: Sequence[str],
                         data_file: str, times: tuple[float, float] = (0.0, 1.0),
                         source: str = "loads") -> tuple[str, str]:
    """The ``ExternalLoads`` XML and its Storage data text.

    Args:
        loads: The external loads.
        links: Body names of the exported model (a load's link must be one).
        data_file: File name of the data, as the XML refers to it (relative to the XML).
        times: First and last time of the data rows [s].
        source: Name for messages.

    Returns:
        ``(xml_text, mot_text)``.

    Raises:
        ConversionError: No loads, or a load on a frame that is no body of the model.
    """
    if not loads:
        raise ConversionError(f"{source}: no external loads to export")
    document = etree.Element("OpenSimDocument", Version=OPENSIM_VERSION)
    external = etree.SubElement(document, "ExternalLoads", name="external_loads")
    objects = etree.SubElement(external, "objects")
    columns: dict[str, np.ndarray] = {"time": np.array(times, dtype=float)}
    for k, load in enumerate(loads):
        link = _frame_link(load, links, source)
        name = f"load_{k}"
        force = etree.SubElement(objects, "ExternalForce", name=name)
        for tag, text in (("applied_to_body", link),
                          ("force_expressed_in_body",
                           GROUND if load.expressed_in == "world" else link),
                          ("point_expressed_in_body", link),
                          ("force_identifier", f"{name}_force_v"),
                          ("point_identifier", f"{name}_point_p"),
                          ("torque_identifier", f"{name}_torque_"),
                          ("data_source_name", "external_loads")):
            etree.SubElement(force, tag).text = text
        for prefix, values in ((f"{name}_force_v", load.force), (f"{name}_point_p", load.point),
                               (f"{name}_torque_", load.moment)):
            for axis, value in zip("xyz", values, strict=True):
                columns[f"{prefix}{axis}"] = np.full(2, float(value))
    etree.SubElement(external, "groups")
    etree.SubElement(external, "datafile").text = data_file
    xml = etree.tostring(document, pretty_print=True, xml_declaration=True,
                         encoding="UTF-8").decode()
    return xml, storage_text(columns, "external_loads")


def write_external_loads(loads: Sequence[ExternalLoad], links: Sequence[str],
                         path: str | os.PathLike, times: tuple[float, float] = (0.0, 1.0),
                         source: str = "loads") -> tuple[Path, Path]:
    """Write ``path`` (the ExternalLoads XML) and its data ``<stem>.mot`` next to it.

    Returns:
        ``(xml_path, mot_path)``.
    """
    path = Path(path)
    mot = path.with_suffix(".mot")
    xml, data = external_loads_files(loads, links, mot.name, times, source)
    write_text_atomic(mot, data)
    write_text_atomic(path, xml)
    return path, mot
