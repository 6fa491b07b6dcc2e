"""Every oracle and check fails on a deliberately wrong input, just above its tolerance.

A check that passes on the right input proves little unless it is also seen to fail on a
wrong one: each of the Verifier's five checks (``fictload verify``), the Newton-Euler oracle
of the tests and the split-by-source balance are given an input wrong by a small relative
amount (1e-6 or less, three orders above round-off) and must report the failure.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pinocchio as pin
import pytest
from oracles import newton_euler, newton_euler_wrenches, wrench_in_frame

from fictload import ConstraintLoadSolver, ExternalLoad, model_from_table
from fictload.mechanics.verify import Verifier, embed, sine_motion
from fictload.models.bundled import PAPER_3R_FICTITIOUS, bundled_table

DURATION = 2.0


def pull(expressed_in: str, scale: float = 1.0) -> tuple[ExternalLoad, ...]:
    """A 50 N pull on link 3: world-fixed along -x, or fixed to the link (off its origin,
    with a moment), times ``scale``."""
    if expressed_in == "world":
        return (ExternalLoad("j3_link", force=(-50.0 * scale, 0.0, 0.0)),)
    return (ExternalLoad("j3_link", point=(-0.2, 0.05, 0.0), force=(-50.0 * scale, 10.0, 0.0),
                         moment=(0.0, 0.0, 3.0 * scale), expressed_in="local"),)


PULL = pull("world")


@pytest.fixture(scope="module")
def paper_3r():
    table = bundled_table("planar3r")
    original, extended = model_from_table(table), model_from_table(table, PAPER_3R_FICTITIOUS)
    motion = sine_motion(original.lower, original.upper, DURATION)
    return table, original, extended, motion


UNITS = {"torques": (1e-9, "relative"), "oracle": (1e-9, "relative"),
         "replay": (1e-6, "rad (max |q_replay - q|)"), "balance": (1e-9, "relative"),
         "dae": (1e-8, "relative")}
"""Each check's tolerance and what its error measures (the module docstring)."""


def _scaled_column(torques, column: int, factor: float):
    """``torques`` with one output column multiplied by ``factor``."""
    def wrong(q, v, a):
        out = torques(q, v, a).copy()
        out[:, column] *= factor
        return out
    return wrong


def _break(verifier: Verifier, check: str, expressed_in: str) -> None:
    """Make the one side that ``check`` compares wrong by a relative 1e-6 (1e-4 for the
    replay: its tolerance is an angle after intervals refined down to 12.5 ms, so a torque
    error of 1e-5 relative moves q by 4.2e-7 rad only, measured, and passes)."""
    ext = verifier.extended
    wrong = pull(expressed_in, 1.0 + 1e-6)
    if check == "torques":  # the extended model sees a slightly different pull
        verifier.dyn1 = Verifier(verifier.original, ext, wrong).dyn1
    elif check in ("oracle", "balance"):  # constraint loads computed under the wrong pull
        verifier.loads1 = ConstraintLoadSolver(ext, wrong)
    elif check == "replay":  # joint 2's torque off by 1e-4 relative
        verifier.dyn0.torques = _scaled_column(verifier.dyn0.torques, 1, 1.0 + 1e-4)
    elif check == "dae":  # one multiplier off by 1e-6 relative
        verifier.dyn1.torques = _scaled_column(verifier.dyn1.torques,
                                               int(ext.fictitious_indices[0]), 1.0 + 1e-6)


@pytest.mark.parametrize("expressed_in", ["world", "local"])
@pytest.mark.parametrize("check", ["torques", "oracle", "replay", "balance", "dae"])
def test_each_verifier_check_passes_right_and_fails_slightly_wrong(paper_3r, check,
                                                                   expressed_in):
    _, original, extended, motion = paper_3r
    loads = pull(expressed_in)
    t = np.linspace(0.0, DURATION, 9)
    q, v, a = motion(t)

    def run(verifier: Verifier):
        if check == "replay":
            return verifier.replay(motion, DURATION)
        return getattr(verifier, check)(q, v, a)

    right = run(Verifier(original, extended, loads))
    assert right.passed and right.error <= right.tolerance, right.line()
    assert (right.tolerance, right.unit) == UNITS[check]
    assert right.line().startswith(f"PASS {check:<8} {right.error:9.2e} <= "
                                   f"{right.tolerance:.0e} {right.unit}: ")
    verifier = Verifier(original, extended, loads)
    _break(verifier, check, expressed_in)
    wrong = run(verifier)
    assert wrong.name == check
    assert not wrong.passed and wrong.error > wrong.tolerance, wrong.line()
    assert wrong.line().startswith(f"FAIL {check}")
    # The others compare sides that were not touched: they still pass (the check that
    # failed is the one that looks at the wrong quantity, not a side effect).
    if check in ("torques", "oracle"):
        other = {"torques": "oracle", "oracle": "torques"}[check]
        assert getattr(verifier, other)(q, v, a).passed


def test_newton_euler_oracle_detects_a_one_per_mille_mass_error(paper_3r):
    """The tests' own inverse-dynamics oracle agrees with Pinocchio to 1e-12 and no longer
    does when one link's mass is off by 0.1 %."""
    table, original, _, motion = paper_3r
    q, v, a = motion(np.linspace(0.0, DURATION, 5))
    from fictload.mechanics.dynamics import InverseDynamics

    pin_tau = InverseDynamics(original.model).torques(q, v, a)
    good = np.array([newton_euler(table, *x) for x in zip(q, v, a, strict=True)])
    assert np.abs(good - pin_tau).max() <= 1e-12 * np.abs(pin_tau).max()
    heavier = dataclasses.replace(table, joints=(
        *table.joints[:2], dataclasses.replace(table.joints[2], mass=10.01)))
    bad = np.array([newton_euler(heavier, *x) for x in zip(q, v, a, strict=True)])
    assert np.abs(bad - pin_tau).max() > 1e-5 * np.abs(pin_tau).max()


