"""Task files: validation errors name the file and field; the CLI exits 2 on bad tasks."""

from pathlib import Path

import pytest
import yaml
from helpers import ROOT

from fictload import TaskError, load_task
from fictload.cli import main

TASK = ROOT / "fictload" / "tasks" / "planar3r_pull_1N.yaml"


def write(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(TASK.read_text())
    data["model"] = str(ROOT / "fictload" / "models" / "planar3r.yaml")
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_bundled_task_loads():
    task = load_task(TASK)
    assert task.duration == 2.0 and task.samples == 41 and task.control_points == 13
    assert task.path.timing == "quintic" and task.path.tolerance == 1e-3
    assert task.loads[0].force == (-1.0, 0.0, 0.0)


@pytest.mark.parametrize("changes, needle", [
    ({"duration": None}, "field 'duration': required"),
    ({"duration": -1}, "positive"),
    ({"samples": "many"}, "field 'samples'"),
    ({"durration": 2.0}, "did you mean 'duration'"),
    ({"quadrature": "simpson", "samples": 40}, "odd number"),
    ({"cost": "power"}, "field 'cost'"),
    ({"path": {"type": "line", "from": [0, 0, 0]}}, "path.to"),
    ({"path": {"type": "spiral"}}, "path.type"),
    ({"loads": [{"force": [1, 0, 0]}]}, "loads[0].link"),
    ({"loads": [{"link": "j3_link", "force": [1, 0]}]}, "loads[0].force"),
    ({"model": "nowhere.yaml"}, "file not found"),
    ({"fictitious": [{"at": "j3", "components": ["fw"]}]}, "unknown component 'fw'"),
    ({"spline": {"degree": 3, "control_points": 2}}, "spline.control_points"),
])
def test_task_errors(tmp_path, changes, needle):
    with pytest.raises(TaskError) as info:
        load_task(write(tmp_path, **changes))
    assert needle in str(info.value)
    assert str(tmp_path / "task.yaml") in str(info.value)


@pytest.mark.parametrize("changes, needle", [
    ({"end_effector": {"link": "j4_link"}}, "no link or frame 'j4_link'"),
    ({"loads": [{"link": "hand", "force": [1, 0, 0]}]}, "loads[0].link"),
    ({"path": {"type": "line", "from": [2.6, 0.866, 0], "to": [4.0, 0.0, 0]}},
     "out of reach"),
    ({"torque_limits": [1, 2]}, "2 values for 3 real joints"),
    ({"torque_limits": {"j9": 100}}, "no joint 'j9'"),
    ({"initial_guess": {"start": [0, 0], "end": [0, 0, 0]}}, "initial_guess.start"),
    ({"constraint_load_limits": {"j3": {"force": 10}}}, "needs fictitious joints"),
])
def test_plan_bad_task_exit_2(tmp_path, capsys, changes, needle):
    out = tmp_path / "out"
    code = main(["plan", str(write(tmp_path, **changes)), "-o", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and needle in err
    assert not out.exists()


def test_check_reports_paper_infeasibility(tmp_path, capsys):
    task = write(tmp_path, loads=[{"link": "j3_link", "force": [-10000, 0, 0]}], samples=11)
    code = main(["check", str(task), "--quiet"])
    out = capsys.readouterr().out
    assert code == 1
    # `check` is the static screen: it flags, the dynamic certificate (plan) decides
    assert "static screen flags" in out and "joint j1" in out and "t = 2 s" in out
    # about 1 % over joint 1's limit near the end of the path (the paper's case)
    percent = float(out.split("needs ")[1].split(" %")[0])
    assert 0.8 < percent < 1.2
