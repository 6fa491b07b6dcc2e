"""Names and files work everywhere (issue 20): one resolver behind the API and every CLI
command, did-you-mean by the whole file stem and the robot family, self-contained fictload
URDFs in ``loads``, required options said so, bad input as one line, recorded motions
checked against the joint limits, listings and ``show`` that read whole."""

from __future__ import annotations

import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import TASKS

import fictload
from fictload.cli import build_parser, main
from fictload.exceptions import MissingFileError, ModelError, TaskError

ERD = "example-robot-data:"
UR5 = ERD + "ur_description/urdf/ur5_robot.urdf"
UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint")


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err: str) -> str:
    """The whole of stderr, which must be exactly one ``fictload: error:`` line."""
    assert err.count("\n") == 1 and err.startswith("fictload: error: "), err
    return err


# ---------------------------------------------------------------- the public resolver


def test_the_resolver_is_public_and_takes_every_kind_of_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # not the checkout: bundled names must not need it
    assert {"resolve_model", "resolve_task"} <= set(fictload.__all__)
    assert fictload.resolve_task("planar3r_pull_1N_fict") == TASKS / "planar3r_pull_1N_fict.yaml"
    assert fictload.resolve_model("planar3r").name == "planar3r.yaml"
    assert fictload.resolve_model(UR5).is_file()
    mine = tmp_path / "mine.yaml"
    mine.write_text("x: 1\n")
    assert fictload.resolve_model("mine.yaml") == Path("mine.yaml")
    assert fictload.resolve_task(mine) == mine


def test_api_functions_take_bundled_names_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    task = fictload.load_task("planar3r_pull_1N_fict")
    assert task.model.name == "planar3r.yaml" and task.fictitious
    extended, original = fictload.load_models("planar3r", ["j3:fx,fy"])
    assert len(extended.fictitious) == 2 and original.nv == 3
    assert fictload.load_models(UR5)[0].nv == 6
    # plan() goes through the same resolver: a misspelt name is a TaskError with the name.
    with pytest.raises(TaskError, match="did you mean 'planar3r_pull_1N_fict'"):
        fictload.plan("planar3r_pull_1N_fct")


def test_a_copied_task_file_is_told_to_name_the_bundled_model(tmp_path):
    copied = tmp_path / "my_task.yaml"
    copied.write_text((TASKS / "planar3r_pull_1N.yaml").read_text())
    with pytest.raises(TaskError) as info:
        fictload.load_task(copied)
    message = str(info.value)
    assert "field 'model'" in message and "write 'model: planar3r'" in message
    assert str(copied) in message
    fixed = copied.read_text().replace("model: ../models/planar3r.yaml", "model: planar3r")
    copied.write_text(fixed)
    assert fictload.load_task(copied).model.name == "planar3r.yaml"


def test_a_missing_file_names_the_nearest_bundled_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(MissingFileError, match="did you mean 'planar3r'"):
        fictload.resolve_model("planar3")
    with pytest.raises(MissingFileError) as info:
        fictload.resolve_model("models/planar3r.yaml")
    assert info.value.bundled == "planar3r"


# ---------------------------------------------------------------- did-you-mean ranking


@pytest.mark.parametrize("wanted, meant", [
    ("ur_description/urdf/ur5.urdf", "ur_description/urdf/ur5_robot.urdf"),
    ("ur_description/urdf/ur10.urdf", "ur_description/urdf/ur10_robot.urdf"),
    ("panda_description/urdf/pand.urdf", "panda_description/urdf/panda.urdf"),
    ("double_pendulum.urdf", "double_pendulum_description/urdf/double_pendulum.urdf"),
])
def test_did_you_mean_ranks_the_same_robot_first(wanted, meant):
    with pytest.raises(ModelError) as info:
        fictload.resolve_model(ERD + wanted)
    assert f"(did you mean '{ERD}{meant}'?)" in str(info.value)


def test_show_suggests_ur5_robot_for_ur5(capsys):
    code, out, err = run(capsys, "show", ERD + "ur_description/urdf/ur5.urdf")
    assert code == 2 and not out
    assert "did you mean 'example-robot-data:ur_description/urdf/ur5_robot.urdf'" in \
        one_error_line(err)


# ---------------------------------------------------------------- self-contained URDFs