def test_constraint_load_oracle_detects_a_wrong_load(paper_3r):
    """Newton-Euler's transmitted wrench across joint 3 equals the fictitious joints' loads;
    the same comparison fails for loads computed under a stray 1e-3 N pull (1e-6 of the
    loads)."""
    table, _, extended, motion = paper_3r
    q, v, a = motion(np.linspace(0.0, DURATION, 5))
    gravity_only = ConstraintLoadSolver(extended).solve(
        embed(extended, q), embed(extended, v), embed(extended, a))["j3"]
    stray = [ExternalLoad("j3_link", force=(-1e-3, 0.0, 0.0))]
    wrong = ConstraintLoadSolver(extended, stray).solve(
        embed(extended, q), embed(extended, v), embed(extended, a))["j3"]
    for k in range(len(q)):
        wrench = newton_euler_wrenches(table, q[k], v[k], a[k])[2]
        force, _ = wrench_in_frame(wrench, gravity_only.frames[k])
        scale = np.abs(force).max()
        assert np.abs(gravity_only.values[k] - force[:2]).max() <= 1e-10 * scale
        assert np.abs(wrong.values[k] - force[:2]).max() > 1e-7 * scale


def test_source_split_balance_detects_a_missing_part(paper_3r):
    """The split by source (gravity, external, inertial) sums to the wrench to 1e-12; with
    one part dropped it does not."""
    _, _, extended, motion = paper_3r
    q, v, a = motion(np.linspace(0.0, DURATION, 5))
    loads = ConstraintLoadSolver(extended, PULL).solve(
        embed(extended, q), embed(extended, v), embed(extended, a))["j3"]
    total = sum(loads.by_source.values())
    scale = np.abs(loads.wrench).max()
    assert np.abs(total - loads.wrench).max() <= 1e-12 * scale
    for dropped in loads.by_source:
        partial = sum(w for name, w in loads.by_source.items() if name != dropped)
        assert np.abs(partial - loads.wrench).max() > 1e-6 * scale, dropped


def test_verifier_refuses_models_with_different_real_joints(paper_3r):
    _, original, _, _ = paper_3r
    two = model_from_table(dataclasses.replace(bundled_table("planar3r"),
                                               joints=bundled_table("planar3r").joints[:2]))
    with pytest.raises(ValueError, match="different real joints"):
        Verifier(original, two)


def test_dae_fails_where_a_joint_moves_no_inertia():
    """A last link without mass or inertia: the real mass matrix is singular, forward
    dynamics undefined, and the DAE check says so at the first sample."""
    table = bundled_table("planar3r")
    massless = dataclasses.replace(table, joints=(*table.joints[:2], dataclasses.replace(
        table.joints[2], mass=0.0, inertia=np.zeros((3, 3)))))
    original = model_from_table(massless)
    extended = model_from_table(massless, PAPER_3R_FICTITIOUS)
    q, v, a = sine_motion(original.lower, original.upper, DURATION)(np.linspace(0, 2, 3))
    check = Verifier(original, extended).dae(q, v, a)
    assert not check.passed and check.error == float("inf")
    assert "mass matrix singular in the real joints at sample 0" in check.detail


def test_replay_stops_at_its_evaluation_budget(paper_3r, monkeypatch):
    import fictload.mechanics.verify as verify

    _, original, extended, motion = paper_3r
    monkeypatch.setattr(verify, "REPLAY_EVALUATIONS", 50)
    check = Verifier(original, extended, PULL).replay(motion, DURATION)
    assert not check.passed and check.error == float("inf")
    assert check.detail.startswith("stopped after 50 evaluations on [0, 0.1] s")


def test_passing_details_report_the_measured_quantities(paper_3r):
    """The detail lines report what was measured: the DAE's residuals at round-off, the
    replay's evaluation count (its budget is 100 000)."""
    _, original, extended, motion = paper_3r
    q, v, a = motion(np.linspace(0.0, DURATION, 5))
    verifier = Verifier(original, extended, PULL)
    dae = verifier.dae(q, v, a)
    found = re.search(r"max \|q'' error\| (\S+), max \|lambda \+ tau_fict\| (\S+);", dae.detail)
    assert found, dae.detail
    assert float(found.group(1)) < 1e-8 and float(found.group(2)) < 1e-8
    replay = verifier.replay(motion, DURATION)
    evaluations = int(re.search(r"; (\d+) evaluations$", replay.detail).group(1))
    assert 20 * 10 < evaluations < 100_000, replay.detail


def test_regular_sine_motion_reports_its_seed_and_condition(paper_3r):
    """The condition number it returns is the largest cond(M) over its samples (an
    independent CRBA), and the motion is the seed's sine motion."""
    from fictload.mechanics.verify import regular_sine_motion

    _, original, _, _ = paper_3r
    motion, seed, condition = regular_sine_motion(original, DURATION)
    t = np.linspace(0.0, DURATION, 201)  # its default samples
    q = motion(t)[0]
    conds = []
    for qk in q:
        mass = pin.crba(original.model, original.model.createData(), qk)
        conds.append(np.linalg.cond(np.triu(mass) + np.triu(mass, 1).T))
    assert condition == pytest.approx(max(conds), rel=1e-9) and condition > 1.0
    np.testing.assert_array_equal(q, sine_motion(original.lower, original.upper, DURATION,
                                                 seed)(t)[0])
