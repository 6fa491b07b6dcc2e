"""Dynamics benchmark: time per sample of torques and exact derivatives.

Writes benchmarks/dynamics.json and benchmarks/dynamics.md (see fictload.benchmarks.dynamics).

Run: ``.venv/bin/python scripts/bench_dynamics.py [--repeats 30]``
"""

from fictload.benchmarks.dynamics import main

if __name__ == "__main__":
    main()
