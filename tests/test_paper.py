"""fictload.paper: the reproduction's bisection, tables and verification on real small runs."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import TASKS

from fictload import load_task, plan
from fictload.mechanics.verify import Check
from fictload.paper import (
    Case,
    Reproduction,
    _with_pull,
    largest_feasible_pull,
    summary_table,
    table4,
    verify_result,
)
from fictload.planning.planner import analyse, effort_limits
from fictload.planning.task import task_models


def cheap(name: str):
    return load_task(TASKS / name).with_changes(samples=11)


@pytest.fixture(scope="module")
def small_runs():
    pull = plan(cheap("planar3r_pull_1N_fict.yaml"), solver="sqp")
    # The infeasible row's formatting only needs a verdict without a cost.
    stated = dataclasses.replace(pull, status="infeasible", cost=float("nan"))
    return pull, stated


def test_largest_feasible_pull_brackets_the_static_limit():
    task = cheap("planar3r_pull_10kN.yaml")
    lines: list[str] = []
    largest = largest_feasible_pull(task, low=9000.0, high=10000.0, tolerance=20.0,
                                    progress=lines.append)
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    # The bisection's invariant, checked with the screen itself: feasible at the answer,
    # flagged one tolerance above it.
    assert analyse(_with_pull(task, largest), robot, effort).feasible
    assert not analyse(_with_pull(task, largest + 20.0), robot, effort).feasible
    assert 9500.0 < largest < 10000.0  # 10 kN is about 1 % over joint 1's limit
    assert len(lines) >= int(np.log2(1000 / 20)) and all("bisection:" in x for x in lines)


def test_largest_feasible_pull_is_nan_when_even_the_lower_end_is_flagged():
    task = cheap("planar3r_pull_10kN.yaml")
    assert np.isnan(largest_feasible_pull(task, low=20000.0, high=30000.0))


def test_summary_table_formats_real_runs(small_runs):
    pull, stated = small_runs
    assert pull.status == "optimal" and stated.status == "infeasible"
    checks = tuple(verify_result(pull))
    assert checks and all(c.passed for c in checks), [c.line() for c in checks]
    failing = (Check("replay", False, 1.0, 1e-6, "relative", "made to fail"),)
    reproduction = Reproduction(cases=[Case("pull 1 N + fict", pull, Path("a"), checks),
                                       Case("pull 10 kN as stated", stated, Path("b")),
                                       Case("broken", pull, Path("c"), failing)])
    lines = summary_table(reproduction).splitlines()
    assert lines[0] == "| case | status | cost | iterations | solve time [s] | checks |"
    assert len(lines) == 2 + 3
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    assert cells[0][:4] == ["pull 1 N + fict", "optimal", f"{pull.cost:.6g}",
                            str(pull.iterations)]
    assert float(cells[0][4]) == pytest.approx(pull.wall_time, abs=0.006)
    assert cells[0][5] == "all pass"
    assert cells[1][1:3] == ["infeasible", "-"] and cells[1][5] == "-"
    assert cells[2][5] == "FAIL: replay"


def test_table4_splits_the_constraint_loads_by_source(small_runs):
    pull, _ = small_runs
    text = table4(pull, "j3", 0.5).splitlines()
    assert text[0].startswith("constraint loads at j3") and "t = 0.5 s" in text[0]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in text[3:]]
    assert [r[0].split()[0] for r in rows] == ["fx", "fy"]
    for row in rows:
        total, external, gravity, inertial = (float(v) for v in row[1:])
        assert total == pytest.approx(external + gravity + inertial, abs=0.02)
    # Independently: the totals are the constraint loads at t = 0.5 s.
    values = pull.constraint_loads(np.array([0.5]))["j3"].values[0]
    assert [float(r[1]) for r in rows] == pytest.approx(values, abs=0.006)
