"""Extend the paper's 3R arm with fictitious joints at joint 3, write both URDFs, load them.

Run: python examples/extend_to_urdf.py
"""

import tempfile
from pathlib import Path

import pinocchio as pin

import fictload
from fictload.robot.report import format_dh_table

table = fictload.load_table(fictload.model_path("planar3r"))
extended = fictload.extend(table, [fictload.FictitiousRequest("j3", ("fx", "fy"), "child")])
print(format_dh_table(extended))  # like the paper's Table 2

with tempfile.TemporaryDirectory() as folder:
    for name, dh in [("planar3r", table), ("planar3r_fict_j3", extended)]:
        path = fictload.write_urdf(dh, Path(folder) / f"{name}.urdf")
        model = pin.buildModelFromUrdf(str(path))
        print(f"{path.name}: Pinocchio loads it, nq = {model.nq}")
