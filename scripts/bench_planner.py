"""Planner benchmark: our SQP (ProxSuite QPs) vs scipy's SLSQP on the same transcription.

Cases, timed side by side in one run (solvers interleaved, median of the repeats):

* the paper's 3R pull with 1 N and with 10000 N (joint-1 limit 8700 N m, the nearest
  feasible variant), 41 samples, with and without the paper's fictitious joints;
* planar N-link chains (N = 3 ... 30, the same 3 m / 30 kg shared evenly, 1 N pull) to
  show how solve time grows with the number of joints.

Wall time is the solver's own (initial guess excluded; identical for both solvers).

Run: ``.venv/bin/python scripts/bench_planner.py [--repeats 3] [--chains 3,5,10,20,30]``
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from fictload import FictloadError, load_task, plan, planar_chain, save_table

TASKS = Path(__file__).resolve().parent.parent / "fictload" / "tasks"
PAPER = [("3R 1 N", "planar3r_pull_1N.yaml"), ("3R 1 N + fict", "planar3r_pull_1N_fict.yaml"),
         ("3R 10 kN (j1 8700)", "planar3r_pull_10kN_j1_8700.yaml"),
         ("3R 10 kN (j1 8700) + fict", "planar3r_pull_10kN_j1_8700_fict.yaml")]
SOLVERS = ("sqp", "slsqp")


def measure(task, repeats: int) -> dict[str, dict]:
    out = {s: {"times": []} for s in SOLVERS}
    for _ in range(repeats):
        for solver in SOLVERS:
            result = plan(task, solver=solver, check_first=False)
            entry = out[solver]
            entry["times"].append(result.wall_time)
            entry.update(status=result.status, cost=result.cost, iterations=result.iterations)
    for entry in out.values():
        entry["time"] = statistics.median(entry["times"])
    return out


def row(name: str, m: dict) -> str:
    sqp, slsqp = m["sqp"], m["slsqp"]
    gap = 100 * (sqp["cost"] - slsqp["cost"]) / slsqp["cost"]
    return (f"| {name} | {sqp['status']} | {sqp['iterations']} | {sqp['time']:.3f} | "
            f"{1e3 * sqp['time'] / max(sqp['iterations'], 1):.1f} | {slsqp['status']} | "
            f"{slsqp['iterations']} | {slsqp['time']:.3f} | {slsqp['time'] / sqp['time']:.2f} | "
            f"{gap:+.4f} % |")


HEADER = ("| case | SQP status | SQP it. | SQP time [s] | SQP ms/it. | SLSQP status | "
          "SLSQP it. | SLSQP time [s] | SLSQP / SQP time | SQP cost vs SLSQP |\n"
          "|---|---|---|---|---|---|---|---|---|---|")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--chains", default="3,5,10,20,30")
    args = parser.parse_args()
    print(HEADER)
    for name, file in PAPER:
        print(row(name, measure(load_task(TASKS / file), args.repeats)), flush=True)
    base = load_task(TASKS / "planar3r_pull_1N.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        for links in (int(n) for n in args.chains.split(",")):
            path = Path(tmp) / f"planar{links}r.yaml"
            save_table(planar_chain(links), path)
            task = base.with_changes(model=path, end_effector=f"j{links}_link",
                                     torque_limits=None)
            try:
                print(row(f"planar {links}R (n = {13 * links})", measure(task, 1)), flush=True)
            except FictloadError as exc:
                print(f"| planar {links}R (n = {13 * links}) | error: {exc} |", flush=True)


if __name__ == "__main__":
    main()
