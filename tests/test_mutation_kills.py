"""Tests written against mutants that survived (scripts/mutation, benchmarks/mutation.md):
each pins a requirement that the rest of the suite left open.

The static analysis behind the feasibility screen is checked here against closed forms of
the planar 3R (the paper's arm): static torques by hand, and the best margin and the
least-torque posture on a point by a brute-force scan of the one redundant angle.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from oracles import planar_gravity

from fictload import ExternalLoad, model_from_table
from fictload.mechanics.statics import StaticAnalysis
from fictload.models.bundled import PAPER_3R_FICTITIOUS, bundled_table

LIMITS = np.array([8500.0, 4300.0, 1500.0])
PULL = np.array([-1e4, 0.0, 0.0])
TARGET = np.array([2.0, 0.5, 0.0])


@pytest.fixture(scope="module")
def statics():
    robot = model_from_table(bundled_table("planar3r"), PAPER_3R_FICTITIOUS)
    effort = np.full(robot.nv, np.inf)
    effort[robot.real_indices] = LIMITS
    return StaticAnalysis(robot, (ExternalLoad("j3_link", force=tuple(PULL)),), "j3_link",
                          np.zeros(3), effort)


def hand_torques(q: np.ndarray) -> np.ndarray:
    """Static torques of the 3R holding the 10 kN pull at its tip, by hand, (..., 3):
    gravity (closed form) minus the pull's moment about each joint."""
    q = np.atleast_2d(q)
    phi = np.cumsum(q, axis=1)
    joints = np.concatenate([np.zeros((len(q), 1, 2)), np.cumsum(
        np.stack([np.cos(phi), np.sin(phi)], axis=2), axis=1)], axis=1)
    lever = joints[:, 3:4, :] - joints[:, :3, :]
    moment = lever[..., 0] * PULL[1] - lever[..., 1] * PULL[0]
    gravity = np.array([planar_gravity(qk, [1, 1, 1], [10, 10, 10], [0.5, 0.5, 0.5])
                        for qk in q])
    return gravity - moment


def postures_on(target: np.ndarray, count: int = 20001) -> np.ndarray:
    """Every posture (both elbows) with the tip on ``target``, by the last link's angle."""
    out = []
    for phi in np.linspace(-math.pi, math.pi, count):
        wrist = target[:2] - [math.cos(phi), math.sin(phi)]
        d2 = float(wrist @ wrist)
        c2 = (d2 - 2.0) / 2.0
        if abs(c2) > 1.0:
            continue
        for q2 in (math.acos(c2), -math.acos(c2)):
            q1 = math.atan2(wrist[1], wrist[0]) - math.atan2(math.sin(q2), 1 + math.cos(q2))
            out.append([q1, q2, phi - q1 - q2])
    q = np.array(out)
    return (q + math.pi) % (2 * math.pi) - math.pi


def test_static_torques_match_the_hand_computation(statics):
    rng = np.random.default_rng(5)
    for q in rng.uniform(-math.pi, math.pi, size=(5, 3)):
        tau, dtau = statics.static_torque(q)
        np.testing.assert_allclose(tau, hand_torques(q)[0], rtol=1e-10, atol=1e-8)
        h = 1e-6
        fd = np.stack([(hand_torques(q + h * e)[0] - hand_torques(q - h * e)[0]) / (2 * h)
                       for e in np.eye(3)], axis=1)
        np.testing.assert_allclose(dtau, fd, rtol=1e-6, atol=1e-3)


def test_best_static_margin_on_a_point_matches_a_brute_force_scan(statics):
    """The best margin over the postures on the point is the scan's best (to its 3e-4 rad
    resolution); its posture is on the point, and its joint and torques are its own."""
    q = postures_on(TARGET)
    ratios = np.abs(hand_torques(q)) / LIMITS
    scanned = float((1 - ratios.max(axis=1)).max())
    best = statics.margin(TARGET, statics.seeds())
    assert best is not None
    assert best.margin == pytest.approx(scanned, abs=1e-3)
    assert best.position_error < 1e-6
    np.testing.assert_allclose(best.tau, hand_torques(best.q)[0], rtol=1e-9, atol=1e-6)
    worst = np.abs(best.tau) / LIMITS
    assert best.margin == pytest.approx(1 - worst.max(), abs=1e-12)
    assert best.joint == f"j{int(np.argmax(worst)) + 1}"
    assert set(best.binding) == {f"j{i + 1}" for i in np.flatnonzero(worst >= worst.max()
                                                                          - 1e-4)}


def test_margin_is_none_out_of_reach(statics):
    assert statics.margin(np.array([3.5, 0.0, 0.0]), statics.seeds()) is None


def test_least_torque_posture_matches_a_brute_force_scan(statics):
    """ik: the posture on the point with the least sum of squared relative torques."""
    q = postures_on(TARGET)
    cost = ((hand_torques(q) / LIMITS) ** 2).sum(axis=1)
    found = statics.ik(TARGET, statics.seeds())
    assert found is not None
    assert np.linalg.norm(statics.position(found)[0] - TARGET) < 1e-6
    assert ((hand_torques(found)[0] / LIMITS) ** 2).sum() == pytest.approx(cost.min(),
                                                                           rel=1e-4)


