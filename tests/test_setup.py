"""What a plan does before its solver iterations, and how it reports the time: the quick
static screen, the multi-start's skipped seeds and time split, and lazy imports of the DH
model path."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import TASKS

from fictload import load_task, plan, write_outputs
from fictload.planning.guess import (
    SEEDS,
    _rank,
    _throttled,
    load_aware_postures,
    seed_guess,
)
from fictload.planning.planner import analyse, effort_limits, quick_screen
from fictload.planning.task import task_models
from fictload.planning.transcription import Transcription


@pytest.fixture(scope="module")
def pull_1n():
    return plan(TASKS / "planar3r_pull_1N.yaml", solver="sqp")


def test_quick_screen_margins_are_lower_bounds_of_the_searched_ones(pull_1n):
    d = pull_1n.diagnosis
    assert d.feasible and not d.searched and "lower bound" in d.message()
    task = pull_1n.task
    robot, _ = task_models(task)
    full = analyse(task, robot, effort_limits(task, robot))
    assert full.searched and full.feasible
    assert np.all(d.margins <= full.margins + 1e-9)
    assert np.all(d.margins >= 0)


def test_quick_screen_defers_to_the_search_when_the_guess_cannot_hold_still():
    task = load_task(TASKS / "planar3r_pull_10kN.yaml")  # statically flagged (-0.97 %)
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    postures = load_aware_postures(task, robot, effort, Transcription(task, robot, effort))
    assert quick_screen(task, robot, effort, postures) is None


def test_dominated_seeds_are_reported_and_their_short_solves_skipped(pull_1n, tmp_path):
    """The multi-start's rules, whichever seed wins: every seed tried in the documented
    order; a skipped seed's start is off the constraints and names the seed that dominated
    it, and got no iterations; the plan continues from the best-ranked seed that was
    solved; the best-known optimum is reached within the task's cap; summary.json says the
    same."""
    assert pull_1n.status == "optimal" and pull_1n.cost <= 190_700.0
    assert 0 < pull_1n.iterations <= pull_1n.task.solver.max_iter
    outcomes = {s.name: s for s in pull_1n.seeds}
    assert list(outcomes) == list(SEEDS)
    tolerance = 10 * pull_1n.task.solver.feasibility
    skipped = [o for o in pull_1n.seeds if o.status.startswith("skipped")]
    for outcome in skipped:
        assert outcome.iterations == 0 and outcome.violation > tolerance, outcome
        dominator = re.fullmatch(r"skipped: start dominated by (\w+)'s", outcome.status)
        assert dominator and dominator.group(1) in set(SEEDS) - {outcome.name}, outcome.status
    solved = [o for o in pull_1n.seeds if o not in skipped]
    assert solved and pull_1n.seed in {o.name for o in solved}
    assert outcomes[pull_1n.seed] == min(solved, key=_rank)
    if "unloaded" in {o.name for o in solved}:
        assert outcomes["unloaded"].presolve_iterations > 0  # its solve without loads
    write_outputs(pull_1n, tmp_path, plots=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seed"] == pull_1n.seed
    assert [(s["name"], s["status"]) for s in summary["seeds"]] == [
        (o.name, o.status) for o in pull_1n.seeds]
    assert all(np.isfinite(s["cost"]) for s in summary["seeds"])


def test_short_solves_are_solve_time_and_construction_is_setup(pull_1n, tmp_path):
    seeds = pull_1n.seeds
    assert pull_1n.seed_solve_time == pytest.approx(sum(s.solve_time for s in seeds))
    assert 0 < pull_1n.seed_solve_time <= pull_1n.wall_time
    assert sum(s.build_time for s in seeds) <= pull_1n.setup_time
    write_outputs(pull_1n, tmp_path, plots=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seed_solve_time_s"] == pull_1n.seed_solve_time
    assert "short solves" in summary["time_note"]
    assert summary["feasibility"]["margins_searched"] is False


def test_the_kinematic_branch_seeds_are_gone():
    task = load_task(TASKS / "planar3r_pull_1N.yaml")
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    with pytest.raises(ValueError, match="unknown seed 'bend\\+'"):
        seed_guess("bend+", task, robot, effort, Transcription(task, robot, effort))


def test_short_solve_progress_is_throttled_with_its_header():
    lines = []
    say = _throttled(lines.append, interval=3600.0)
    say("sqp:  iter  f")
    for k in range(50):
        say(f"sqp:  {k}  1.0")
    assert lines == []  # a quick solve stays quiet
    say = _throttled(lines.append, interval=0.0)
    say("sqp:  iter  f")
    say("sqp:  0  1.0")
    say("sqp:  1  1.0")
    assert lines == ["sqp:  iter  f", "sqp:  0  1.0", "sqp:  1  1.0"]


def test_a_dh_model_and_the_planner_load_without_the_urdf_mesh_stack():
    program = ("import sys\n"
               "from fictload.models.bundled import model_path\n"
               "from fictload.robot.loading import load_models\n"
               "import fictload.planning.planner, fictload.planning.outputs\n"
               "load_models(model_path('human21'), ['elbow_flex:fx,fy'])\n"
               "print(sorted(m for m in ('yourdfpy', 'trimesh', 'networkx', 'matplotlib')"
               " if m in sys.modules))\n")
    run = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                         check=True)
    assert run.stdout.strip() == "[]"
