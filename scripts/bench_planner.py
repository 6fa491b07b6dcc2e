"""Planner benchmark: our SQP, SLSQP and IPOPT side by side on the same transcription,
and IPOPT on the same problem written natively in CasADi (the strongest peer).

Writes benchmarks/planner.json and benchmarks/planner.md (see fictload.benchmarks.planner
and fictload.benchmarks.casadi_native).
Needs the bench extra (CasADi with IPOPT): ``pip install -e .[bench]``.

Run: ``.venv/bin/python scripts/bench_planner.py [--repeats 3] [--tasks "3R 1 N"]``
"""

from fictload.benchmarks.planner import main

if __name__ == "__main__":
    main()
