"""The URDF files generated from the bundled models (the planar 3R's numbers themselves:
test_dh.py::test_bundled_planar3r_loads_with_the_papers_numbers)."""


from helpers import ROOT

from fictload.models.bundled import BUNDLED_URDFS, bundled_urdf_texts

URDF_DIR = ROOT / "urdf"


def test_urdf_files_match_converter():
    for name, text in bundled_urdf_texts().items():
        path = URDF_DIR / name
        assert path.exists(), f"urdf/{name} missing: run scripts/make_urdfs.py"
        assert path.read_text() == text, f"urdf/{name} drifted: run scripts/make_urdfs.py"
    assert sorted(p.name for p in URDF_DIR.glob("*.urdf")) == sorted(BUNDLED_URDFS)
