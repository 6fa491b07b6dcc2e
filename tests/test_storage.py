"""OpenSim Storage files (fictload.planning.storage) and export-osim's XML, without OpenSim."""

from __future__ import annotations

import numpy as np
import pytest
from lxml import etree

from fictload.cli import main
from fictload.exceptions import UsageError
from fictload.planning.recorded import read_motion
from fictload.planning.storage import read_storage, read_storage_motion, write_storage


def test_round_trip_keeps_every_digit(tmp_path):
    rng = np.random.default_rng(3)
    times, values = np.linspace(0.0, 1.0, 7), rng.normal(size=(7, 2)) * 1e3
    path = write_storage(tmp_path / "x.sto", {"time": times, "a:fx": values[:, 0],
                                              "b": values[:, 1]}, "loads")
    header, labels, data = read_storage(path)
    assert header["name"] == "loads" and header["indegrees"] == "no"
    assert labels == ["time", "a:fx", "b"]
    assert np.array_equal(data, np.column_stack([times, values]))


def test_degrees_only_for_revolute_joints_and_state_paths(tmp_path):
    path = tmp_path / "ik.mot"
    path.write_text("Coordinates\nversion=1\ninDegrees=yes\nendheader\n"
                    "time\t/jointset/j1/j1/value\t/jointset/j1/j1/speed\tslide\n"
                    "0\t90\t1\t0.5\n0.1\t180\t1\t0.25\n")
    times, q = read_storage_motion(path, ["j1", "slide"], [True, False])
    assert np.array_equal(times, [0.0, 0.1])
    np.testing.assert_allclose(q, [[np.pi / 2, 0.5], [np.pi, 0.25]], rtol=0, atol=1e-15)


@pytest.mark.parametrize(("columns", "message"), [
    ("time\tj1\tj2\tpelvis_tx", "coordinate 'pelvis_tx' (column 4) is no joint of the model"),
    ("time\tj1\tj2", "no column for joint j3"),
    ("t\tj1\tj2\tj3", "the first column is 't', expected 'time'"),
])
def test_bad_motion_files_name_what_is_wrong(tmp_path, columns, message):
    path = tmp_path / "bad.mot"
    n = len(columns.split("\t"))
    path.write_text("m\nendheader\n" + columns + "\n" + "\n".join(
        "\t".join([str(t)] + ["0"] * (n - 1)) for t in (0, 1, 2)) + "\n")
    with pytest.raises(UsageError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_motion(path, ["j1", "j2", "j3"])


def test_loads_cli_exits_2_on_unmatched_coordinate(tmp_path, capsys):
    path = tmp_path / "ik.mot"
    path.write_text("m\nendheader\ntime\tj1\tj2\tj3\tj4\n0\t0\t0\t0\t0\n1\t0\t0\t0\t0\n")
    out = tmp_path / "out"
    assert main(["loads", "planar3r", "--motion", str(path), "-f", "j3", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "coordinate 'j4' (column 5) is no joint" in err[0]
    assert not out.exists()


def test_export_osim_xml(tmp_path, capsys):
    """Coordinates named as the joints, welds for fixed joints, the placeholder masses of
    the human model's massless rows, and every digit of the inertial data."""
    out = tmp_path / "human.osim"
    assert main(["export-osim", "human21", "-o", str(out)]) == 0
    root = etree.parse(str(out)).getroot()
    coords = [c.get("name") for c in root.iter("Coordinate")]
    assert len(coords) == 21 and "elbow_flex" in coords
    assert {e.tag for e in root.find("Model/JointSet/objects")} == {"PinJoint", "WeldJoint"}
    comments = [c.text for c in root.iter(etree.Comment)]
    assert sum("massless in the model" in c for c in comments) > 0
    assert main(["export-osim", "planar3r", "-o", str(tmp_path / "x.xml")]) == 2
    assert "must end in .osim" in capsys.readouterr().err
    text = (tmp_path / "p.osim")
    assert main(["export-osim", "planar3r", "-o", str(text)]) == 0
    assert "<inertia>0.0 0.8333333333333334 0.8333333333333334" in text.read_text()
