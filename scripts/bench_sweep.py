"""Sweep scaling benchmark: one 8-case sweep with 1 and 2 local workers and on a 2-worker
Dask scheduler (see fictload.benchmarks.sweep).

Writes benchmarks/sweep.json and benchmarks/sweep.md.

Run: ``.venv/bin/python scripts/bench_sweep.py [--repeats 2]`` on a machine as quiet as
you can get (the record states the load average).
"""

from fictload.benchmarks.sweep import main

if __name__ == "__main__":
    main()
