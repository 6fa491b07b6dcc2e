"""Plans do not depend on the number of BLAS/OpenMP threads (before the thread pools were
pinned: the human energy task was optimal in 118 SQP iterations with one thread and hit
its 200-iteration cap with two; on the 3R task the control points differed in the last
bits)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import fictload

PROGRAM = """
import json, sys
from fictload import load_task, plan
r = plan(load_task(sys.argv[1]), solver="sqp", check_first=False)
print(json.dumps([r.status, r.iterations, r.cost.hex(), [v.hex() for v in r.solution.x]]))
"""


def test_plan_is_bitwise_the_same_with_one_and_two_blas_threads():
    task = Path(fictload.__file__).parent / "tasks" / "planar3r_pull_1N.yaml"
    runs = []
    for threads in (1, 2):
        env = {**os.environ, **{name: str(threads) for name in (
            "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}}
        runs.append(subprocess.Popen([sys.executable, "-c", PROGRAM, str(task)], env=env,
                                     stdout=subprocess.PIPE, text=True))
    one, two = (json.loads(run.communicate()[0].strip().splitlines()[-1]) for run in runs)
    assert one[0] == "optimal"
    # Status, iterations, cost and every control point, to the last bit.
    assert one == two
