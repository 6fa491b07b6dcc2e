"""OpenSim Storage files (fictload.planning.storage): the header forms other writers use and
every malformed file, each refused with the file, the line or column and what was expected."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from fictload.exceptions import UsageError
from fictload.planning.storage import (
    coordinate_name,
    is_storage,
    read_storage,
    read_storage_motion,
    storage_text,
    write_storage,
)

# The header OpenSim 4's inverse kinematics writes (IKTool: name, version, nRows,
# nColumns, inDegrees, a blank line, the units note, a blank line, endheader).
IK_HEADER = ("Coordinates\nversion=1\nnRows=3\nnColumns=3\ninDegrees=yes\n\n"
             "Units are S.I. units (second, meters, Newtons, ...)\n"
             "If the header above contains a line with 'inDegrees', this indicates whether "
             "rotational values are in degrees (yes) or radians (no).\n\nendheader\n")


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _refused(path: Path, message: str, joints=("j1", "j2"), rotational=(True, True)) -> str:
    """The one-line error reading ``path`` as a motion; it names the file and says
    ``message`` (a literal substring)."""
    with pytest.raises(UsageError, match=re.escape(message)) as caught:
        read_storage_motion(path, list(joints), list(rotational))
    text = str(caught.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, text
    return text


def test_opensim_ik_header_is_read_with_its_notes_ignored(tmp_path):
    path = _write(tmp_path / "ik.mot", IK_HEADER + "time\tj1\tj2\n"
                  "0.00\t10\t-20\n0.01\t11.5\t-19\n0.02\t13\t-18\n")
    header, labels, data = read_storage(path)
    # Only key=value lines and the first line (the table's name) are metadata: the units
    # note is neither.
    assert header == {"name": "Coordinates", "version": "1", "nrows": "3", "ncolumns": "3",
                      "indegrees": "yes"}
    assert labels == ["time", "j1", "j2"]
    assert data.shape == (3, 3)
    times, q = read_storage_motion(path, ["j2", "j1"], [True, True])
    np.testing.assert_array_equal(times, [0.0, 0.01, 0.02])
    np.testing.assert_allclose(q, np.deg2rad([[-20, 10], [-19, 11.5], [-18, 13]]),
                               rtol=0, atol=1e-15)


def test_space_separated_columns_and_a_nameless_header(tmp_path):
    """SIMM-era .mot files separate by spaces; a header whose first line is a key=value
    line has no name; inDegrees absent means radians; the keys are case-blind."""
    path = _write(tmp_path / "old.MOT", "nRows=2\nInDegrees=NO\nEndHeader\n"
                  "time   j1    j2\n 0.0  0.5  1.5\n 0.1  0.25  -1e-3\n")
    assert is_storage(path) and not is_storage(tmp_path / "old.csv")
    header, labels, data = read_storage(path)
    assert "name" not in header and header["indegrees"] == "NO"
    assert labels == ["time", "j1", "j2"] and data.shape == (2, 3)
    times, q = read_storage_motion(path, ["j1", "j2"], [True, True])
    np.testing.assert_array_equal(times, [0.0, 0.1])
    np.testing.assert_array_equal(q, [[0.5, 1.5], [0.25, -1e-3]])
    radians = _write(tmp_path / "r.sto", "r\nendheader\ntime\tj1\tj2\n0\t1\t2\n1\t3\t4\n")
    np.testing.assert_array_equal(read_storage_motion(radians, ["j1", "j2"], [True, True])[1],
                                  [[1, 2], [3, 4]])


def test_unreadable_file_and_a_file_without_endheader(tmp_path):
    _refused(tmp_path / "absent.mot", "cannot read (No such file or directory)")
    _refused(_write(tmp_path / "csv.sto", "time,j1,j2\n0,0,0\n1,0,0\n"),
             "not an OpenSim Storage file (no 'endheader' line)")


@pytest.mark.parametrize("body", ["", "time\tj1\tj2\n", "time\tj1\tj2\n0\t0\t0\n\n\n"])
def test_a_table_needs_its_labels_and_two_rows(tmp_path, body):
    _refused(_write(tmp_path / "short.mot", "m\nendheader\n" + body),
             "needs a column header and at least two rows after 'endheader'")


def test_ragged_and_non_numeric_rows_name_their_line(tmp_path):
    # Line 1 'm', 2 'endheader', 3 the labels, 4 and 5 the rows.
    _refused(_write(tmp_path / "ragged.mot", "m\nendheader\ntime\tj1\tj2\n0\t0\t0\n1\t0\n"),
             "line 5 has 2 values, the header 3 columns")
    _refused(_write(tmp_path / "text.mot", "m\nendheader\ntime\tj1\tj2\n0\tx\t0\n1\t0\t0\n"),
             "line 4: not a number (could not convert string to float: 'x')")


def test_a_bad_line_after_a_blank_line_is_named_by_its_own_number(tmp_path):
    # Line 3 is blank, 4 the labels, 5 and 6 the rows.
    _refused(_write(tmp_path / "gap.mot", "m\nendheader\n\ntime\tj1\tj2\n0\t0\t0\n1\t0\n"),
             "line 6 has 2 values")


def test_column_labels_that_are_not_coordinates():
    assert coordinate_name("time") is None and coordinate_name("TIME") is None
    assert coordinate_name("elbow_flex") == "elbow_flex"
    assert coordinate_name("/jointset/elbow/elbow_flex/value") == "elbow_flex"
    assert coordinate_name("/jointset/elbow/elbow_flex/speed") is None
    assert coordinate_name("/forceset/biceps/activation") is None
    assert coordinate_name("/jointset/elbow/value") is None


def test_a_coordinate_twice_is_refused_with_both_columns(tmp_path):
    path = _write(tmp_path / "twice.sto", "m\nendheader\ntime\tj1\t/jointset/a/j1/value\tj2\n"
                  "0\t0\t0\t0\n1\t0\t0\t0\n")
    _refused(path, "coordinate 'j1' appears twice (columns 2 and 3)")


def test_an_unknown_coordinate_suggests_the_nearest_joint_only_when_one_is_near(tmp_path):
    rows = "0\t0\t0\n1\t0\t0\n"
    near = _write(tmp_path / "near.mot", "m\nendheader\ntime\telbow_flx\tknee\n" + rows)
    text = _refused(near, "coordinate 'elbow_flx' (column 2) is no joint of the model "
                    "(did you mean 'elbow_flex'?); its joints: elbow_flex, knee",
                    joints=("elbow_flex", "knee"))
    assert text.count("did you mean") == 1
    far = _write(tmp_path / "far.mot", "m\nendheader\ntime\tpelvis_tilt\tknee\n" + rows)
    text = _refused(far, "coordinate 'pelvis_tilt' (column 2) is no joint of the model; "
                    "its joints: elbow_flex, knee", joints=("elbow_flex", "knee"))
    assert "did you mean" not in text


def test_missing_joints_are_listed_with_the_files_coordinates(tmp_path):
    only_speeds = _write(tmp_path / "speeds.sto", "m\nendheader\n"
                         "time\t/jointset/a/j1/speed\n0\t0\n1\t0\n")
    _refused(only_speeds, "no column for joints j1, j2 (the file's coordinates: none)")
    one = _write(tmp_path / "one.sto", "m\nendheader\ntime\tj1\n0\t0\n1\t0\n")
    _refused(one, "no column for joint j2 (the file's coordinates: j1)")


def test_in_degrees_must_be_yes_or_no(tmp_path):
    path = _write(tmp_path / "deg.mot", "m\ninDegrees=true\nendheader\ntime\tj1\tj2\n"
                  "0\t0\t0\n1\t0\t0\n")
    _refused(path, "inDegrees=true, expected yes or no")


def test_written_files_say_degrees_when_asked_and_need_time_first(tmp_path):
    times = np.array([0.0, 0.5])
    path = write_storage(tmp_path / "d.mot", {"time": times, "j1": np.array([[90.0], [45.0]])},
                         "deg", in_degrees=True)
    header, labels, data = read_storage(path)
    assert labels == ["time", "j1"] and data.shape == (2, 2)
    assert header["indegrees"] == "yes" and header["nrows"] == "2"
    assert header["ncolumns"] == "2"
    np.testing.assert_allclose(read_storage_motion(path, ["j1"], [True])[1][:, 0],
                               [np.pi / 2, np.pi / 4], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="the first column of a Storage file must be 'time'"):
        storage_text({"j1": times, "time": times}, "x")
    with pytest.raises(ValueError, match="must be 'time'"):
        storage_text({}, "x")
    assert not (tmp_path / "x").exists()
