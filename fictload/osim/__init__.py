"""A bridge to OpenSim: fictload models as ``.osim`` files, loads as ExternalLoads.

Plain XML writing; the ``opensim`` package is not needed to export (it is the oracle of
the test suite, ``pip install fictload[opensim]``). Motion files in OpenSim's Storage
format are read and written by :mod:`fictload.planning.storage`.
"""

from .model import OsimExport, body_fixed_xyz, osim_document, write_osim

__all__ = ["OsimExport", "body_fixed_xyz", "osim_document", "write_osim"]