def test_seeds_are_deterministic_and_inside_the_limits(statics):
    first, again = statics.seeds(count=6, rng_seed=3), statics.seeds(count=6, rng_seed=3)
    assert len(first) == 6
    np.testing.assert_array_equal(np.array(first), np.array(again))
    np.testing.assert_array_equal(first[0], np.zeros(3))  # the middle of [-pi, pi]
    assert all(np.all(np.abs(s) <= math.pi) for s in first)
    assert len({s.tobytes() for s in first}) == 6


def test_end_effector_jacobian_matches_pinocchio(statics):
    robot = statics.robot
    q = np.array([0.3, -0.7, 1.1])
    point, jac = statics.position(q)
    model, data = robot.model, robot.model.createData()
    full = np.zeros(robot.nv)
    full[robot.real_indices] = q
    pin.framesForwardKinematics(model, data, full)
    np.testing.assert_allclose(point, data.oMf[model.getFrameId("j3_link")].translation,
                               atol=1e-12)
    h = 1e-7
    fd = np.stack([(statics.position(q + h * e)[0] - statics.position(q - h * e)[0]) / (2 * h)
                   for e in np.eye(3)], axis=1)
    np.testing.assert_allclose(jac, fd, atol=1e-7)
    np.testing.assert_array_equal(statics.axes, [0, 1])  # a planar arm moves in x and y


def test_ik_rescues_a_stopped_slsqp_by_projection(statics, monkeypatch):
    """When SLSQP stops off the point (its cap, as on 30-link chains), the stopped postures
    are projected onto it: the posture returned is on the point."""
    import fictload.mechanics.statics as module

    monkeypatch.setattr(module, "COLD_ITERATIONS", 1)
    found = statics.ik(TARGET, statics.seeds())
    assert found is not None
    assert np.linalg.norm(statics.position(found)[0] - TARGET) < 1e-6


# ------------------------------------------------------------------ phase-1 results


def _phase1_result(times, value=0.02, converged=True):
    from fictload.planning.feasibility import BindingRow, Phase1Result

    rows = tuple(BindingRow("torque", "j1", t, 0.01 + 0.001 * k, 1.0 / len(times))
                 for k, t in enumerate(times))
    return Phase1Result(value=value, converged=converged, tolerance=1e-5, x=np.zeros(3),
                        binding=(*rows, BindingRow("path", "", 0.5, 0.2, 0.0)),
                        excess={"torque j1": 0.01 + 0.001 * (len(times) - 1)}, iterations=7,
                        wall_time=0.5, solver_message="converged")


@pytest.mark.parametrize(("count", "tail"), [(6, ""), (7, ", ...")])
def test_phase1_where_lists_six_times_at_most(count, tail):
    times = [0.1 * (k + 1) for k in range(count)]
    result = _phase1_result(times)
    shown = ", ".join(f"{t:.3g}" for t in times[:6]) + tail
    worst = 100 * (0.01 + 0.001 * (count - 1))
    assert result.where() == (f"torque j1 ({worst:.3g} % over, at t = {shown} s); "
                              "path (20 % over, at t = 0.5 s)")
    assert result.where(rows=1).startswith("torque j1 (") and "path" not in result.where(1)


def test_phase1_summary_entry_holds_every_field():
    result = _phase1_result([0.2, 0.4])
    entry = result.as_dict()
    assert entry == {
        "value": 0.02, "converged": True, "certified": True, "tolerance": 1e-5,
        "iterations": 7, "held": [], "start": "", "starts": 1, "wall_time_s": 0.5,
        "message": result.message(),
        "excess": {"torque j1": 0.011},
        "binding": [{"kind": "torque", "joint": "j1", "time": 0.2, "excess": 0.01,
                     "weight": 0.5},
                    {"kind": "torque", "joint": "j1", "time": 0.4, "excess": 0.011,
                     "weight": 0.5},
                    {"kind": "path", "joint": None, "time": 0.5, "excess": 0.2,
                     "weight": 0.0}]}
    assert "(converged, 7 iterations)" in result.message()
    assert result.message().endswith("(not a global proof)")
    uncertain = _phase1_result([0.2], converged=False)
    assert not uncertain.certified and not uncertain.feasible
    assert "(not converged, 7 iterations)" in uncertain.message()
    assert "certificate" not in uncertain.message()
    met = _phase1_result([0.2], value=1e-5)
    assert met.feasible and not met.certified
    assert met.message() == ("phase-1 found a motion meeting every constraint (largest "
                             "violation 1e-05 <= 1e-05)")


