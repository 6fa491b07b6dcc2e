"""The fictload command line: outputs, exit codes, one-line errors, nothing half-written."""

import subprocess
import sys
from pathlib import Path

import pinocchio as pin
import pytest
import yourdfpy
from helpers import PLANAR3R

from fictload import load_table
from fictload.cli import main

MODEL = str(PLANAR3R)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_show(capsys):
    code, out, _ = run(capsys, "show", MODEL)
    assert code == 0
    assert "j3" in out and "8500" in out and "total mass 30 kg" in out


def test_extend_prints_table_and_mapping(capsys):
    code, out, _ = run(capsys, "extend", MODEL, "--fictitious", "j3:fx,fy")
    assert code == 0
    assert "j3_fict_fx" in out and "fictitious: j3 fy (child)" in out
    assert "π/2 + q3" in out


def test_extend_writes_table_equivalent_to_fictitious_flag(tmp_path, capsys):
    ext = tmp_path / "ext.yaml"
    assert run(capsys, "extend", MODEL, "-f", "j3:fx,fy", "-o", str(ext))[0] == 0
    a, b = tmp_path / "a.urdf", tmp_path / "b.urdf"
    assert run(capsys, "dh2urdf", str(ext), "-o", str(a))[0] == 0
    assert run(capsys, "dh2urdf", MODEL, "-f", "j3:fx,fy", "-o", str(b))[0] == 0
    assert a.read_text() == b.read_text()
    assert load_table(ext).fictitious_joints[0].constraint.joint == "j3"


def test_dh2urdf_loads_everywhere(tmp_path, capsys):
    out = tmp_path / "m.urdf"
    assert run(capsys, "dh2urdf", MODEL, "-f", "j2", "-o", str(out))[0] == 0
    model = pin.buildModelFromUrdf(str(out))
    assert model.nq == model.nv == 8
    robot = yourdfpy.URDF.load(str(out), build_scene_graph=True, load_meshes=False)
    assert "j2_fict_mx" in robot.joint_names


@pytest.mark.parametrize("argv, needle", [
    (["dh2urdf", MODEL, "-f", "j9", "-o", "OUT"], "no joint 'j9'"),
    (["dh2urdf", MODEL, "-f", "j3:fq", "-o", "OUT"], "unknown component 'fq'"),
    (["dh2urdf", MODEL, "-f", "j3:mz", "-o", "OUT"], "actuates"),
    (["dh2urdf", MODEL, "-f", "j3:fx,fy:parent", "-o", "OUT"], "fz"),
    (["dh2urdf", "missing.yaml", "-o", "OUT"], "file not found"),
    (["extend", MODEL, "-f", "j3:fx,fx"], "twice"),
])
def test_bad_input_exit_2_one_line_no_file(tmp_path, capsys, argv, needle):
    out = tmp_path / "out.urdf"
    argv = [str(out) if a == "OUT" else a for a in argv]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("fictload: error:")
    assert needle in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_table_names_file_joint_field(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(Path(MODEL).read_text().replace("effort: 4300", "effort: lots"))
    code, _, err = run(capsys, "show", str(bad))
    assert code == 2
    assert str(bad) in err and "joint j2" in err and "'effort'" in err


def test_console_script_entry_point():
    proc = subprocess.run([sys.executable, "-m", "fictload.cli", "show", MODEL],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "planar3r" in proc.stdout
