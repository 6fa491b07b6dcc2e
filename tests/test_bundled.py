"""The bundled model and the URDF files generated from it."""


import numpy as np
from helpers import ROOT

from fictload.models.bundled import BUNDLED_URDFS, bundled_table, bundled_urdf_texts

URDF_DIR = ROOT / "urdf"


def test_urdf_files_match_converter():
    for name, text in bundled_urdf_texts().items():
        path = URDF_DIR / name
        assert path.exists(), f"urdf/{name} missing: run scripts/make_urdfs.py"
        assert path.read_text() == text, f"urdf/{name} drifted: run scripts/make_urdfs.py"
    assert sorted(p.name for p in URDF_DIR.glob("*.urdf")) == sorted(BUNDLED_URDFS)


def test_planar3r_matches_paper():
    table = bundled_table("planar3r")
    assert table.convention == "standard"
    assert np.allclose(table.gravity, [0, -9.81, 0])
    assert [j.effort for j in table.joints] == [8500, 4300, 1500]
    for joint in table.joints:
        assert joint.type == "revolute"
        assert (joint.a, joint.alpha, joint.d, joint.theta) == (1.0, 0.0, 0.0, 0.0)
        assert joint.mass == 10.0
        assert np.allclose(joint.com, [-0.5, 0, 0])
        # thin rod of 1 m along x: m L^2 / 12 about y and z through the centre of mass
        assert np.allclose(np.diag(joint.inertia), [0, 10 / 12, 10 / 12])
        assert joint.lower == -np.pi and joint.upper == np.pi
    # the paper's start point (2.6, 0.866) lies inside the 3 m workspace
    assert np.linalg.norm([2.6, 0.866]) < 3.0
