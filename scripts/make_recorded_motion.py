"""Regenerate the bundled recorded-looking motion in ``fictload/motions/``.

Plans the paper's 3R pull with 1 N (fictload/tasks/planar3r_pull_1N_fict.yaml), samples the
planned joint angles at 100 Hz and adds white Gaussian noise of 0.002 rad (about 0.1 deg, a
good optical motion capture of joint angles), seeded. Writes the noisy motion, the loads of
the task, and the planned spline (the reference the tests compare against).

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