def ur5_motion(path: Path, elbow_in_degrees: bool = False) -> Path:
    t = np.linspace(0.0, 1.0, 21)
    q = np.column_stack([0.3 * np.sin(t), -1.0 + 0.2 * t, 1.4 * np.cos(t),
                         -0.5 + 0 * t, 1.57 + 0 * t, 0 * t])
    if elbow_in_degrees:
        q[:, 2] = np.degrees(q[:, 2])
    rows = [",".join(["t", *UR5_JOINTS])]
    rows += [",".join(f"{v:.6f}" for v in [tk, *qk]) for tk, qk in zip(t, q, strict=True)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture(scope="module")
def ur5_elbow(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ur5") / "ur5_elbow.urdf"
    assert main(["add-fictitious", UR5, "-f", "elbow_joint", "-o", str(out)]) == 0
    return out


def test_loads_takes_a_urdf_written_by_add_fictitious(tmp_path, capsys, ur5_elbow):
    motion = ur5_motion(tmp_path / "motion.csv")
    out = tmp_path / "loads.csv"
    capsys.readouterr()
    code, _, err = run(capsys, "loads", ur5_elbow, "--motion", motion, "-o", out)
    assert code == 0, err
    header = out.read_text().splitlines()[0]
    assert "elbow_joint" in header and "fz" in header
    # The same loads as asking for the fictitious joints on the plain URDF.
    again = tmp_path / "again.csv"
    assert run(capsys, "loads", UR5, "-f", "elbow_joint", "--motion", motion, "-o",
               again)[0] == 0
    assert again.read_text().splitlines()[0] == header
    a, b = (np.loadtxt(f, delimiter=",", skiprows=1) for f in (out, again))
    assert np.allclose(a, b, rtol=0, atol=1e-9 * max(1.0, np.abs(b).max()))


def test_loads_without_any_fictitious_joint_is_one_line(tmp_path, capsys):
    motion = ur5_motion(tmp_path / "motion.csv")
    code, out, err = run(capsys, "loads", UR5, "--motion", motion, "-o", tmp_path / "x.csv")
    assert code == 2 and not out
    assert "--fictitious" in one_error_line(err)
    assert not (tmp_path / "x.csv").exists()


def help_of(command: str) -> str:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[command].format_help()


@pytest.mark.parametrize("command, required", [
    ("add-fictitious", ("--fictitious", "--output")),
    ("extend", ("--fictitious",)),
    ("loads", ("--motion", "--output")),
    ("plan", ("--output",)),
    ("dh2urdf", ("--output",)),
    ("sweep", ("--set", "--output")),
])
def test_help_lists_required_options_as_required(command, required):
    text = help_of(command)
    assert "required options:" in text
    block = text.split("required options:")[1]
    for option in required:
        assert option in block, (command, option)


def test_loads_help_says_when_fictitious_is_required():
    text = " ".join(help_of("loads").split())
    assert "required unless the model already records fictitious joints" in text


@pytest.mark.parametrize("argv", [["add-fictitious", UR5, "-o", "x.urdf"],
                                  ["extend", "planar3r"]])
def test_a_missing_required_fictitious_is_one_usage_line(capsys, tmp_path, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--fictitious" in err


# ---------------------------------------------------------------- one error line


@pytest.fixture()
def unreachable_task(tmp_path) -> Path:
    """The 1 N task through a waypoint 3.5 m out: the 3 m arm reaches its ends, not it."""
    data = yaml.safe_load((TASKS / "planar3r_pull_1N.yaml").read_text())
    data["model"] = "planar3r"
    data["path"] = {"type": "waypoints", "points": [[2.6, 0.866, 0], [3.5, 0, 0],
                                                     [1.5, 0.866, 0]], "tolerance": 0.001}
    path = tmp_path / "unreachable.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("command", ["plan", "check"])
def test_an_unreachable_path_is_one_line_and_nothing_else(capsys, tmp_path, unreachable_task,
                                                          command):
    out = tmp_path / "out"
    argv = [command, unreachable_task] + (["-o", out] if command == "plan" else [])
    code, stdout, err = run(capsys, *argv)
    assert code == 2 and not stdout
    assert "out of reach of 'j3_link'" in one_error_line(err)
    assert not out.exists()


# ---------------------------------------------------------------- recorded motions


def test_a_column_in_degrees_warns_with_joint_time_and_value(tmp_path, capsys, ur5_elbow):
    motion = ur5_motion(tmp_path / "deg.csv", elbow_in_degrees=True)
    code, _, err = run(capsys, "loads", ur5_elbow, "--motion", motion, "-o",
                       tmp_path / "l.csv")
    assert code == 0
    warning = [line for line in err.splitlines() if line.startswith("fictload: warning:")]
    assert len(warning) == 1
    assert re.search(r"joint elbow_joint: 80\.2\d* rad at t = 0 s is outside its limits "
                     r"\[-3\.14159, 3\.14159\] rad", warning[0]), warning
    assert "degrees" in warning[0]


def test_strict_makes_a_value_outside_the_limits_an_error(tmp_path, capsys, ur5_elbow):
    motion = ur5_motion(tmp_path / "deg.csv", elbow_in_degrees=True)
    out = tmp_path / "l.csv"
    code, stdout, err = run(capsys, "loads", ur5_elbow, "--motion", motion, "-o", out,
                            "--strict")
    assert code == 2 and not stdout and not out.exists()
    assert "joint elbow_joint" in one_error_line(err)


def test_a_motion_inside_the_limits_gives_no_warning(tmp_path, ur5_elbow):
    from fictload.planning.recorded import check_limits, read_motion

    extended, _ = fictload.load_models(ur5_elbow)
    recording = read_motion(ur5_motion(tmp_path / "ok.csv"), UR5_JOINTS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_limits(recording, extended) == []


# ---------------------------------------------------------------- listings and show


def first_sentence_of_file(path: Path) -> str:
    data = yaml.safe_load(path.read_text())
    text = data.get("description") if isinstance(data, dict) else None
    if not text:
        text = " ".join(line.lstrip("#").strip() for line in
                        path.read_text().split("\n\n")[0].splitlines() if line.startswith("#"))
    text = " ".join(text.split())
    end = re.search(r"\.(?=\s+[A-Z]|$)", text)
    return text[:end.end()] if end else text


def listing(capsys, command: str) -> dict[str, str]:
    code, out, _ = run(capsys, command)
    assert code == 0
    entries: dict[str, str] = {}
    name = None
    for line in out.splitlines()[1:]:
        if line.startswith("  ") and not line.startswith("   "):
            name, _, text = line.strip().partition(" ")
            entries[name] = text.strip()
        elif line.startswith("   ") and name:
            entries[name] += " " + line.strip()
    return entries


@pytest.mark.parametrize("command", ["tasks", "models"])
def test_listings_print_the_first_sentence_whole(capsys, command):
    entries = listing(capsys, command)
    names = getattr(fictload, f"bundled_{command}")()
    assert set(entries) == set(names)
    for name, path in names.items():
        assert entries[name] == first_sentence_of_file(path), name
    assert len(set(entries.values())) == len(entries), "two entries read the same"


def test_the_human_tasks_read_differently(capsys):
    entries = listing(capsys, "tasks")
    human = [text for name, text in entries.items() if name.startswith("human")]
    assert len(human) == 4 and len(set(human)) == 4


def test_show_urdf_has_units_and_plain_joint_types(capsys, ur5_elbow):
    code, out, _ = run(capsys, "show", ur5_elbow)
    assert code == 0
    assert "JointModel" not in out and not re.search(r"\b(RZ|RY|PX)\b", out)
    rows = {line.split()[1]: line for line in out.splitlines()[3:]}
    assert "revolute (z)" in rows["shoulder_pan_joint"]
    assert "[-3.14159, 3.14159] rad" in rows["elbow_joint"] and "150 N m" in rows["elbow_joint"]
    assert "prismatic (x)" in rows["elbow_joint_fict_fx"] and "[0, 0] m" in \
        rows["elbow_joint_fict_fx"]


# ---------------------------------------------------------------- a missing extra


@pytest.mark.parametrize("argv", [["view", "OUT"], ["plan", "planar3r_pull_1N", "-o", "OUT",
                                                    "--view"]])
def test_the_view_without_its_extra_is_one_line_naming_the_install(capsys, tmp_path,
                                                                   monkeypatch, argv):
    monkeypatch.setitem(sys.modules, "meshcat", None)  # as if not installed
    out = tmp_path / "out"
    out.mkdir()
    code, stdout, err = run(capsys, *[str(out) if a == "OUT" else a for a in argv])
    assert code == 2 and not stdout
    assert "pip install 'fictload[view]'" in one_error_line(err)
    assert not any(out.iterdir())  # plan --view said so before planning
    with pytest.raises(fictload.MissingExtraError, match=r"fictload\[view\]"):
        fictload.write_view(out, tmp_path / "v.html")



def test_a_cluster_sweep_without_its_extra_is_one_line(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)  # as if not installed
    out = tmp_path / "sweep"
    code, stdout, err = run(capsys, "sweep", "planar3r_pull_1N", "--set", "duration=2,3",
                            "-o", out, "--scheduler", "tcp://127.0.0.1:8786")
    assert code == 2 and not stdout and not out.exists()
    assert "pip install 'fictload[sweep]'" in one_error_line(err)


@pytest.mark.slow  # a whole plan (about 4 s of CPU); the fresh-venv test plans by name too
def test_the_docs_python_snippet_runs_from_another_folder(tmp_path, monkeypatch):
    from helpers import ROOT

    page = (ROOT / "docs" / "names-and-files.md").read_text()
    snippets = re.findall(r"```python\n(.*?)```", page, flags=re.S)
    assert len(snippets) == 1
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(snippets[0], "docs/names-and-files.md", "exec"), scope)
    assert scope["result"].status == "optimal"
    assert scope["path"].name == "human21.yaml" and scope["ur5"].nv == 6
