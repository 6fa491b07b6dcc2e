"""A bridge to OpenSim: fictload models as ``.osim`` files, loads as ExternalLoads.

Plain XML writing; the ``opensim`` package is not needed to export (it is the oracle of
the test suite, ``pip install fictload[opensim]``). Motion files in OpenSim's Storage
format are read and written by :mod:`fictload.planning.storage`. See docs/opensim.md.
"""

from .export import ExportedFiles, export_osim
from .external_loads import external_loads_files, write_external_loads
from .model import OsimExport, body_fixed_xyz, osim_document, write_osim

__all__ = ["ExportedFiles", "OsimExport", "body_fixed_xyz", "export_osim",
           "external_loads_files", "osim_document", "write_external_loads", "write_osim"]
