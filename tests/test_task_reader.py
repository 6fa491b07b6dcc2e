"""The task reader: defaults written once (the dataclasses), typed fields checked strictly."""

from dataclasses import fields

import pytest
import yaml
from helpers import ROOT

from fictload import Task, TaskError, load_task, task_from_dict
from fictload.planning.task import MetabolicCost, Path3D, SolverOptions

MODEL = ROOT / "fictload" / "models" / "planar3r.yaml"


def test_a_minimal_task_gets_exactly_the_dataclass_defaults():
    task = task_from_dict({"model": str(MODEL), "duration": 2.0})
    reference = Task(model=MODEL.resolve(), duration=2.0)
    for spec in fields(Task):
        if spec.name in ("source", "metabolic", "solver"):
            continue
        assert getattr(task, spec.name) == getattr(reference, spec.name), spec.name
    assert task.solver == SolverOptions()
    assert task.metabolic == MetabolicCost()


def test_nested_defaults_come_from_their_dataclasses():
    task = task_from_dict({"model": str(MODEL), "duration": 1.0,
                           "end_effector": {"link": "j3_link"},
                           "path": {"from": [1, 0, 0], "to": [2, 0, 0]},
                           "orientation": {"direction": [0, 0, 2]},
                           "cost": {"type": "metabolic"}, "solver": {"name": "sqp"}})
    assert task.path.timing == Path3D.timing and task.path.tolerance == Path3D.tolerance
    assert task.orientation.axis == "z" and task.orientation.tolerance == 0.01
    assert task.orientation.direction == (0.0, 0.0, 1.0)
    assert task.metabolic == MetabolicCost()
    assert task.solver.max_iter == SolverOptions.max_iter


@pytest.mark.parametrize("value", ["no", "yes", "false", 0, 1, None, [True]])
def test_rest_to_rest_must_be_a_boolean(tmp_path, value):
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump({"model": str(MODEL), "duration": 2.0,
                                    "rest_to_rest": value}))
    with pytest.raises(TaskError) as info:
        load_task(path)
    message = str(info.value)
    assert message.startswith(f"{path}: field 'rest_to_rest': expected true or false")
    assert repr(value) in message


@pytest.mark.parametrize("value", [False, True])
def test_rest_to_rest_booleans_are_kept(value):
    task = task_from_dict({"model": str(MODEL), "duration": 2.0, "rest_to_rest": value})
    assert task.rest_to_rest is value


def test_description_must_be_text():
    with pytest.raises(TaskError, match=r"field 'description': expected text"):
        task_from_dict({"model": str(MODEL), "duration": 2.0, "description": [1, 2]})


@pytest.mark.parametrize("others, expected", [("model", "model"), ("none", None),
                                              ([1, 2, 3], [1.0, 2.0, 3.0]),
                                              ({"j2": 7}, {"j2": 7.0})])
def test_torque_curves_with_other_limits(others, expected):
    task = task_from_dict({"model": str(MODEL), "duration": 1.0, "torque_limits": {
        "curves": {"j1": {"stall": 10, "speed": 2}}, "others": others}})
    assert task.torque_limits == expected and task.torque_curves["j1"].stall == 10.0


@pytest.mark.parametrize("others", ["huge", True, {"curves": {}}, [1, "x"]])
def test_torque_curves_bad_other_limits(others):
    with pytest.raises(TaskError, match=r"field 'torque_limits\.others"):
        task_from_dict({"model": str(MODEL), "duration": 1.0, "torque_limits": {
            "curves": {"j1": {"stall": 10, "speed": 2}}, "others": others}})
