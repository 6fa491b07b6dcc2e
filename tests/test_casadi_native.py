"""The CasADi-native peer (fictload.benchmarks.casadi_native) poses our problem exactly.

Its dynamics, kinematics and constraint loads are written independently of ours (a DH
RNEA in CasADi SX, the loads from its backward pass instead of fictitious joints), so
equal values at random points check both; a small solve must reach our SQP's optimum.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

pytest.importorskip("casadi")

from fictload.benchmarks.casadi_native import CasadiTranscription
from fictload.exceptions import ModelError, SolverError
from fictload.planning.planner import effort_limits
from fictload.planning.task import load_task, task_models
from fictload.planning.transcription import Transcription

TASKS = "fictload/tasks/"


def _pair(task):
    robot, _ = task_models(task)
    ours = Transcription(task, robot, effort_limits(task, robot))
    return ours, CasadiTranscription(ours)


def _random_points(ours, count, seed=0):
    rng = np.random.default_rng(seed)
    lb, ub = ours.bounds()
    lower, upper = np.maximum(lb, -np.pi), np.minimum(ub, np.pi)
    return [rng.uniform(lower, upper) for _ in range(count)]


def _close(a, b, rtol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = max(np.abs(b).max(initial=0.0), 1.0)
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def _check_same(ours, native, x):
    cost, rows, tau, fict = native.evaluate(x)
    e = ours.evaluate(x)
    _close(tau, e.tau[:, ours.real])
    _close(fict, e.tau[:, ours.robot.fictitious_indices])
    _close(cost, ours.objective(x)[0])
    A, b = ours.linear_equalities()
    c, _, lower, upper = ours.inequalities(x)
    _close(rows, np.concatenate([A @ x - b, c]))
    assert np.allclose(native.lbg[len(b):], np.where(lower <= -1e20, -np.inf, lower))
    assert np.allclose(native.ubg[len(b):], np.where(upper >= 1e20, np.inf, upper))


@pytest.mark.parametrize("name", ["planar3r_pull_1N.yaml", "planar3r_pull_1N_fict_limit.yaml",
                                  "planar3r_pull_10kN_j1_8700_fict.yaml"])
def test_3r_values_equal_ours(name):
    """World-fixed tip load, torque limits, path rows, constraint-load bounds at j3."""
    ours, native = _pair(load_task(TASKS + name))
    for x in _random_points(ours, 3):
        _check_same(ours, native, x)


def test_human_tool_load_and_elbow_loads_equal_ours():
    """21 DOF, base and tool transforms, a 500 N world load on the tool link, four
    fictitious rows at the elbow (energy), and the metabolic cost on the same model."""
    task = load_task(TASKS + "human_lever_pull_energy.yaml")
    ours, native = _pair(task)
    x = _random_points(ours, 1, seed=3)[0]
    _check_same(ours, native, x)
    metabolic = task.with_changes(cost="metabolic", torque_limits="model")
    ours, native = _pair(metabolic)
    _check_same(ours, native, x)


MODIFIED = """\
name: spatial3
convention: modified
gravity: [0.3, -9.81, 0.5]
base: [[0, -1, 0, 0.1], [1, 0, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1]]
tool: [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0.15], [0, 0, 0, 1]]
joints:
  - {name: j1, type: revolute, theta: 0.2, d: 0.1, a: 0.0, alpha: 0.0, effort: 300,
     lower: -3.0, upper: 3.0,
     mass: 4.0, com: [0.05, 0.1, 0.02],
     inertia: [[0.05, 0.001, 0], [0.001, 0.04, 0.002], [0, 0.002, 0.03]]}
  - {name: j2, type: prismatic, theta: 0.0, d: 0.3, a: 0.4, alpha: 1.2, lower: -0.5, upper: 0.5,
     effort: 900, mass: 3.0, com: [0.1, -0.02, 0.05], inertia: {ixx: 0.02, iyy: 0.03, izz: 0.01},
     damping: 2.0, stiffness: 5.0, rest: 0.1}
  - {name: j3, type: revolute, theta: -0.4, d: 0.05, a: 0.35, alpha: -0.7, effort: 150,
     lower: -2.5, upper: 2.5,
     mass: 2.0, com: [0.12, 0.0, 0.01], inertia: {ixx: 0.01, iyy: 0.015, izz: 0.012},
     coulomb: 1.5}
