"""Regenerate the README's figures in ``scripts/figures/`` (and the 3-D view screenshots).

Plans the README's tasks with the committed code, writes each result's figures, the
headless-Chromium screenshots of its 3-D view (fictload.view.browser, as the view test
does), and the recorded-motion comparison. The human figures come from the same run as the
README's human tables (fictload.paper.reproduce_human with the task files' solver and
iteration cap, as ``./scripts/demo --human`` runs them; several minutes); ``--skip-human``
leaves them as they are, ``--human-iterations N`` overrides the cap.

``--views-only`` re-makes only the 3-D view screenshots (the 3R's 1 N pull, the human's
energy-cost lever pull as the task file plans it, and example-robot-data's UR5 through a
smooth motion with its elbow loads: ``view_ur5_elbow.png``).

Usage: .venv/bin/python scripts/make_figures.py [--skip-human] [--human-iterations N]
       [--views-only]
"""

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

import fictload
from fictload.mechanics.constraints import ConstraintLoadSolver
from fictload.mechanics.loads import ExternalLoad
from fictload.mechanics.verify import embed, sine_motion
from fictload.paper import reproduce_human
from fictload.planning import plots
from fictload.planning.bspline import BSplineBasis
from fictload.planning.outputs import write_loads_outputs, write_outputs
from fictload.planning.recorded import RecordedMotion, motion_loads, read_loads, read_motion
from fictload.robot.fictitious import parse_request
from fictload.robot.loading import load_models
from fictload.view import write_view
from fictload.view.browser import Shot, capture, missing_browser

ROOT = Path(__file__).resolve().parent.parent
FIGURES = ROOT / "scripts" / "figures"
TASKS = ROOT / "fictload" / "tasks"
MOTIONS = ROOT / "fictload" / "motions"

# task file, figure prefix, figures of write_outputs to keep, view time [s] (None: no view)
CASES = [
    ("planar3r_pull_10kN_j1_8700_fict", "pull_10kN", ("motion", "torques", "constraint_loads"),
     None),
    ("planar3r_pull_1N_fict", "pull_1N", ("motion", "constraint_loads"), 1.0),
]


def say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def figures_of(task_name: str, prefix: str, keep: tuple[str, ...], view_at) -> None:
    say(f"== planning {task_name}")
    result = fictload.plan(fictload.load_task(TASKS / f"{task_name}.yaml"), progress=None)
    say(f"   {result.status}, cost {result.cost:.6g}, {result.iterations} iterations")
    with tempfile.TemporaryDirectory() as tmp:
        write_outputs(result, Path(tmp))
        copy_figures(Path(tmp), prefix, keep, view_at)


def copy_figures(folder: Path, prefix: str, keep: tuple[str, ...], view_at) -> None:
    """Copy a result folder's figures and screenshot its 3-D view at ``view_at`` [s]."""
    for name in keep:
        shutil.copy(folder / f"{name}.png", FIGURES / f"{prefix}_{name}.png")
    if view_at is None:
        return
    reason = missing_browser()
    if reason:
        say(f"   no view screenshot: {reason}")
        return
    html = write_view(folder, folder / "view.html")
    run = capture(html, [Shot(f"view_{prefix}", view_at)], folder)
    if run.errors:
        raise SystemExit(f"the view of {folder} has console errors: {run.errors}")
    shutil.copy(run.screenshots[f"view_{prefix}"], FIGURES / f"view_{prefix}.png")


def human_figures(iterations: int | None) -> None:
    """The lever pull, metabolic and energy cost, as the README's human section reports it."""
    cap = "the task files' caps" if iterations is None else f"up to {iterations} iterations"
    say(f"== planning the human lever pull (2 costs, {cap})")
    with tempfile.TemporaryDirectory() as tmp:
        run = reproduce_human(tmp, max_iter=iterations, progress=say)
        for case, prefix in zip(run.cases, ("human_metabolic", "human_energy"), strict=True):
            say(f"   {case.name}: {case.result.status}, cost {case.result.cost:.6g}")
            shutil.copy(case.outdir / "elbow_force_along_forearm.png",
                        FIGURES / f"{prefix}_elbow_force.png")
            if prefix == "human_energy":
                shutil.copy(case.outdir / "posture.png", FIGURES / f"{prefix}_posture.png")
                copy_figures(case.outdir, prefix, ("torques", "joint_profiles"), 1.0)


def ur5_view() -> None:
    """example-robot-data's UR5 (Collada meshes) through a smooth motion inside its limits,
    100 N down on the wrist, its elbow's constraint loads: the view at 1 s."""
    say("== UR5 (example-robot-data), a smooth motion, elbow loads")
    extended, original = load_models("example-robot-data:ur_description/urdf/ur5_robot.urdf",
                                     ["elbow_joint"])
    t = np.linspace(0.0, 2.0, 41)
    rec = RecordedMotion(t, *sine_motion(original.lower, original.upper, 2.0, seed=1)(t),
                         joints=tuple(original.names), source="sine motion, seed 1")
    load = ExternalLoad("wrist_3_link", force=(0.0, 0.0, -100.0), expressed_in="world")
    result = motion_loads(extended, original, rec, (load,))
    with tempfile.TemporaryDirectory() as tmp:
        write_loads_outputs(result, Path(tmp), plots=False)
        copy_figures(Path(tmp), "ur5_elbow", (), 1.0)


def recorded_figure() -> None:
    """Planned loads of the 3R 1 N pull vs. those recovered from the bundled recording."""
    import json

    ref = json.loads((MOTIONS / "planar3r_pull_1N_plan.json").read_text())
    extended, original = load_models(ROOT / "fictload" / "models" / "planar3r.yaml",
                                     [parse_request("j3:fx,fy")])
    loads = read_loads(MOTIONS / "planar3r_pull_1N_loads.yaml")
    rec = read_motion(MOTIONS / "planar3r_pull_1N_recorded.csv", ref["joints"])
    basis = BSplineBasis(degree=ref["degree"], n_control=ref["control_points"],
                         duration=ref["duration"])
    planned = [embed(extended, b @ np.array(ref["values"])) for b in basis.matrices(rec.times)]
    reference = ConstraintLoadSolver(extended, loads).solve(*planned)["j3"]
    estimate = motion_loads(extended, original, rec, loads).constraint_loads(rec.times)["j3"]
    plots.plot_load_comparison(rec.times, reference, estimate,
                               FIGURES / "recorded_pull_1N_loads.png")


if __name__ == "__main__":
    FIGURES.mkdir(exist_ok=True)
    args = sys.argv[1:]
    if "--views-only" in args:
        figures_of("planar3r_pull_1N_fict", "pull_1N", (), 1.0)
        figures_of("human_lever_pull_energy", "human_energy", (), 1.0)
        ur5_view()
        raise SystemExit(0)
    recorded_figure()
    ur5_view()
    for case in CASES:
        figures_of(*case)
    if "--skip-human" not in args:
        iterations = (int(args[args.index("--human-iterations") + 1])
                      if "--human-iterations" in args else None)
        human_figures(iterations)
    say(f"wrote the figures in {FIGURES.relative_to(ROOT)}")