def test_phase1_certificate_weights_share_the_multipliers_and_progress_is_reported():
    """The impossible |F_j3| <= 95 N bound: binding weights are shares (sum 1, largest
    first), the excess is in the bound's unit, and phase-1 says where it is going."""
    from helpers import TASKS

    from fictload import load_task
    from fictload.planning.feasibility import phase1
    from fictload.planning.guess import initial_guess
    from fictload.planning.planner import effort_limits
    from fictload.planning.task import task_models
    from fictload.planning.transcription import Transcription

    task = load_task(TASKS / "planar3r_pull_1N_fict.yaml").with_changes(
        samples=11, constraint_load_limits={"j3": {"force": 95.0}})
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    tr = Transcription(task, robot, effort)
    lines: list[str] = []
    result = phase1(tr, initial_guess(task, robot, effort, tr), 1e-5, progress=lines.append)
    assert result.certified and lines and lines[0].startswith("phase-1: minimising")
    # Evaluation counts at most once a second, not at every evaluation.
    counts = [line for line in lines if line.endswith(tuple("0123456789")) and
              " evaluations, largest scaled violation " in line]
    assert len(counts) <= result.wall_time + 1, counts[:3]
    weights = [row.weight for row in result.binding]
    assert sum(weights) == pytest.approx(1.0, abs=1e-12)
    assert weights == sorted(weights, reverse=True) and all(w > 0 for w in weights)
    assert {row.kind for row in result.binding} == {"constraint_force"}
    # 98.1 N of weight on average against 95 N: at least 3.3 % over somewhere.
    assert result.excess["constraint_force j3"] >= 98.1 / 95 - 1 - 1e-3
    # t* in the bound's unit (|F| / bound - 1, as phase-1 bounds it); the transcription's
    # squared row excess is kept apart for the feasibility test.
    assert result.value == pytest.approx(result.excess["constraint_force j3"], rel=1e-6)
    c, _, lower, upper = tr.inequalities(result.x[:tr.n])
    assert np.maximum(c - upper, lower - c).max() == pytest.approx(result.original, rel=1e-6)


def test_phase1_problem_keeps_the_bounds_and_starts_inside_them():
    """The phase-1 NLP over w = [x, t]: the transcription's variable bounds and t >= 0; a
    start outside the bounds is clipped into them, t starts at its largest violation."""
    from helpers import TASKS

    from fictload import load_task
    from fictload.planning.feasibility import phase1, phase1_problem
    from fictload.planning.planner import effort_limits
    from fictload.planning.task import task_models
    from fictload.planning.transcription import BIG, Transcription

    task = load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(samples=11)
    robot, _ = task_models(task)
    tr = Transcription(task, robot, effort_limits(task, robot))
    lb, ub = tr.bounds()
    outside = np.where(ub < BIG, ub + 1.0, 1.0)
    problem, w0, rows, scale = phase1_problem(tr, outside)
    finite = ub < BIG
    np.testing.assert_array_equal(problem.ub[:tr.n][finite], ub[finite])
    np.testing.assert_array_equal(problem.lb[:tr.n][lb > -BIG], lb[lb > -BIG])
    assert problem.lb[tr.n] == 0.0 and problem.ub[tr.n] == np.inf
    np.testing.assert_array_equal(w0[:tr.n], np.clip(outside, problem.lb[:tr.n],
                                                     problem.ub[:tr.n]))
    c, _, lower, upper = tr.inequalities(outside)
    t0 = max(0.0, float(np.maximum(c - upper, lower - c)[rows].max()))
    # w holds t / scale, the scale being the start's largest violation (at least 1).
    assert scale == pytest.approx(max(1.0, t0), rel=1e-12)
    assert w0[tr.n] * scale == pytest.approx(t0, rel=1e-12)
    # Its cap is honoured per stage: the held-path stage and, when that does not
    # converge, the one-t fallback get max_iter each (phase1's docstring).
    capped = phase1(tr, outside, 1e-5, max_iter=3)
    assert capped.iterations <= 2 * 3


def test_phase1_problem_turns_the_transcriptions_big_bounds_into_infinities():
    """Bounds at +-BIG (the transcription's 'no bound') are infinite in the phase-1 NLP."""
    from helpers import TASKS

    from fictload import load_task
    from fictload.planning.feasibility import phase1_problem
    from fictload.planning.planner import effort_limits
    from fictload.planning.task import task_models
    from fictload.planning.transcription import BIG, Transcription

    task = load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(samples=11)
    robot, _ = task_models(task)
    tr = Transcription(task, robot, effort_limits(task, robot))
    lb, ub = tr.bounds()
    lb, ub = lb.copy(), ub.copy()
    lb[0], ub[0], lb[1], ub[1] = -BIG, BIG, -2 * BIG, 2 * BIG
    tr.bounds = lambda: (lb, ub)
    problem, _, _, _ = phase1_problem(tr, np.zeros(tr.n))
    assert problem.lb[:2].tolist() == [-np.inf, -np.inf]
    assert problem.ub[:2].tolist() == [np.inf, np.inf]
    np.testing.assert_array_equal(problem.lb[2:tr.n], lb[2:])
