"""Plan the paper's 1 N pull of the 3R arm with fictitious joints at joint 3.

Run: python examples/plan_pull.py
"""

from pathlib import Path

import numpy as np

import fictload

task = Path(fictload.__file__).parent / "tasks" / "planar3r_pull_1N_fict.yaml"
result = fictload.plan(task)
print(result.status, f"cost {result.cost:.6g} N^2 m^2 s", f"{result.iterations} iterations")

times = np.linspace(0.0, result.task.duration, 21)
loads = result.constraint_loads(times)["j3"]
peak = np.abs(loads.values).max(axis=0)
peaks = {c: round(float(p), 2) for c, p in zip(loads.components, peak, strict=True)}
print("peak constraint loads at j3 [N]:", peaks)
raise SystemExit(0 if result.status == "optimal" else 1)
