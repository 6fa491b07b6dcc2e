"""Issue 13, classes 1-12: each bad input gets exit 2, one line naming file and field, and
nothing written; fictload-written URDFs record their fictitious joints (class 12).

Class 13 (the feasibility margin with fictitious joints) belongs to the verdicts work.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
import yourdfpy
from helpers import ROOT

from fictload import (
    ConversionError,
    FictloadError,
    TableError,
    TaskError,
    load_models,
    load_table,
    load_task,
    parse_request,
)
from fictload.cli import main
from fictload.files import read_structured_file, write_text_atomic

MODEL = ROOT / "fictload" / "models" / "planar3r.yaml"
URDF = ROOT / "urdf" / "planar3r.urdf"
TASK = ROOT / "fictload" / "tasks" / "planar3r_pull_1N.yaml"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err: str, *needles: str) -> None:
    assert err.count("\n") == 1 and err.startswith("fictload: error: "), err
    for needle in needles:
        assert needle in err, f"{needle!r} not in {err!r}"


def tiny_task(**changes) -> dict:
    """The bundled 3R pull shrunk to about a second (9 samples, 7 control points)."""
    data = yaml.safe_load(TASK.read_text())
    data.update(model=str(MODEL), samples=9, spline={"degree": 3, "control_points": 7},
                solver={"name": "slsqp", "max_iter": 60})
    data["path"]["tolerance"] = 0.01
    data.update(changes)
    return data


def write_task(tmp_path: Path, name: str = "task.yaml", **changes) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(tiny_task(**changes)))
    return path


# ------------------------------------------------------------------ 1. not UTF-8


@pytest.mark.parametrize("command", ["show", "task", "urdf"])
@pytest.mark.parametrize("data", [
    "name: planar3r  # Gelenk für Armé\n".encode("latin-1"),
    bytes(range(256)) * 4,
], ids=["latin-1", "binary"])
def test_class1_files_that_are_not_utf8(tmp_path, capsys, command, data):
    suffix = ".urdf" if command == "urdf" else ".yaml"
    bad = tmp_path / f"bad{suffix}"
    bad.write_bytes(data)
    argv = {"show": ["show", bad], "task": ["plan", bad, "-o", tmp_path / "out"],
            "urdf": ["add-fictitious", bad, "-f", "j3", "-o", tmp_path / "out.urdf"]}[command]
    code, _, err = run(capsys, *argv)
    assert code == 2
    one_line_error(err, str(bad), "not UTF-8", "on line")
    assert sorted(p.name for p in tmp_path.iterdir()) == [bad.name]


def test_class1_api_raises_the_readers_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"name: x\njoints: \xff\n")
    with pytest.raises(TableError, match=r"not UTF-8.*line 2") as info:
        load_table(bad)
    assert info.value.source == str(bad)
    with pytest.raises(TaskError, match="not UTF-8"):
        load_task(bad)
    urdf = tmp_path / "bad.urdf"
    urdf.write_bytes(b"<robot name='\xe9'/>")
    with pytest.raises(ConversionError, match="not UTF-8"):
        load_models(urdf)


# ------------------------------------------------------------------ 2. unwritable -o


@pytest.mark.parametrize("command", [["dh2urdf", MODEL], ["extend", MODEL, "-f", "j3"],
                                     ["add-fictitious", URDF, "-f", "j3"]])
@pytest.mark.parametrize("where", ["folder", "under-a-file"])
def test_class2_unwritable_outputs(tmp_path, capsys, command, where):
    (tmp_path / "afile").write_text("keep me")
    (tmp_path / "adir").mkdir()
    out = tmp_path / ("adir" if where == "folder" else "afile/out.urdf")
    code, _, err = run(capsys, *command, "-o", out)
    assert code == 2
    one_line_error(err, str(out))
    assert (tmp_path / "afile").read_text() == "keep me"
    assert list((tmp_path / "adir").iterdir()) == []


# ------------------------------------------------------------------ 3. plan -o checked first


def test_class3_plan_output_checked_before_any_work(tmp_path, capsys, monkeypatch):
    import fictload.planning.planner as planner

    def no_work(*args, **kwargs):
        raise AssertionError("plan ran although its output folder cannot be created")

    monkeypatch.setattr(planner, "plan", no_work)
    (tmp_path / "afile").write_text("")
    out = tmp_path / "afile" / "result"
    code, _, err = run(capsys, "plan", write_task(tmp_path), "-o", out, "--quiet")
    assert code == 2
    one_line_error(err, str(out), "afile is a file")


# ------------------------------------------------------------------ 4. spline sizes


@pytest.mark.parametrize("degree, points, rest, ok", [
    (2, 3, True, False), (3, 3, True, False), (1, 3, True, False), (2, 4, True, True),
    (2, 3, False, True), (3, 4, True, True)])
def test_class4_spline_sizes_that_cannot_plan_are_rejected(tmp_path, degree, points, rest, ok):
    path = write_task(tmp_path, rest_to_rest=rest,
                      spline={"degree": degree, "control_points": points})
    if ok:
        assert load_task(path).control_points == points
        return
    with pytest.raises(TaskError) as info:
        load_task(path)
    assert info.value.field == "spline.control_points" and info.value.source == str(path)
    assert str(info.value).startswith(f"{path}: field 'spline.control_points': expected an "
                                      "integer from 4")


@pytest.mark.slow
def test_class4_smallest_rest_to_rest_spline_plans(tmp_path):
    from fictload import plan

    result = plan(load_task(write_task(tmp_path, spline={"degree": 2, "control_points": 4})))
    assert result.control_points.shape == (4, 3)


# ------------------------------------------------------------------ 5. verify options


@pytest.mark.parametrize("option", [["--duration", "0"], ["--duration", "-1"],
                                    ["--duration", "nan"], ["--duration", "inf"],
                                    ["--samples", "0"], ["--samples", "1"],
                                    ["--samples", "x"]])
def test_class5_verify_duration_and_samples(capsys, option):
    with pytest.raises(SystemExit) as info:
        main(["verify", str(MODEL), "-f", "j3", *option])
    assert info.value.code == 2
    err = capsys.readouterr().err
    one_line_error(err, option[0])


def test_class5_verify_uses_the_tasks_samples_and_says_so(tmp_path, capsys):
    task = write_task(tmp_path, fictitious=[{"at": "j3"}], samples=9)
    code, out, _ = run(capsys, "verify", task)
    assert code == 0, out
    assert "over 9 samples" in out and "all checks passed (9 samples)" in out


# ------------------------------------------------------------------ 6. sweep --scheduler


@pytest.mark.parametrize("address, needle", [
    ("nonsense", "expected an address like tcp://host:8786"),
    ("tcp://127.0.0.1:99999", "port 1-65535"),
    ("http://127.0.0.1:8786", "scheme tcp"),
    ("tcp://127.0.0.1:1", "cannot connect to the Dask scheduler"),
    ("127.0.0.1:1", "cannot connect to the Dask scheduler"),  # host:port means tcp
    ("tcp://127.0.0.1", "expected an address like"),
])
@pytest.mark.timeout(60)  # a 1 s connect timeout that is not honoured fails here, not CI
def test_class6_scheduler_errors_leave_nothing(tmp_path, capfd, address, needle):
    out = tmp_path / "out"
    code = main(["sweep", str(write_task(tmp_path)), "--set", "duration=2", "-o", str(out),
                 "--scheduler", address, "--quiet", "--connect-timeout", "1"])
    err = capfd.readouterr().err
    assert code == 2
    one_line_error(err, needle)
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("extra, needle", [
    (["--scheduler", "nonsense"], "--scheduler 'nonsense': expected an address"),
    (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
     "--workers and --scheduler exclude each other"),
])
def test_class6_sweep_options_are_checked_before_the_cases(tmp_path, capfd, extra, needle):
    """A bad address or --workers with --scheduler is named at once, before the seconds
    of case validation: here the second case is invalid too, and is not reported."""
    out = tmp_path / "out"
    code = main(["sweep", str(write_task(tmp_path)), "--set", "duration=2,-1", "-o",
                 str(out), "--quiet", *extra])
    err = capfd.readouterr().err
    assert code == 2
    one_line_error(err, needle)
    assert "case 1" not in err and not out.exists()


def test_class6_sweep_without_dask_names_the_extra(tmp_path, capfd, monkeypatch):
    for name in ("distributed", "dask"):
        monkeypatch.setitem(sys.modules, name, None)  # import fails as if not installed
    out = tmp_path / "out"
    code = main(["sweep", str(write_task(tmp_path)), "--set", "duration=2", "-o", str(out),
                 "--quiet", "--workers", "2"])
    assert code == 2
    one_line_error(capfd.readouterr().err, "need Dask", "pip install 'fictload[sweep]'")
    assert not out.exists()
    # without --workers the sweep falls back to this process, and says so
    code = main(["sweep", str(write_task(tmp_path)), "--set", "duration=2,2.5", "-o",
                 str(out), "--quiet", "--no-plots"])
    out_text, err = capfd.readouterr()
    assert code == 0, err
    assert "Dask is not installed, running the cases one by one" in err or \
        (os.cpu_count() or 1) == 1
    assert "2 cases: 2 optimal" in out_text


# ------------------------------------------------------------------ 7. sweep validates fully


def test_class7_sweep_validates_what_only_the_transcription_sees(tmp_path, capsys):
    task = write_task(tmp_path, fictitious=[{"at": "j2"}])
    out = tmp_path / "out"
    code, _, err = run(capsys, "sweep", task, "-o", out, "--quiet", "--set",
                       "constraint_load_limits={j2: {force: 100}},{j3: {force: 100}}")
    assert code == 2
    one_line_error(err, "case 1", str(task), "constraint_load_limits.j3.force",
                   "no fictitious joints")
    assert not out.exists()


def test_class7_sweep_finds_an_unreachable_path_before_running(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = run(capsys, "sweep", write_task(tmp_path), "-o", out, "--quiet", "--set",
                       "path.to=[1.5,0.866,0],[4.0,0.0,0]")
    assert code == 2
    one_line_error(err, "case 1", "out of reach of 'j3_link'")
    assert not out.exists()


# ------------------------------------------------------------------ 8. task errors name field


@pytest.mark.parametrize("changes, field, needle", [
    ({"fictitious": [{"at": "j9"}]}, "fictitious[0]", "no joint 'j9'"),
    ({"fictitious": [{"at": "j3"}, {"at": "j22"}]}, "fictitious[1]", "did you mean 'j2'"),
    ({"constraint_load_weight": {"j2": 1.0}}, "constraint_load_weight.j2",
     "no fictitious joints"),
    ({"fictitious": [{"at": "j3", "components": ["fx", "fy"]}],
      "constraint_load_limits": {"j3": {"moment": 5}}}, "constraint_load_limits.j3.moment",
     "for fx, fy only"),
])
def test_class8_task_errors_name_the_task_file_and_field(tmp_path, capsys, changes, field,
                                                         needle):
    from fictload.planning.task import task_models

    path = write_task(tmp_path, **changes)
    with pytest.raises(TaskError) as info:
        task_models(load_task(path))
    assert info.value.source == str(path) and info.value.field == field
    assert str(info.value).startswith(f"{path}: field '{field}': ") and needle in str(info.value)
    code, _, err = run(capsys, "plan", path, "-o", tmp_path / "out", "--quiet")
    assert code == 2
    one_line_error(err, str(path), field, needle)


@pytest.mark.parametrize("key", ["lock", "keep"])
def test_class8_unknown_lock_keep_joint(tmp_path, key):
    path = write_task(tmp_path, model=str(URDF), **{key: ["j1", "j33"]})
    from fictload.planning.task import task_models

    with pytest.raises(TaskError) as info:
        task_models(load_task(path))
    assert info.value.field == f"{key}[1]"
    assert "no joint 'j33'" in str(info.value) and "did you mean 'j3'" in str(info.value)


# ------------------------------------------------------------------ 9. urdfdom messages


def test_class9_urdfdom_detail_leads_in_one_line(tmp_path, capfd):
    bad = tmp_path / "nolimit.urdf"
    bad.write_text(URDF.read_text().replace(
        '<limit effort="4300.0" velocity="1000000000.0" lower="-3.141592653589793" '
        'upper="3.141592653589793"/>', ""))
    code = main(["verify", str(bad), "-f", "j3"])
    err = capfd.readouterr().err
    assert code == 2
    one_line_error(err, str(bad), "not a valid URDF: Joint [j2] is of type REVOLUTE but it "
                                  "does not specify limits")
    assert "urdf_parser" not in err and ".cpp" not in err


# ------------------------------------------------------------------ 10. duplicate keys


def test_class10_duplicate_yaml_keys_rejected_with_line(tmp_path, capsys):
    text = MODEL.read_text()
    bad = tmp_path / "dup.yaml"
    bad.write_text(text.replace("convention: standard\n",
                                "convention: standard\nconvention: modified\n"))
    line = bad.read_text().splitlines().index("convention: modified") + 1
    code, _, err = run(capsys, "show", bad)
    assert code == 2
    one_line_error(err, str(bad), "duplicate key 'convention'", f"on line {line}")
    nested = tmp_path / "nested.yaml"
    nested.write_text("model: m.yaml\nduration: 1\npath: {from: [0, 0, 0], from: [1, 0, 0]}\n")
    with pytest.raises(TaskError, match=r"duplicate key 'from'.*on line 3"):
        load_task(nested)
    js = tmp_path / "dup.json"
    js.write_text('{"name": "a", "name": "b", "joints": []}')
    with pytest.raises(FictloadError, match="duplicate key 'name'"):
        read_structured_file(js)


# ------------------------------------------------------------------ 11. umask, pipes, verify


def test_class11_outputs_honour_the_umask_and_keep_modes(tmp_path):
    old = os.umask(0o027)
    try:
        new = write_text_atomic(tmp_path / "new.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(new.stat().st_mode) == 0o640
    kept = tmp_path / "kept.txt"
    kept.write_text("old")
    kept.chmod(0o604)
    write_text_atomic(kept, "new")
    assert stat.S_IMODE(kept.stat().st_mode) == 0o604 and kept.read_text() == "new"


def test_class11_show_into_a_closed_pipe(tmp_path):
    proc = subprocess.run(f"{sys.executable} -m fictload.cli show human21 | head -n 1",
                          shell=True, capture_output=True, text=True, check=False)
    assert proc.stdout.startswith("human21")
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr


def test_class11_verify_a_urdf_with_fictitious_flag(capsys):
    code, out, _ = run(capsys, "verify", URDF, "-f", "j3", "--samples", "5")
    assert code == 0, out
    assert "all checks passed (5 samples)" in out


# ------------------------------------------------------------------ 12. self-contained URDFs


@pytest.fixture(scope="module")
def extended_urdfs(tmp_path_factory) -> dict[str, Path]:
    """The 3R with fictitious joints at j3 (fx, fy) written both ways by the CLI."""
    folder = tmp_path_factory.mktemp("ext")
    out = {"urdf": folder / "add.urdf", "dh": folder / "dh.urdf"}
    assert main(["add-fictitious", str(URDF), "-f", "j3:fx,fy", "-o", str(out["urdf"])]) == 0
    assert main(["dh2urdf", str(MODEL), "-f", "j3:fx,fy", "-o", str(out["dh"])]) == 0
    return out


@pytest.mark.parametrize("route", ["urdf", "dh"])
def test_class12_the_record_is_legal_and_ignored_by_urdf_parsers(extended_urdfs, route):
    path = extended_urdfs[route]
    text = path.read_text()
    assert text.count("<fictload:constraint ") == 2
    assert 'xmlns:fictload="urn:fictload:constraint-loads:1"' in text
    model = pin.buildModelFromUrdf(str(path))
    assert [model.names[i] for i in range(1, model.njoints)] == [
        "j1", "j2", "j3", "j3_fict_fx", "j3_fict_fy"]
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    assert robot.validate()
    assert "j3_fict_fx" in robot.joint_names
    stripped = pin.buildModelFromXML(
        "\n".join(line for line in text.splitlines() if "<fictload:constraint" not in line))
    assert model.nq == stripped.nq and np.allclose(
        [i.mass for i in model.inertias], [i.mass for i in stripped.inertias])


@pytest.mark.parametrize("route", ["urdf", "dh"])
def test_class12_read_back_everywhere(extended_urdfs, capsys, route):
    path = extended_urdfs[route]
    extended, original = load_models(path)
    assert [r.name for r in extended.fictitious] == ["j3_fict_fx", "j3_fict_fy"]
    assert [(r.joint, r.component, r.frame) for r in extended.fictitious] == [
        ("j3", "fx", "child"), ("j3", "fy", "child")]
    assert original.names == ("j1", "j2", "j3") and not original.fictitious
    # The same reporting frame as the model built with the request.
    reference = load_models(MODEL, ["j3:fx,fy"])[0].sites["j3"]  # text, as on the CLI
    site = extended.sites["j3"]
    assert reference.offset.isApprox(site.offset, 1e-12)
    code, out, _ = run(capsys, "verify", path, "--samples", "7")
    assert code == 0 and "2 components at j3" in out, out
    code, out, _ = run(capsys, "show", path)
    assert "fictitious: j3 fx (child)" in out


def test_class12_extending_an_extended_urdf_keeps_the_record(extended_urdfs, tmp_path):
    out = tmp_path / "twice.urdf"
    assert main(["add-fictitious", str(extended_urdfs["urdf"]), "-f", "j2:fx",
                 "-o", str(out)]) == 0
    extended, _ = load_models(out)
    assert sorted(extended.sites) == ["j2", "j3"] and len(extended.fictitious) == 3
    with pytest.raises(FictloadError, match="already has fictitious joints recorded"):
        load_models(out, ["j3:mx"])


def test_class12_a_task_on_an_extended_urdf_treats_them_as_fictitious(extended_urdfs,
                                                                        tmp_path):
    from fictload import plan
    from fictload.planning.outputs import write_outputs

    solver = {"name": "slsqp", "max_iter": 300}
    plain = plan(load_task(write_task(tmp_path, "plain.yaml", model=str(URDF), solver=solver)))
    ext = plan(load_task(write_task(tmp_path, "ext.yaml", model=str(extended_urdfs["urdf"]),
                                    solver=solver)))
    assert plain.status == ext.status == "optimal"
    assert ext.robot.nv == 5 and len(ext.robot.fictitious) == 2
    # The fictitious joints stay out of the cost: the same optimum as without them.
    assert ext.cost == pytest.approx(plain.cost, rel=1e-6)
    files = write_outputs(ext, tmp_path / "out", plots=False)
    assert "constraint_loads.csv" in {Path(f).name for f in files}


def test_class12_bad_records_are_clean_errors(extended_urdfs, tmp_path):
    text = extended_urdfs["urdf"].read_text()
    for old, new, needle in [('component="fx"', 'component="fq"', "component 'fq'"),
                             ('joint="j3" component="fy"', 'joint="j7" component="fy"',
                              "refers to joint j7"),
                             ('xyz="0 0 0" rpy="0 0 0"/>', 'xyz="0 0" rpy="0 0 0"/>',
                              "expected three finite numbers")]:
        bad = tmp_path / "bad.urdf"
        bad.write_text(text.replace(old, new, 1))
        with pytest.raises(ConversionError, match=needle):
            load_models(bad)


@pytest.mark.parametrize("requests", [["j2"], ["j1:fx,fy,fz:parent"], ["j3:mx,my"],
                                      ["j1", "j2:fx,fy", "j3:fx,fz,my"]])
def test_class12_an_extended_table_knows_the_table_it_came_from(requests):
    from helpers import table_differences

    from fictload import extend

    table = load_table(MODEL)
    extended = extend(table, [parse_request(r) for r in requests])
    assert table_differences(table, extended.without_fictitious(), skip=("path",)) == []


def test_class12_verify_an_extended_table_without_requests(tmp_path, capsys):
    ext = tmp_path / "ext.yaml"
    assert run(capsys, "extend", MODEL, "-f", "j2", "-o", ext)[0] == 0
    code, out, _ = run(capsys, "verify", ext, "--samples", "5")
    assert code == 0 and "5 components at j2" in out, out
    extended, original = load_models(ext)
    assert original.nv == 3 and extended.nv == 8
