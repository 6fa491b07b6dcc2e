"""The multi-start behind ``initial_guess: auto``: best-known optima, reported seeds, and a
relaxed task never planned costlier than the tighter one whose plan is among its seeds (the
3R 1 N plan's seeds and optimum: test_setup.py)."""


import numpy as np
import pytest
from helpers import TASKS

from fictload import load_task, plan
from fictload.planning.guess import SEEDS, seed_guess
from fictload.planning.nlp import solve_transcription
from fictload.planning.planner import effort_limits
from fictload.planning.task import task_models
from fictload.planning.transcription import Transcription

BEST_3R_1N = 190_700.0  # issue 11's target; the elbow-up optimum is 190,613.8 N^2 m^2 s


@pytest.fixture(scope="module")
def pull_1n():
    return plan(TASKS / "planar3r_pull_1N.yaml", solver="sqp", check_first=False)


def test_seeds_do_not_all_depend_on_the_torque_limits():
    task = load_task(TASKS / "planar3r_pull_1N.yaml")
    robot, _ = task_models(task)
    tight = effort_limits(task, robot)
    loose = 3.0 * tight
    same = {}
    for name in ("relative", "torque"):
        a = seed_guess(name, task, robot, tight, Transcription(task, robot, tight))
        b = seed_guess(name, task, robot, loose, Transcription(task, robot, loose))
        same[name] = bool(np.allclose(a, b, atol=1e-6))
    # By construction (module docstring): `torque` minimises plain torques, whatever the
    # limits; `relative` weighs them by the limits. (`unloaded` depends on them only
    # where they bind, which is the task's business.)
    assert same["torque"] and not same["relative"]


@pytest.mark.slow
def test_auto_guess_reaches_the_best_known_optimum_with_fictitious_joints():
    result = plan(TASKS / "planar3r_pull_1N_fict.yaml", solver="sqp", check_first=False)
    assert result.status == "optimal" and result.cost <= BEST_3R_1N


@pytest.mark.slow
def test_plan_is_no_worse_than_a_full_solve_from_any_seed(pull_1n):
    task = load_task(TASKS / "planar3r_pull_1N.yaml")
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    tr = Transcription(task, robot, effort)
    for name in SEEDS:
        x0 = seed_guess(name, task, robot, effort, tr, "sqp")
        tr.cost_scale = 1.0 / tr.objective(x0)[0]
        solution, _ = solve_transcription(tr, x0, "sqp", task.solver)
        tr.cost_scale = 1.0
        if solution.status == "optimal":
            # Two converged solves into one minimum agree to the KKT tolerance, not to
            # round-off (the plan from the `unloaded` seed ends 1.5e-9 above the full
            # solve from `torque`); the basins here differ by 4 %.
            assert pull_1n.cost <= tr.objective(solution.x)[0] * (1 + 1e-8), name


@pytest.mark.slow
def test_relaxing_a_limit_never_returns_a_costlier_plan():
    """The tighter task's plan is feasible for the relaxed one: given as a seed, the relaxed
    plan costs at most as much."""
    tight_task = load_task(TASKS / "planar3r_pull_10kN_j1_8700.yaml")
    tight = plan(tight_task, solver="sqp", check_first=False)
    assert tight.status == "optimal"
    relaxed_task = tight_task.with_changes(torque_limits={"j1": 9500.0, "j2": 4300.0,
                                                          "j3": 1500.0})
    relaxed = plan(relaxed_task, solver="sqp", check_first=False,
                   seeds={"tight": tight.control_points})
    assert relaxed.status == "optimal"
    assert "given:tight" in [s.name for s in relaxed.seeds]
    assert relaxed.cost <= tight.cost * (1 + 1e-9)
