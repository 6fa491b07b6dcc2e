"""Write the bundled human model ``fictload/models/human21.yaml`` (1.75 m, 75 kg).

Usage: .venv/bin/python scripts/make_human.py
"""

from pathlib import Path

from fictload import human_table, save_table

OUT = Path(__file__).resolve().parent.parent / "fictload" / "models" / "human21.yaml"

if __name__ == "__main__":
    save_table(human_table(height=1.75, mass=75.0), OUT)
    print(f"wrote {OUT}")
