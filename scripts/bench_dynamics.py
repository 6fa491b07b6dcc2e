"""Benchmark of fictload.dynamics: time per sample of torques and exact derivatives.

Cases, all on one batch of 41 samples, timed round-robin in one run (so that machine load
affects them alike) and reported as the median over repeats:

* ``3R``: planar 3R chain about z, links 1 m long, 10 kg thin rods, gravity -y.
* ``3R+2 fict``: the same with two zero-mass prismatic joints (x, y: the in-plane
  constraint force at joint 3) inserted before joint 3, built directly with Pinocchio.
* ``25-DOF``: a random revolute/prismatic chain.

Each case carries one tip load, world-fixed or local-fixed, to show the cost of the
derivative correction for world-fixed loads. ``pin loop`` is a bare Python loop over
``pinocchio.computeRNEADerivatives`` with a constant ``fext`` and no copies: the floor
for any Python wrapper.

Run: ``PYTHONPATH=. .venv/bin/python scripts/bench_dynamics.py [--repeats 30]``
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from fictload.dynamics import InverseDynamics
from fictload.loads import ExternalLoad

SAMPLES = 41


def rod(mass: float, length: float) -> pin.Inertia:
    """Thin rod along x from the joint origin: centre at L/2, m L^2 / 12 about y and z."""
    transverse = mass * length**2 / 12.0
    return pin.Inertia(mass, np.array([length / 2, 0, 0]), np.diag([0.0, transverse, transverse]))


def planar_3r(fictitious: bool) -> pin.Model:
    model = pin.Model()
    model.name = "3R+2 fict" if fictitious else "3R"
    parent = 0
    for i in range(3):
        placement = pin.SE3(np.eye(3), np.array([1.0 if i else 0.0, 0, 0]))
        if i == 2 and fictitious:
            # Zero-mass prismatic joints along x and y at the origin of joint 3.
            parent = model.addJoint(parent, pin.JointModelPX(), placement, "joint3_fict_fx")
            parent = model.addJoint(
                parent, pin.JointModelPY(), pin.SE3.Identity(), "joint3_fict_fy"
            )
            placement = pin.SE3.Identity()
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        model.appendBodyToJoint(parent, rod(10.0, 1.0), pin.SE3.Identity())
        model.addBodyFrame(f"link{i + 1}", parent, pin.SE3.Identity(), model.addJointFrame(parent))
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0, 0.0, 0.0, 0.0]))
    return model


def random_chain(dof: int, seed: int = 0) -> pin.Model:
    rng = np.random.default_rng(seed)
    kinds = [pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ, pin.JointModelPZ]
    model = pin.Model()
    model.name = f"{dof}-DOF"
    parent = 0
    for i in range(dof):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.3, 0.3, 3))
        parent = model.addJoint(parent, kinds[rng.integers(len(kinds))](), placement, f"j{i}")
        inertia = pin.Inertia(rng.uniform(0.5, 3), rng.uniform(-0.1, 0.1, 3), np.eye(3) * 0.01)
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        model.addBodyFrame(f"link{i + 1}", parent, pin.SE3.Identity(), model.addJointFrame(parent))
    return model


def tip_load(model: pin.Model, expressed_in: str) -> ExternalLoad:
    last = model.frames[-1].name
    return ExternalLoad(last, point=(1.0, 0, 0), force=(3.0, -50.0, 0), expressed_in=expressed_in)


def time_once(function: Callable[[], object], timings: list[float]) -> None:
    start = time.perf_counter()
    function()
    timings.append(time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()

    rng = np.random.default_rng(1)
    models = [planar_3r(False), planar_3r(True), random_chain(25)]
    cases: dict[str, Callable[[], object]] = {}
    rows = []
    for model in models:
        q = rng.uniform(-1, 1, (SAMPLES, model.nq))
        v = rng.normal(size=(SAMPLES, model.nv))
        a = rng.normal(size=(SAMPLES, model.nv))
        world = InverseDynamics(model, [tip_load(model, "world")])
        local = InverseDynamics(model, [tip_load(model, "local")])
        # Bare-Pinocchio floor: the fext values do not change the cost.
        data, fext = model.createData(), pin.StdVec_Force([pin.Force.Zero()] * model.njoints)
        name = model.name

        def bare(model=model, data=data, fext=fext, q=q, v=v, a=a) -> None:
            for n in range(SAMPLES):
                pin.computeRNEADerivatives(model, data, q[n], v[n], a[n], fext)

        cases[f"{name} torques world"] = lambda d=world, q=q, v=v, a=a: d.torques(q, v, a)
        cases[f"{name} derivs world"] = lambda d=world, q=q, v=v, a=a: d.derivatives(q, v, a)
        cases[f"{name} torques local"] = lambda d=local, q=q, v=v, a=a: d.torques(q, v, a)
        cases[f"{name} derivs local"] = lambda d=local, q=q, v=v, a=a: d.derivatives(q, v, a)
        cases[f"{name} pin loop"] = bare
        rows.append((name, model.nv))

    timings: dict[str, list[float]] = {key: [] for key in cases}
    for function in cases.values():  # warm-up
        function()
    for _ in range(args.repeats):
        for key, function in cases.items():
            time_once(function, timings[key])
    per_sample = {key: statistics.median(t) / SAMPLES * 1e6 for key, t in timings.items()}

    base = per_sample[f"{rows[0][0]} torques world"] + per_sample[f"{rows[0][0]} derivs world"]
    print(f"Batch of {SAMPLES} samples, median of {args.repeats} repeats, times in us/sample.\n")
    print(
        "| model | nv | torques (world) | derivs (world) | torques+derivs | ratio to 3R "
        "| derivs (local) | world/local derivs | pin loop (derivs) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, nv in rows:
        t_world = per_sample[f"{name} torques world"]
        d_world = per_sample[f"{name} derivs world"]
        d_local = per_sample[f"{name} derivs local"]
        print(
            f"| {name} | {nv} | {t_world:.1f} | {d_world:.1f} | {t_world + d_world:.1f} "
            f"| {(t_world + d_world) / base:.2f} | {d_local:.1f} | {d_world / d_local:.2f} "
            f"| {per_sample[f'{name} pin loop']:.1f} |"
        )


if __name__ == "__main__":
    main()
