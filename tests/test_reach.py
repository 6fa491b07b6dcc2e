"""'Out of reach' is claimed only with a proof (issue 18): the chain's reach bound
(:meth:`StaticAnalysis.reach`) holds over every posture, is the closed form on a planar
arm, and a point the posture search misses but the bound does not exclude is left to the
dynamic problem."""

import dataclasses

import numpy as np
import pytest
from helpers import TASKS

from fictload import load_task
from fictload.benchmarks import zoo
from fictload.exceptions import TaskError
from fictload.mechanics.statics import StaticAnalysis
from fictload.planning.planner import effort_limits
from fictload.planning.task import task_models
from fictload.robot.model import model_from_table


def _statics(robot, link: str, point: np.ndarray) -> StaticAnalysis:
    return StaticAnalysis(robot, (), link, point, np.full(robot.nv, np.inf))


def _planar_3r() -> tuple[StaticAnalysis, float]:
    task = load_task(TASKS / "planar3r_pull_1N_fict.yaml")
    robot, _ = task_models(task)
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point),
                             effort_limits(task, robot))
    links = sum(abs(j.a) for j in robot.table.joints)
    return statics, links + float(np.linalg.norm(task.point))


def test_the_reach_bound_of_a_planar_arm_is_the_sum_of_its_links():
    statics, closed_form = _planar_3r()
    assert statics.reach() == pytest.approx(closed_form, rel=1e-9)


@pytest.mark.parametrize("family", ["planar_vertical", "spatial", "prismatic_base"])
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_no_posture_exceeds_the_reach_bound(family, convention):
    rng = np.random.default_rng(7)
    for dof in (4, 7):
        table, point = zoo.random_arm(rng, family, dof, convention, f"arm{dof}")
        robot = model_from_table(table)
        statics = _statics(robot, f"j{dof}_link", point)
        bound = statics.reach()
        assert np.isfinite(bound)
        farthest = max(np.linalg.norm(statics.position(rng.uniform(statics.lower,
                                                                   statics.upper))[0])
                       for _ in range(400))
        assert farthest <= bound + 1e-12
        # And never looser than the triangle inequality over the DH rows.
        assert bound <= zoo.reach_bound(table, point) + 1e-9


def test_a_point_beyond_the_bound_is_rejected_with_the_proof():
    statics, closed_form = _planar_3r()
    target = np.array([closed_form + 0.01, 0.0, 0.0])
    with pytest.raises(TaskError, match=r"beyond the .* m the chain can reach"):
        statics.posture_on(target, [], 1e-3, "task.yaml: path point at t = 0 s")
    # Within the path's tolerance of the bound: not proven, not rejected.
    near = np.array([closed_form + 5e-4, 0.0, 0.0])
    assert statics.out_of_reach(near, 1e-3) is None


def test_a_point_the_search_misses_is_not_rejected_without_a_proof():
    """Off the plane of a planar arm: no posture reaches it, but it is well inside the
    reach bound, so the closest posture stands in and the dynamic problem decides."""
    statics, closed_form = _planar_3r()
    target = np.array([0.5 * closed_form, 0.1, 0.3])
    q = statics.posture_on(target, [], 1e-3, "task.yaml: path point at t = 0 s")
    point = statics.position(q)[0]
    assert np.linalg.norm(point[:2] - target[:2]) < 1e-6  # on the point within the plane
    assert abs(point[2] - target[2]) > 0.1


def test_the_margin_search_returns_a_posture_on_the_point_for_a_limit_far_below_need():
    """A base limit far below the static need (zoo z04's kind): the margin search ends on
    the point (projected) instead of calling it out of reach."""
    statics, closed_form = _planar_3r()
    limited = StaticAnalysis(statics.robot, (), "j3_link", statics.point,
                             np.full(statics.robot.nv, 1e-3))
    target = np.array([0.6 * closed_form, 0.2, 0.0])
    found = limited.margin(target, limited.seeds(4))
    assert found is not None and found.position_error < 1e-6 and found.margin < 0


def test_the_screen_says_where_its_search_missed_the_path():
    """A planar arm's path lifted off its plane: nothing reaches it, nothing proves it out
    of reach; the screen runs and says where it did not reach the path."""
    from fictload.planning.planner import analyse

    task = load_task(TASKS / "planar3r_pull_1N_fict.yaml").with_changes(samples=5)
    lifted = task.with_changes(path=dataclasses.replace(
        task.path, points=task.path.points + np.array([0.0, 0.0, 0.05])))
    robot, _ = task_models(lifted)
    diagnosis = analyse(lifted, robot, effort_limits(lifted, robot))
    assert len(diagnosis.unreached) == 5
    assert "not proven out of reach" in diagnosis.message()
