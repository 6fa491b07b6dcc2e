"""Fictitious joints on a URDF robot (example-robot-data's UR5): elbow constraint loads.

Run: python examples/urdf_robot.py
"""

import numpy as np

import fictload

request = fictload.FictitiousRequest("elbow_joint", ("fx", "fy", "fz", "mx", "my"))
extended, original = fictload.load_models("example-robot-data:ur_description/urdf/ur5_robot.urdf",
                                          [request])
print(f"{len(original.names)} real joints, {len(extended.fictitious)} fictitious")

payload = [fictload.ExternalLoad("wrist_3_link", force=(0.0, 0.0, -50.0))]  # 5 kg in the hand
q = fictload.embed(extended, np.array([[0.0, -1.2, 1.0, -0.5, 0.3, 0.0]]))
zero = np.zeros_like(q)
loads = fictload.ConstraintLoadSolver(extended, payload).solve(q, zero, zero)["elbow_joint"]
oracle = fictload.ConstraintLoadSolver(original, payload).solve(q[:, extended.real_indices],
                                                                 zero[:, :6], zero[:, :6])
print("fictitious joints [N, N m]:", loads.values[0].round(4))
print("data.f oracle      [N, N m]:", oracle["elbow_joint"].wrench[0, :5].round(4))
assert np.allclose(loads.values, oracle["elbow_joint"].wrench[:, :5], rtol=1e-9, atol=1e-9)
