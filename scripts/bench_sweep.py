"""Sweep scaling benchmark: two 8-case sweeps (a 6-DOF arm's load sweep, the target's;
short 3R cases) with 1 and 2 local workers and on a 2-worker Dask scheduler (see
fictload.benchmarks.sweep).

Writes benchmarks/sweep.json and benchmarks/sweep.md.

Run: ``.venv/bin/python scripts/bench_sweep.py`` (2 rounds within a 230 s budget,
about 3.5 minutes on 2 quiet cores) on a machine as quiet as you can get (the record
states the load average).
"""

from fictload.benchmarks.sweep import main

if __name__ == "__main__":
    main()
