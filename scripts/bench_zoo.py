"""The zoo: a generated set of planning tasks solved by SQP, SLSQP and IPOPT.

Writes benchmarks/zoo.json and benchmarks/zoo.md (see fictload.benchmarks.zoo_run and
docs/benchmarks-zoo.md). Needs CasADi for IPOPT (the test or bench extra).

Run: ``.venv/bin/python scripts/bench_zoo.py [--solvers sqp,slsqp] [--only 0-5] [-o DIR]``
"""

from fictload.benchmarks.zoo_run import main

if __name__ == "__main__":
    main()
