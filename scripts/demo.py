"""The main job: the paper's 3R manipulator, from DH table to optimal motion and loads.

Usage: ./scripts/demo [OUTDIR] [--human]   (default: out/demo)

``--human`` also plans the lever pull of the paper's human example (several minutes).
"""

import sys
from pathlib import Path

import pinocchio as pin

from fictload import ExternalLoad, Verifier, extend, model_from_table, sine_motion, write_urdf
from fictload.models.bundled import PAPER_3R_FICTITIOUS, bundled_table
from fictload.paper import reproduce_3r, reproduce_human, summary_table
from fictload.robot.report import format_dh_table, format_mapping


def say(line: str) -> None:
    print(line, flush=True)


def main(outdir: Path, human: bool = False) -> int:
    outdir.mkdir(parents=True, exist_ok=True)
    table = bundled_table("planar3r")
    extended = extend(table, PAPER_3R_FICTITIOUS)
    say("== The paper's 3R manipulator (Table 1) and its fictitious joints (Table 2) ==")
    say(format_dh_table(extended))
    say(format_mapping(extended))
    for name, tab in (("planar3r.urdf", table), ("planar3r_fict_j3.urdf", extended)):
        path = write_urdf(tab, outdir / name)
        model = pin.buildModelFromUrdf(str(path))
        say(f"{path}: Pinocchio loads it, nq = {model.nq}")
    original, fict = model_from_table(table), model_from_table(table, PAPER_3R_FICTITIOUS)
    pull = [ExternalLoad("j3_link", force=(-10000.0, 0.0, 0.0))]
    say("\n== Oracle checks on a smooth test motion with a 10000 N pull ==")
    checks = Verifier(original, fict, pull).run(
        sine_motion(original.lower, original.upper, 2.0), 2.0)
    for check in checks:
        say(check.line())

    say("\n== Optimal motions of the paper's section 6 (files and figures in "
        f"{outdir}/<task>/) ==")
    rep = reproduce_3r(outdir, progress=say)
    say("\n" + summary_table(rep))
    for name, (dq, dtau, ratio) in rep.invariance.items():
        say(f"{name}: with vs without fictitious joints max |dq| = {dq:.2e} rad, "
            f"max |dtau| = {dtau:.2e} N m, solve-time ratio {ratio:.2f}")
    lo, hi = rep.link3_force
    say(f"constraint force along link 3 at joint 3 (10 kN, j1 8700 N m), t in [0.25, 1.75] s: "
        f"{lo:.0f} .. {hi:.0f} N")
    say(f"largest pull under the stated limits with an optimal plan: {rep.largest_pull:.0f} N "
        f"(holding still, the static bisection's largest: {rep.static_pull:.0f} N)")
    stated = next(c for c in rep.cases if c.name == "pull 10 kN as stated")
    say(f"10 kN as stated: {stated.result.message}")
    if human:
        say("\n== The lever pull of the paper's human example (Tables 3-4, Fig. 16) ==")
        people = reproduce_human(outdir, progress=say)
        for case in people.cases:
            r = case.result
            say(f"{case.name}: {r.status}, cost {r.cost:.6g}, {r.iterations} iterations, "
                f"{r.wall_time:.1f} s; files in {case.outdir}")
        for table in people.tables.values():
            say(table)
    failed = [c.name for c in checks if not c.passed] + [
        f"{case.name}: {c.name}" for case in rep.cases for c in case.checks if not c.passed]
    say("\nall checks passed" if not failed else f"\nFAILED: {'; '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--human"]
    sys.exit(main(Path(args[0]) if args else Path("out/demo"), "--human" in sys.argv[1:]))
