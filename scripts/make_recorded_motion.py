"""Regenerate the bundled recorded-looking motions in ``fictload/motions/``.

The 3R arm: plans the paper's 3R pull with 1 N (fictload/tasks/planar3r_pull_1N_fict.yaml),
samples the planned joint angles at 100 Hz and adds white Gaussian noise of 0.002 rad (about
0.1 deg, a good optical motion capture of joint angles), seeded. Writes the noisy motion, the
loads of the task, and the planned spline (the reference the tests compare against).

The UR5 of example-robot-data (the README's end-to-end job): a smooth 4 s motion about a
working posture (``fictload.sine_motion`` within +-0.8 rad of it) logged at 125 Hz, the rate
of a UR controller's real-time data exchange, with 1e-4 rad of white noise, and a 2 kg
payload held 5 cm beyond the tool flange.

Usage: .venv/bin/python scripts/make_recorded_motion.py
"""

import json
from pathlib import Path

import numpy as np

import fictload
from fictload.planning.recorded import noisy_recording, write_motion_csv

ROOT = Path(__file__).resolve().parent.parent
TASK = ROOT / "fictload" / "tasks" / "planar3r_pull_1N_fict.yaml"
OUT = ROOT / "fictload" / "motions"
RATE, NOISE, SEED = 100.0, 0.002, 0
UR5 = "example-robot-data:ur_description/urdf/ur5_robot.urdf"
UR5_POSTURE = np.array([0.0, -1.2, 1.6, -1.9, -1.57, 0.0])   # [rad]: elbow up, tool down
UR5_RANGE, UR5_DURATION, UR5_RATE, UR5_NOISE = 0.8, 4.0, 125.0, 1e-4   # [rad], [s], [Hz], [rad]
UR5_PAYLOAD = 2.0 * 9.81                                             # [N]: 2 kg


def ur5_motion() -> None:
    """The UR5's recorded-looking motion and its payload file."""
    original = fictload.load_models(UR5)[1]
    motion = fictload.sine_motion(UR5_POSTURE - UR5_RANGE, UR5_POSTURE + UR5_RANGE,
                                  UR5_DURATION, seed=SEED)
    times = np.arange(0.0, UR5_DURATION + 0.5 / UR5_RATE, 1.0 / UR5_RATE)
    q = noisy_recording(times, motion(times)[0], UR5_NOISE, SEED)
    write_motion_csv(OUT / "ur5_recorded.csv", times, q, original.names,
                     f"Recorded-looking motion of example-robot-data's UR5: a smooth motion "
                     f"within {UR5_RANGE} rad of a working posture,\nlogged at {UR5_RATE:g} Hz "
                     f"with white Gaussian noise of {UR5_NOISE} rad (seed {SEED}). "
                     "Made by scripts/make_recorded_motion.py.")
    (OUT / "ur5_payload.yaml").write_text(
        "# A 2 kg payload held 5 cm beyond the UR5's tool flange (tool0's z axis), its weight\n"
        "# world-fixed: for fictload loads --loads.\n"
        f"loads: [{{link: tool0, point: [0, 0, 0.05], force: [0, 0, {-UR5_PAYLOAD:.4g}], "
        "moment: [0, 0, 0], frame: world}]\n")
    print(f"wrote {OUT.relative_to(ROOT)}/ur5_{{recorded.csv,payload.yaml}}")


if __name__ == "__main__":
    result = fictload.plan(fictload.load_task(TASK), progress=None)
    print(f"planned {TASK.name}: {result.status}, cost {result.cost:.6g}")
    real = result.robot.real_indices
    joints = [result.robot.names[i] for i in real]
    times = np.arange(0.0, result.task.duration + 0.5 / RATE, 1.0 / RATE)
    q = noisy_recording(times, result.motion(times)[0][:, real], NOISE, SEED)
    OUT.mkdir(exist_ok=True)
    write_motion_csv(OUT / "planar3r_pull_1N_recorded.csv", times, q, joints,
                     f"Recorded-looking motion: {TASK.name} planned by fictload, sampled at "
                     f"{RATE:g} Hz,\nplus white Gaussian noise of {NOISE} rad (seed {SEED}). "
                     "Made by scripts/make_recorded_motion.py.")
    (OUT / "planar3r_pull_1N_loads.yaml").write_text(
        "# The external load of planar3r_pull_1N_fict.yaml: 1 N along -X on the tip.\n"
        "loads: [{link: j3_link, point: [0, 0, 0], force: [-1, 0, 0], moment: [0, 0, 0], "
        "frame: world}]\n")
    reference = {"task": TASK.name, "noise": NOISE, "rate_hz": RATE, "seed": SEED,
                 "joints": joints, "degree": result.task.degree,
                 "control_points": result.task.control_points,
                 "duration": result.task.duration,
                 "values": result.control_points[:, real].tolist()}
    (OUT / "planar3r_pull_1N_plan.json").write_text(json.dumps(reference, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}/planar3r_pull_1N_{{recorded.csv,loads.yaml,plan.json}}")
    ur5_motion()
