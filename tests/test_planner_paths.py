"""The planner's verdicts when its solver breaks down: the restart from a phase-1 motion,
``error`` with "(not optimal)" at a feasible last iterate, and "unclassified" when neither
the solver nor phase-1 settles the task.

The breakdown is injected (the SQP's result on the task's full solve replaced by one
1-iteration step reported as ``error``), the rest is real: the transcription, phase-1
(SLSQP) and the restarted solve. Everything is observed through :func:`fictload.plan`,
its result and its progress lines.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import TASKS

from fictload import load_task, plan
from fictload.planning import nlp
from fictload.solvers.problem import SQPOptions

CAP = 137  # the task's own cap: only its full solves are broken, not phase-1's (300)
FAR_GUESS = {"start": (0.0, 0.5, 0.5), "end": (1.0, 0.5, 0.5)}


def task():
    base = load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(samples=11,
                                                                     initial_guess=FAR_GUESS)
    return base.with_changes(solver=dataclasses.replace(base.solver, name="sqp", max_iter=CAP))


def break_full_solves(monkeypatch, times: int, where: str = "start"):
    """The next ``times`` full SQP solves end in ``error``: after one real iteration
    (``where="start"``, far from feasible from the far guess), at the real solve's end
    (``"end"``), or one iteration then 0.3 rad off in every control point (``"away"``)."""
    real = nlp.solve_sqp
    calls = {"broken": 0, "all": 0}

    def solver(problem, x0, options: SQPOptions):
        calls["all"] += 1
        if options.max_iter != CAP or calls["broken"] >= times:
            return real(problem, x0, options)
        calls["broken"] += 1
        capped = dataclasses.replace(options, max_iter=1) if where != "end" else options
        result = real(problem, x0, capped)
        x = result.x + 0.3 if where == "away" else result.x
        return dataclasses.replace(result, x=x, status="error", message="injected breakdown")

    monkeypatch.setattr(nlp, "solve_sqp", solver)
    return calls


def test_a_breakdown_far_from_feasible_restarts_from_the_phase1_motion(monkeypatch):
    calls = break_full_solves(monkeypatch, times=1)
    lines: list[str] = []
    result = plan(task(), progress=lines.append, check_first=False)
    assert calls == {"broken": 1, "all": 2}
    assert any(line.endswith("injected breakdown; restarting from the phase-1 motion")
               for line in lines), lines[-5:]
    assert result.status == "optimal", result.message
    # The verdict stage's evidence: the phase-1 that found the motion it restarted from.
    assert any(a.result.feasible for a in result.attempts), result.attempts
    # The broken solve's one iteration counts toward the total.
    assert result.iterations == 1 + result.solution.iterations
    assert max(v["max"] for v in result.violations.values()) <= 10 * task().solver.feasibility


def test_a_breakdown_at_a_feasible_point_is_error_not_optimal(monkeypatch):
    break_full_solves(monkeypatch, times=1, where="end")
    result = plan(task(), check_first=False)
    assert result.status == "error"
    assert result.message == ("sqp: injected breakdown; the last iterate meets every "
                              "constraint (not optimal)")
    assert result.phase1 is None  # nothing to classify: the iterate is feasible


def test_breakdowns_phase1_cannot_classify_are_unclassified(monkeypatch):
    break_full_solves(monkeypatch, times=2, where="away")
    result = plan(task(), check_first=False)
    assert result.status == "error"
    worst = max(v["max"] for v in result.violations.values())
    assert worst > 10 * task().solver.feasibility
    assert result.message.startswith(f"sqp: injected breakdown; stopped with violation "
                                     f"{worst:.3g}, unclassified: ")
    # The phase-1 motion was feasible (so no certificate), which the message reports.
    assert result.phase1 is not None and result.phase1.feasible
    assert result.phase1.message() in result.message
    assert result.iterations == 2


@pytest.mark.parametrize("where", ["start", "end", "away"])
def test_a_broken_solve_never_reports_optimal(monkeypatch, where):
    """Whatever the last iterate, a solver's ``error`` is never turned into ``optimal``
    without a solve that reports it."""
    break_full_solves(monkeypatch, times=10, where=where)
    result = plan(task(), check_first=False)
    assert result.status == "error"
    assert np.isfinite(result.cost)
