"""The benchmark modules behind scripts/bench_*.py: records and tables (no timing asserts)."""

from __future__ import annotations

import json

from fictload.benchmarks import planner, record


def test_record_header_names_date_commit_machine_and_versions(tmp_path):
    head = record.header()
    assert {"date", "commit", "dirty", "machine", "versions"} <= set(head)
    assert head["machine"]["cores"] >= 1 and head["machine"]["cpu"]
    assert "numpy" in head["versions"] and "proxsuite" in head["versions"]
    json_path, md_path = record.write("probe", {**head, "x": 1.5}, "# probe", tmp_path)
    assert json.loads(json_path.read_text())["x"] == 1.5
    assert md_path.read_text() == "# probe\n"


def test_planner_markdown_shows_ratios_to_ipopt_and_the_end_to_end_split():
    entry = {"status": "optimal", "iterations": 13, "cost": 2.0, "solve_s": 0.2,
             "solve_cpu_s": 0.1, "setup_s": 0.5, "n": 39, "ratio_to_ipopt": 0.5}
    data = {**record.header(), "ipopt_max_iter": 3000,
            "cases": {"3R 1 N": {"sqp": entry, "ipopt": {**entry, "ratio_to_ipopt": 1.0}}},
            "end_to_end": {"3R 1 N": {"status": "optimal", "total_s": 3.0, "import_s": 1.0,
                                      "setup_s": 1.5, "solve_s": 0.2, "seed_solve_s": 0.1,
                                      "rest_s": 0.3}},
            "under_load": {}}
    text = planner.markdown(data)
    assert "| 3R 1 N | 39 | sqp | optimal | 13 | 2 | – | 0.200 | 0.100 | 0.50 | – | 0.50 | – |" \
        in text
    assert "| 3R 1 N | optimal | 3.00 | 1.00 | 1.50 | 0.20 | 0.10 | 0.30 |" in text


def test_import_seconds_sums_top_level_imports_only():
    stderr = ("import time: self [us] | cumulative | imported package\n"
              "import time:       100 |        100 |   child\n"
              "import time:       200 |        300 | parent\n"
              "import time:        50 |         50 | other\n")
    assert abs(planner._import_seconds(stderr) - 350e-6) < 1e-12


def test_planar_chain_task_plans_on_the_chain(tmp_path):
    """The 4-link task plans to an optimum on the 4-link chain, its tip on the 3R task's
    path (checked with Pinocchio at every sample) and no torque limit in play."""
    import numpy as np
    import pinocchio as pin

    from fictload import plan

    task = planner.planar_chain_task(4, tmp_path).with_changes(samples=11)
    assert task.end_effector == "j4_link" and task.torque_limits is None
    result = plan(task, solver="sqp", check_first=False)
    assert result.status == "optimal", result.message
    model = result.robot.model
    assert model.nv == 4
    data, frame = model.createData(), model.getFrameId("j4_link")
    times = np.linspace(0.0, task.duration, task.samples)
    for q, point in zip(result.motion(times)[0], task.path.at(times / task.duration),
                        strict=True):
        pin.framesForwardKinematics(model, data, q)
        assert np.linalg.norm(data.oMf[frame].translation - point) <= task.path.tolerance * (
            1 + 1e-6)


def test_solve_case_runs_a_solver_from_the_common_start():
    from fictload import load_task

    task = load_task(planner.TASKS / "planar3r_pull_10kN_j1_8700.yaml")
    out = planner.solve_case(task, planner.SOLVERS[:1], 1, 100, progress=lambda _: None)
    assert out["sqp"]["status"] == "optimal" and out["sqp"]["n"] == 39
    assert out["sqp"]["ratio_to_ipopt"] is None  # no IPOPT run to compare with
