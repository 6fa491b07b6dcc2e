"""Dynamics benchmark: time per sample of torques and exact derivatives (mechanics.dynamics).

Cases, all on one batch of 41 samples, timed round-robin in one run (so that machine load
affects them alike) and reported as the median over repeats:

* ``3R``: the bundled planar 3R table (the paper's Table 1) via DH -> URDF -> Pinocchio.
* ``3R+2 fict``: the same extended with the paper's two prismatic fictitious joints
  (Table 2, in-plane constraint force at joint 3, child side).
* ``25-DOF``: a random spatial DH chain (every fifth joint prismatic).

Each case carries one tip load, world-fixed or local-fixed, to show the cost of the
derivative correction for world-fixed loads. ``pin loop`` is a bare Python loop over
``pinocchio.computeRNEADerivatives`` with a constant ``fext`` and no copies: the floor
for any Python wrapper.

Run through ``scripts/bench_dynamics.py [--repeats 30]``; writes benchmarks/dynamics.json
and benchmarks/dynamics.md.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..mechanics.dynamics import InverseDynamics
from ..mechanics.loads import ExternalLoad
from ..models.bundled import PAPER_3R_FICTITIOUS, bundled_table
from ..robot.dh import DHJoint, DHTable
from ..robot.model import model_from_table
from . import record

SAMPLES = 41


def bundled_3r(fictitious: bool) -> pin.Model:
    """The bundled 3R table through the DH -> URDF -> Pinocchio path, optionally extended."""
    robot = model_from_table(bundled_table("planar3r"), PAPER_3R_FICTITIOUS if fictitious else ())
    robot.model.name = "3R+2 fict" if fictitious else "3R"
    return robot.model


def random_chain(dof: int, seed: int = 0) -> pin.Model:
    """A random spatial DH chain (revolute and prismatic), converted like any table."""
    rng = np.random.default_rng(seed)
    inertia = np.diag([0.02, 0.03, 0.04])
    joints = tuple(
        DHJoint(f"j{i + 1}", type="prismatic" if i % 5 == 4 else "revolute",
                theta=float(rng.uniform(-np.pi, np.pi)), d=float(rng.uniform(-0.2, 0.2)),
                a=float(rng.uniform(0.05, 0.3)),
                alpha=float(rng.choice([0, np.pi / 2, -np.pi / 2])),
                mass=float(rng.uniform(0.5, 3.0)), com=rng.uniform(-0.1, 0.1, 3), inertia=inertia)
        for i in range(dof))
    model = model_from_table(DHTable(name=f"{dof}-DOF", convention="standard",
                                     joints=joints)).model
    model.name = f"{dof}-DOF"
    return model


def tip_load(model: pin.Model, expressed_in: str) -> ExternalLoad:
    last = model.frames[-1].name
    return ExternalLoad(last, point=(1.0, 0, 0), force=(3.0, -50.0, 0), expressed_in=expressed_in)


def time_once(function: Callable[[], object], timings: list[float]) -> None:
    start = time.perf_counter()
    function()
    timings.append(time.perf_counter() - start)


def run(repeats: int = 30) -> dict:
    """Times every case round-robin; returns the record (µs per sample, medians)."""
    rng = np.random.default_rng(1)
    models = [bundled_3r(False), bundled_3r(True), random_chain(25)]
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
    for _ in range(repeats):
        for key, function in cases.items():
            time_once(function, timings[key])
    per_sample = {key: statistics.median(t) / SAMPLES * 1e6 for key, t in timings.items()}
    base = per_sample[f"{rows[0][0]} torques world"] + per_sample[f"{rows[0][0]} derivs world"]
    models_out = []
    for name, nv in rows:
        t_world = per_sample[f"{name} torques world"]
        d_world = per_sample[f"{name} derivs world"]
        models_out.append({
            "model": name, "nv": nv, "torques_world_us": t_world, "derivs_world_us": d_world,
            "ratio_to_3r": (t_world + d_world) / base,
            "derivs_local_us": per_sample[f"{name} derivs local"],
            "pin_loop_us": per_sample[f"{name} pin loop"]})
    return {**record.header(), "samples": SAMPLES, "repeats": repeats, "models": models_out}


def markdown(data: dict) -> str:
    """The record as a Markdown table."""
    lines = ["# Dynamics benchmark", "",
             "Generated by `scripts/bench_dynamics.py` (do not edit by hand).", "",
             record.describe(data), "",
             f"Batch of {data['samples']} samples, median of {data['repeats']} repeats, "
             "times in µs per sample.", "",
             "| model | nv | torques (world) | derivs (world) | torques+derivs | ratio to 3R "
             "| derivs (local) | world/local derivs | pin loop (derivs) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for m in data["models"]:
        both = m["torques_world_us"] + m["derivs_world_us"]
        lines.append(
            f"| {m['model']} | {m['nv']} | {m['torques_world_us']:.1f} | "
            f"{m['derivs_world_us']:.1f} | {both:.1f} | {m['ratio_to_3r']:.2f} | "
            f"{m['derivs_local_us']:.1f} | {m['derivs_world_us'] / m['derivs_local_us']:.2f} "
            f"| {m['pin_loop_us']:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    """Command line of ``scripts/bench_dynamics.py``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--output", default=None, help="record folder (default benchmarks/)")
    args = parser.parse_args(argv)
    data = run(args.repeats)
    text = markdown(data)
    paths = record.write("dynamics", data, text, args.output)
    print(text)
    print("wrote " + ", ".join(map(str, paths)))