"""


@pytest.mark.parametrize("frame", ["child", "parent"])
def test_modified_dh_prismatic_local_load_and_both_frames(tmp_path, frame):
    """Modified DH with a prismatic joint, passive joint terms, a local load, a tool point
    and orientation rows, torque-speed curves, and loads reported on either side of the
    joint."""
    (tmp_path / "spatial3.yaml").write_text(MODIFIED)
    (tmp_path / "task.yaml").write_text(textwrap.dedent(f"""\
        model: spatial3.yaml
        fictitious: [{{at: j2, frame: {frame}}}, {{at: j3, frame: {frame}}}]
        duration: 1.5
        samples: 21
        spline: {{degree: 3, control_points: 9}}
        cost: energy
        end_effector: {{link: tool, point: [0.01, 0.02, 0.03]}}
        path: {{type: line, from: [0.3, 0.2, 0.5], to: [0.1, 0.4, 0.6], timing: free,
                tolerance: 0.01}}
        orientation: {{axis: y, direction: [0, 0, 1], tolerance: 0.2}}
        loads:
          - {{link: j3_link, point: [0.1, 0, 0.02], force: [3, -4, 5], moment: [0.2, 0, -0.1],
              frame: local}}
          - {{link: tool, point: [0, 0, 0], force: [1, 2, -6], moment: [0, 0.3, 0], frame: world}}
        constraint_load_limits: {{j2: {{force: 80.0, moment: 20.0}}}}
        constraint_load_weight: {{j3: 0.5}}
        torque_limits:
          curves: {{j1: {{stall: 250, speed: 4.0}}, j3: {{stall: 120, speed: 6.0}}}}
        """))
    ours, native = _pair(load_task(tmp_path / "task.yaml"))
    for x in _random_points(ours, 2, seed=7):
        _check_same(ours, native, x)


def test_mapped_graph_equals_ours():
    """The MX variant (the per-sample function mapped, not inlined) poses the same NLP."""
    task = load_task(TASKS + "planar3r_pull_1N_fict_limit.yaml")
    robot, _ = task_models(task)
    ours = Transcription(task, robot, effort_limits(task, robot))
    native = CasadiTranscription(ours, graph="MX")
    for x in _random_points(ours, 2, seed=5):
        _check_same(ours, native, x)


def test_small_solve_reaches_our_optimum():
    """3R 1 N from our solvers' start: the exact-Hessian and L-BFGS solves end optimal at
    our SQP's cost (relative gap < 1e-5), feasible on our transcription."""
    from fictload.benchmarks.planner import common_start
    from fictload.planning.planner import _solve

    task = load_task(TASKS + "planar3r_pull_1N.yaml")
    robot, effort, x0, _ = common_start(task)
    ours = Transcription(task, robot, effort)
    sqp, _, _ = _solve(ours, x0, "sqp", task.solver, None)
    best = ours.objective(sqp.x)[0]
    native = CasadiTranscription(ours)
    for hessian in ("exact", "bfgs"):
        result = native.solve(x0, hessian=hessian, max_iter=500)
        assert result.status == "optimal", result.message
        assert abs(result.cost - best) <= 1e-5 * best
        assert ours.max_violation(result.x) <= 10 * task.solver.feasibility
    with pytest.raises(SolverError, match="hessian"):
        native.solve(x0, hessian="newton")


def test_benchmark_case_has_native_rows_with_ratios_and_cost_gaps():
    """The planner benchmark runs both native variants beside ours from the same start."""
    from fictload.benchmarks import planner

    task = load_task(TASKS + "planar3r_pull_10kN_j1_8700.yaml")
    chosen = [planner.SOLVERS[0], *(s for s in planner.SOLVERS if s.native)]
    out = planner.solve_case(task, chosen, 1, 500, progress=lambda _: None)
    assert set(out) == {"sqp", "casadi ipopt", "casadi ipopt L-BFGS"}
    natives = [out[label] for label in ("casadi ipopt", "casadi ipopt L-BFGS")]
    assert all(e["status"] == "optimal" and e["build_s"] > 0 for e in natives)
    assert min(e["ratio_to_native"] for e in natives) == 1.0
    assert min(e["cost_gap_to_native"] for e in natives) == 0.0
    assert abs(out["sqp"]["cost_gap_to_native"]) < 1e-5
    assert "| casadi ipopt |" in planner.markdown({**planner.record.header(),
                                                   "ipopt_max_iter": 500,
                                                   "cases": {"3R": out}, "end_to_end": {},
                                                   "under_load": {}})


def test_urdf_model_is_refused():
    task = load_task(TASKS + "human_urdf_lever_pull.yaml")
    robot, _ = task_models(task)
    with pytest.raises(ModelError, match="DH model"):
        CasadiTranscription(Transcription(task, robot, effort_limits(task, robot)))
