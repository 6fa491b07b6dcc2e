"""Regenerate the URDF files of the bundled models in ``urdf/`` (run after changing them).

Usage: .venv/bin/python scripts/make_urdfs.py
"""

from pathlib import Path

from fictload.models.bundled import bundled_urdf_texts

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"

if __name__ == "__main__":
    URDF_DIR.mkdir(exist_ok=True)
    for name, text in bundled_urdf_texts().items():
        (URDF_DIR / name).write_text(text)
        print(f"wrote urdf/{name}")
