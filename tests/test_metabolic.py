"""The metabolic cost's second-order model (eq. 12, smoothed |.|): the majorizing parabolas
in the SQP's convex Hessian part, the exact Hessian kept, and the bundled human task."""

import dataclasses

import numpy as np
import pytest
from helpers import TASKS
from test_transcription import transcription

from fictload.planning.continuation import MIN_BUDGET, STAGES, continued, solve_continued
from fictload.planning.costs import (
    metabolic_curvature,
    smooth_abs,
    smooth_abs_curvature,
    smooth_abs_majorizer,
)
from fictload.planning.guess import fit_control_points
from fictload.planning.planner import plan


@pytest.mark.parametrize("s", [1e-2, 1.0])
def test_majorizer_touches_and_lies_above_the_smoothed_abs(s):
    x = np.linspace(-50, 50, 201)[:, None] * s
    step = np.linspace(-80, 80, 161)[None, :] * s
    value, slope = smooth_abs(x, s)
    model = value + slope * step + 0.5 * smooth_abs_majorizer(x, s) * step**2
    assert np.all(model >= smooth_abs(x + step, s)[0] - 1e-12 * (1 + np.abs(model)))
    # Exact at the kink, larger (by (x^2 + s^2) / s^2) away from it.
    assert smooth_abs_majorizer(np.zeros(1), s)[0] == pytest.approx(1 / s)
    ratio = smooth_abs_majorizer(x, s) / smooth_abs_curvature(x, s)
    assert np.allclose(ratio, (x**2 + s**2) / s**2)
    # A step to the model's minimum from far off lands on the kink; an exact Newton step
    # overshoots it by ~x^2 / s^2.
    far = np.array([30 * s])
    landed = far - smooth_abs(far, s)[1] / smooth_abs_majorizer(far, s)
    newton = far - smooth_abs(far, s)[1] / smooth_abs_curvature(far, s)
    assert abs(landed[0]) < 1e-12 and newton[0] < -800 * s


def test_cost_factor_holds_the_majorizer_and_the_hessian_stays_exact():
    """L'L exceeds the exact convex part of the smoothed terms by a positive semidefinite
    matrix, and second_order takes that difference back out (the exactness of
    L'L + second_order against finite differences is test_transcription's)."""
    tr = transcription("metabolic")
    x = np.random.default_rng(2).normal(size=tr.n) * 0.3
    e = tr.evaluate(x)
    real = tr.real
    dpower, dtau = tr._metabolic_jacobians(e)
    exact_p, _, exact_tau = metabolic_curvature(e.tau[:, real], e.v[:, real],
                                                tr.maintenance_heat(),
                                                tr.task.metabolic.smoothing)
    w = tr.weights[:, None]
    convex = (np.einsum("kj,kjn,kjm->nm", w * exact_p, dpower, dpower)
              + np.einsum("kj,kjn,kjm->nm", w * exact_tau, dtau, dtau))
    factor = tr.cost_factor(x)
    excess = factor.T @ factor - convex
    assert np.linalg.eigvalsh(excess).min() >= -1e-9 * np.abs(excess).max()
    assert np.abs(excess).max() > 1e-3 * np.abs(convex).max()  # not the exact part


def test_continuation_runs_its_stages_within_the_cap_and_ends_on_the_tasks_smoothing():
    tr = transcription("metabolic")
    task = tr.task
    x0 = tr.vector(fit_control_points(tr, np.tile(
        np.linspace(0.0, 0.3, len(tr.times))[:, None], (1, tr.nv))))
    options = dataclasses.replace(task.solver, name="sqp", max_iter=60)
    assert continued(tr, "sqp", options)
    assert not continued(tr, "slsqp", options)
    assert not continued(tr, "sqp", dataclasses.replace(options, max_iter=MIN_BUDGET - 1))
    assert not continued(transcription("energy"), "sqp", options)
    result, history = solve_continued(tr, x0, "sqp", options)
    assert "smoothing continuation" in result.message
    assert f"s = {STAGES[0] * task.metabolic.smoothing:g}" in result.message
    assert result.iterations <= options.max_iter
    numbers = [record["iteration"] for record in history]
    assert numbers == sorted(numbers) and numbers[-1] == result.iterations
    # The last stage is the task as stated: its cost at its own smoothing.
    assert result.f == pytest.approx(tr.objective(result.x)[0], rel=1e-12)


@pytest.fixture(scope="module")
def human_metabolic():
    """The bundled task planned with the SQP (~80 s CPU)."""
    return plan(TASKS / "human_lever_pull.yaml", solver="sqp")


@pytest.mark.slow
def test_human_metabolic_plan_reaches_the_best_known_cost_within_its_cap(human_metabolic):
    """At most 200.5 J (an independent IPOPT solve with lifted |.| terms converged to
    199.75), feasible, within the task's cap (measured: 199.80 after 200 iterations)."""
    result = human_metabolic
    assert result.iterations <= result.task.solver.max_iter
    assert result.cost <= 200.5
    assert max(v["max"] for v in result.violations.values()) <= 10 * result.task.solver.feasibility


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="known limitation: KKT residual 1.5e-3 after the task's "
                   "200 iterations (measured), so iteration_limit, not optimal "
                   "(fictload.planning.continuation)")
def test_human_metabolic_plan_is_optimal_within_its_cap(human_metabolic):
    assert human_metabolic.status == "optimal", human_metabolic.message
