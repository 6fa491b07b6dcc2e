"""Constraint loads at joint 3 of the 3R arm holding a 10 kN pull, split by source.

Run: python examples/constraint_loads.py
"""

import numpy as np

import fictload

table = fictload.load_table(fictload.model_path("planar3r"))
robot = fictload.model_from_table(table, [fictload.FictitiousRequest("j3", ("fx", "fy"))])
print(robot.names, robot.fictitious_indices)  # j3_fict_fx, j3_fict_fy at indices 3, 4

pull = [fictload.ExternalLoad("j3_link", force=(-10000.0, 0.0, 0.0))]  # world-fixed, at the tip
q = fictload.embed(robot, np.array([[np.pi / 3, -np.pi / 3, 0.0]]))  # links 2 and 3 horizontal
zero = np.zeros_like(q)
loads = fictload.ConstraintLoadSolver(robot, pull).solve(q, zero, zero)["j3"]
print("components:", loads.components)
print("values [N]:", loads.values[0].round(3))  # fx, fy in J (child side of joint 3)

# The full 6-D wrench in J is [fx fy fz mx my mz]; its parts by source sum to it.
for source, wrench in loads.by_source.items():
    print(f"{source:9s}", wrench[0].round(3))
assert np.allclose(sum(loads.by_source.values()), loads.wrench)
