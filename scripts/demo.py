"""The main job: the paper's 3R manipulator with its fictitious joints, end to end.

Usage: ./scripts/demo [OUTDIR]   (default: out/demo)
"""

import sys
from pathlib import Path

import pinocchio as pin

from fictload.bundled import PAPER_3R_FICTITIOUS, bundled_table
from fictload.fictitious import extend
from fictload.loads import ExternalLoad
from fictload.model import model_from_table
from fictload.report import format_dh_table, format_limits, format_mapping
from fictload.urdf import write_urdf
from fictload.verify import Verifier, sine_motion


def main(outdir: Path) -> int:
    outdir.mkdir(parents=True, exist_ok=True)
    table = bundled_table("planar3r")
    print("== The paper's 3R planar manipulator (Table 1) ==")
    print(format_dh_table(table), format_limits(table), sep="\n\n")

    extended = extend(table, PAPER_3R_FICTITIOUS)
    print("\n== Extended with two prismatic fictitious joints between links 2 and 3 "
          "(the paper's Table 2, reported in link 3's frame) ==")
    print(format_dh_table(extended), format_mapping(extended), sep="\n\n")

    print("\n== DH -> URDF -> Pinocchio ==")
    for name, tab in (("planar3r.urdf", table), ("planar3r_fict_j3.urdf", extended)):
        path = write_urdf(tab, outdir / name)
        model = pin.buildModelFromUrdf(str(path))
        print(f"{path}: Pinocchio loads it, nq = {model.nq}, joints "
              f"{', '.join(model.names[1:])}")

    original = model_from_table(table)
    fict = model_from_table(table, PAPER_3R_FICTITIOUS)
    pull = [ExternalLoad("j3_link", force=(-10000.0, 0.0, 0.0))]
    print("\n== Checks on a smooth test motion (2 s) with a 10000 N pull at the tip ==")
    checks = Verifier(original, fict, pull).run(
        sine_motion(original.lower, original.upper, 2.0), 2.0)
    for check in checks:
        print(check.line())
    failed = [c.name for c in checks if not c.passed]
    print("\nall checks passed" if not failed else f"\nFAILED: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/demo")))
