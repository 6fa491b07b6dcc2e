"""Constraint loads from fictitious joints vs independent oracles, on random DH models."""

import re

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import dh_tables, requests_for

from fictload import (
    ConstraintLoadSolver,
    ExtensionError,
    ExternalLoad,
    FictitiousRequest,
    model_from_table,
)
from fictload.mechanics.verify import Verifier, embed, sine_motion
from fictload.models.bundled import PAPER_3R_FICTITIOUS, bundled_table

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _extended(table, requests):
    try:
        return model_from_table(table, requests)
    except ExtensionError:
        assume(False)


@SETTINGS
@given(data=st.data())
def test_fictitious_forces_equal_data_f_oracle(data):
    """(a) + (b) on random tables, requests, states and loads (world and local)."""
    table = data.draw(dh_tables(min_rows=2, max_rows=5))
    requests = data.draw(requests_for(table))
    extended = _extended(table, requests)
    original = model_from_table(table)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**16)))
    link = f"{table.joints[-1].name}_link"
    loads = [ExternalLoad(link, point=tuple(rng.normal(size=3)), force=tuple(rng.normal(size=3)
                                                                            * 50),
                          moment=tuple(rng.normal(size=3) * 5), expressed_in="world"),
             ExternalLoad(link, force=tuple(rng.normal(size=3) * 20), expressed_in="local")]
    q, v, a = (rng.uniform(-1, 1, size=(3, table.dof)) for _ in range(3))
    checks = {c.name: c for c in (Verifier(original, extended, loads).torques(q, v, a),
                                  Verifier(original, extended, loads).oracle(q, v, a))}
    assert checks["torques"].passed, checks["torques"].line()
    assert checks["oracle"].passed, checks["oracle"].line()


@SETTINGS
@given(data=st.data())
def test_subtree_balance_and_dae(data):
    """(d) Newton-Euler of the subtree and (e) the index-1 DAE (eq. 24)."""
    table = data.draw(dh_tables(min_rows=2, max_rows=4))
    requests = data.draw(requests_for(table, max_joints=2))
    extended = _extended(table, requests)
    original = model_from_table(table)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**16)))
    loads = [ExternalLoad(f"{table.joints[-1].name}_link", point=(0.1, 0.2, 0.0),
                          force=tuple(rng.normal(size=3) * 30))]
    q, v, a = (rng.uniform(-1, 1, size=(2, table.dof)) for _ in range(3))
    for qk in q:  # forward dynamics needs inertia in every real direction
        mass = pin.crba(original.model, original.model.createData(), qk)
        assume(np.linalg.eigvalsh(np.triu(mass) + np.triu(mass, 1).T)[0] > 1e-6)
    verifier = Verifier(original, extended, loads)
    for check in (verifier.balance(q, v, a), verifier.dae(q, v, a)):
        assert check.passed, check.line()


def test_all_checks_on_paper_3r_with_large_pull():
    table = bundled_table("planar3r")
    original, extended = model_from_table(table), model_from_table(table, PAPER_3R_FICTITIOUS)
    pull = [ExternalLoad("j3_link", force=(-10000.0, 0.0, 0.0))]
    checks = Verifier(original, extended, pull).run(
        sine_motion(original.lower, original.upper, 2.0), 2.0, samples=21)
    assert [c.name for c in checks] == ["torques", "oracle", "replay", "balance", "dae"]
    assert all(c.passed for c in checks), "\n".join(c.line() for c in checks)


def test_static_pull_closed_form():
    """Link 3 horizontal at rest, 10 kN pull along -X at the tip: fx = -10000 N (paper)."""
    table = bundled_table("planar3r")
    robot = model_from_table(table, PAPER_3R_FICTITIOUS)
    q = embed(robot, np.array([[np.pi / 3, -np.pi / 3, 0.0]]))  # links 2 and 3 horizontal
    zero = np.zeros_like(q)
    loads = ConstraintLoadSolver(robot, [ExternalLoad("j3_link", force=(-1e4, 0, 0))]).solve(
        q, zero, zero)["j3"]
    fx, fy = loads.values[0]
    # Parent on child across joint 3 balances the pull and link 3's weight (98.1 N).
    assert fx == pytest.approx(1e4, rel=1e-12)
    assert fy == pytest.approx(98.1, rel=1e-12)
    assert np.allclose(loads.by_source["external"][0, :2], [1e4, 0.0], atol=1e-9)
    assert np.allclose(loads.by_source["gravity"][0, :2], [0.0, 98.1], atol=1e-9)
    assert np.allclose(sum(loads.by_source.values()), loads.wrench, atol=1e-9)


