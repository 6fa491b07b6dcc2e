"""Tests written against the mutants that survived the second measurement (scripts/mutation,
benchmarks/mutation.md, 2026-12-18 afternoon): each pins a requirement the suite left open."""

from __future__ import annotations

import re

import numpy as np
import pytest

from fictload import ExtensionError, ExternalLoad, model_from_table
from fictload.mechanics.verify import Verifier, sine_motion
from fictload.models.bundled import PAPER_3R_FICTITIOUS, bundled_table
from fictload.robot.dh import DHJoint, DHTable
from fictload.robot.fictitious import FictitiousRequest, extend


@pytest.mark.parametrize(("duration", "samples"), [(2.0, 5), (0.5, 3)])
def test_verifier_run_samples_the_whole_motion_from_time_zero(duration, samples):
    """``Verifier.run``: its checks on ``samples`` uniform times over [0, duration] (the
    start of the motion, where a planned motion is pinned to its first path point, is
    one of them), and the replay over the same duration."""
    table = bundled_table("planar3r")
    original = model_from_table(table)
    extended = model_from_table(table, PAPER_3R_FICTITIOUS)
    motion = sine_motion(original.lower, original.upper, duration)
    asked: list[np.ndarray] = []

    def recorded(t):
        asked.append(np.array(t, dtype=float, copy=True))
        return motion(t)

    verifier = Verifier(original, extended, (ExternalLoad("j3_link", force=(-50.0, 0, 0)),))
    checks = verifier.run(recorded, duration, samples=samples, replay=False)
    assert [c.name for c in checks] == ["torques", "oracle", "balance", "dae"]
    assert all(c.passed for c in checks), checks
    assert len(asked) == 1
    np.testing.assert_array_equal(asked[0], np.linspace(0.0, duration, samples))
    assert asked[0][0] == 0.0 and asked[0][-1] == duration
    assert f"over {samples} samples" in checks[0].detail


def test_a_failed_replay_says_by_how_much_and_on_which_interval():
    """The replay's failure line: the measured angle error and the interval it was
    measured on (the shortest tried), the same number as the check's error."""
    table = bundled_table("planar3r")
    original = model_from_table(table)
    extended = model_from_table(table, PAPER_3R_FICTITIOUS)
    motion = sine_motion(original.lower, original.upper, 2.0)
    verifier = Verifier(original, extended, (ExternalLoad("j3_link", force=(-50.0, 0, 0)),))
    right = verifier.dyn0.torques

    def wrong(q, v, a):  # joint 2's torque off by 1e-3 relative
        out = right(q, v, a).copy()
        out[:, 1] *= 1.0 + 1e-3
        return out

    verifier.dyn0.torques = wrong
    check = verifier.replay(motion, 2.0)
    assert not check.passed and check.error > 1e-6
    found = re.fullmatch(r"max \|q_replay - q\| (\S+) rad on \[0, (\S+)\] s, the shortest "
                         r"interval tried", check.detail)
    assert found, check.detail
    assert float(found.group(1)) == pytest.approx(check.error, rel=1e-2)
    # The first of the 20 intervals (0.1 s), halved down to where the check gives up.
    assert 0.0 < float(found.group(2)) < 0.1
    assert check.detail in check.line()


MODIFIED = DHTable(name="m", convention="modified", joints=(
    DHJoint("r", a=0.5, alpha=0.3), DHJoint("p", type="prismatic", d=0.2, a=0.1, lower=-1,
                                            upper=1)))


@pytest.mark.parametrize(("table", "asked", "reason"), [
    (bundled_table("planar3r"), FictitiousRequest("j2", ("fx", "fy"), "parent"),
     "in standard DH the first inserted row turns about / slides along z_(i-1), which is "
     "the joint axis itself, so on the parent side the set must include fz"),
    (bundled_table("planar3r"), FictitiousRequest("j2", ("fx", "mx"), "child"),
     "in standard DH the last row of the group must end at DH frame {i}, whose x axis (x of "
     "the reporting frame) has to be perpendicular to that row's axis, so the set must "
     "include a component along y or z"),
    (MODIFIED, FictitiousRequest("r", ("fx",), "child"),
     "in modified DH the last row of the group ends at frame {i}, whose z axis is the joint "
     "axis, so on the child side the set must include fz"),
    (MODIFIED, FictitiousRequest("p", ("fx",), "parent"),
     "in modified DH the first inserted row starts at frame {i-1}: its axis must be "
     "perpendicular to x_(i-1) and, unless d_i = 0, along the joint axis; include mz"),
], ids=["standard-parent", "standard-child", "modified-child", "modified-parent"])
def test_each_refusal_gives_the_reason_of_its_convention_and_side(table, asked, reason):
    """A request pure DH rows cannot realise is refused with the reason that belongs to
    its table's convention and its side (four different geometric facts)."""
    with pytest.raises(ExtensionError) as refused:
        extend(table, [asked])
    message = str(refused.value)
    assert f"on the {asked.frame} side of {table.convention}-DH" in message
    assert f": {reason}; requests that work: " in message, message


# Survivors of the third measurement (after the solver and phase-1 merges).


def test_slsqp_reports_the_multiplier_of_an_active_upper_bound():
    """min (x0 - 2)^2 + x1^2 with x0 <= 1: the optimum (1, 0) sits on the bound, whose
    multiplier is the pull of the cost, 2 (> 0 at an upper bound), and the result reports
    it (SciPy returns no bound multipliers: they are recovered)."""
    from fictload import solve_slsqp
    from fictload.solvers.problem import NLPProblem

    def cost(x: np.ndarray) -> tuple[float, np.ndarray]:
        return float((x[0] - 2.0) ** 2 + x[1] ** 2), np.array([2.0 * (x[0] - 2.0), 2.0 * x[1]])

    problem = NLPProblem(n=2, objective=cost, lb=np.array([-np.inf, -np.inf]),
                         ub=np.array([1.0, np.inf]))
    result = solve_slsqp(problem, np.array([0.0, 0.5]))
    assert result.status == "optimal", result.message
    np.testing.assert_allclose(result.x, [1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(result.multipliers.box, [2.0, 0.0], atol=1e-6)
    assert result.kkt_residual <= 1e-6


@pytest.mark.parametrize(("starts", "near"), [(1, "near the explored one meets"),
                                              (3, "near the explored ones meets")])
def test_a_certificate_names_its_starts_in_the_right_number(starts, near):
    """One start: "the explored one"; several: "the explored ones" — the message says how
    local the claim is."""
    from fictload.planning.feasibility import Phase1Result

    result = Phase1Result(value=0.5, converged=True, tolerance=1e-5, x=np.zeros(3),
                          binding=(), excess={"torque j1": 0.5}, iterations=10,
                          wall_time=0.1, solver_message="slsqp: converged", starts=starts)
    assert result.certified
    assert near in result.message()