def test_parent_frame_differs_from_child_by_joint_rotation():
    table = bundled_table("planar3r")
    child = model_from_table(table, [FictitiousRequest("j3", ("fx", "fy"), "child")])
    parent = model_from_table(table, [FictitiousRequest("j3", ("fx", "fy", "fz"), "parent")])
    rng = np.random.default_rng(0)
    q3 = rng.uniform(-1, 1, size=(3, 3))
    v3, a3 = rng.uniform(-1, 1, size=(2, 3, 3))
    lc = ConstraintLoadSolver(child).solve(embed(child, q3), embed(child, v3),
                                           embed(child, a3))["j3"]
    lp = ConstraintLoadSolver(parent).solve(embed(parent, q3), embed(parent, v3),
                                            embed(parent, a3))["j3"]
    assert np.allclose(lc.wrench_world, lp.wrench_world, atol=1e-9)
    for k in range(3):
        c, s = np.cos(q3[k, 2]), np.sin(q3[k, 2])
        rotated = np.array([[c, -s], [s, c]]) @ lc.wrench[k, :2]
        assert np.allclose(rotated, lp.wrench[k, :2], atol=1e-9)


def test_dae_judges_forward_error_by_the_samples_conditioning():
    """The human sine motion passes a near-singular pose (cond(M) ~ 3e11 at one sample):
    there the DAE's accelerations differ by ~4e-4 from round-off alone, which the check must
    allow; a wrong multiplier must still fail."""
    from helpers import TASKS

    from fictload.planning.task import load_task, task_models

    task = load_task(TASKS / "human_lever_pull.yaml")
    extended, original = task_models(task)
    t = np.linspace(0.0, task.duration, task.samples)
    q, v, a = sine_motion(original.lower, original.upper, task.duration)(t)
    verifier = Verifier(original, extended, task.loads)
    check = verifier.dae(q, v, a)
    assert check.passed, check.line()
    # The worst-conditioned sample it names is the one an independent CRBA finds.
    match = re.search(r"worst cond\(M\) (\S+) at sample (\d+)", check.detail)
    assert match, check.detail
    conds = []
    for qk in q:
        mass = pin.crba(original.model, original.model.createData(), qk)
        conds.append(np.linalg.cond(np.triu(mass) + np.triu(mass, 1).T))
    assert int(match.group(2)) == int(np.argmax(conds))
    assert float(match.group(1)) == pytest.approx(max(conds), rel=0.05)  # printed to 2 digits
    assert max(conds) > 1e11  # the near-singular pose the docstring is about

    torques = verifier.dyn1.torques

    def wrong_multiplier(Q, V, A):
        out = torques(Q, V, A).copy()
        out[:, extended.fictitious_indices[0]] *= 1.0 + 1e-6
        return out

    verifier.dyn1.torques = wrong_multiplier
    assert not verifier.dae(q, v, a).passed


def test_verify_motion_keeps_clear_of_singular_poses_and_replay_still_catches_errors():
    """The human shoulder locks at 90 degrees of abduction (cond(M) 3e11 on sine seed 0):
    the test motion avoids such poses, the replay passes on it, and a 1e-5 relative torque
    error at one joint still fails the replay on its finest intervals."""
    from helpers import TASKS

    from fictload.mechanics.verify import regular_sine_motion
    from fictload.planning.task import load_task, task_models

    task = load_task(TASKS / "human_lever_pull.yaml")
    extended, original = task_models(task)
    motion, seed, condition = regular_sine_motion(original, task.duration)
    assert seed > 0 and condition <= 1e7
    verifier = Verifier(original, extended, task.loads)
    check = verifier.replay(motion, task.duration)
    assert check.passed, check.line()

    torques = verifier.dyn0.torques

    def wrong(q, v, a):
        out = torques(q, v, a).copy()
        out[:, 5] *= 1.0 + 1e-5
        return out

    verifier.dyn0.torques = wrong
    failed = verifier.replay(motion, task.duration)
    assert not failed.passed and np.isfinite(failed.error), failed.line()
