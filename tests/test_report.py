"""Plain-text reports (robot/report.py) and ``fictload verify TASK --result OUTDIR``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml
from helpers import ROOT

from fictload import extend, load_models, load_table, parse_request
from fictload.cli import main
from fictload.robot.report import (
    format_angle,
    format_dh_table,
    format_limits,
    format_mapping,
    format_model,
)

MODEL = ROOT / "fictload" / "models" / "planar3r.yaml"


@pytest.mark.parametrize("value, text", [
    (0.0, "0"), (math.pi, "π"), (-math.pi / 2, "-π/2"), (2 * math.pi / 3, "2π/3"),
    (math.pi / 6, "π/6"), (-3 * math.pi / 4, "-3π/4"), (0.25, "0.25"), (1e-16, "0"),
    (math.pi / 5, "0.628319")])
def test_format_angle(value, text):
    assert format_angle(value) == text


def test_dh_table_lines_up_like_the_papers_table():
    lines = format_dh_table(load_table(MODEL)).splitlines()
    assert lines[0] == "planar3r (standard DH, 3 rows)"
    assert lines[1].split() == ["#", "joint", "R/P", "θ", "[rad]", "d", "[m]", "α", "[rad]",
                                "a", "[m]", "role"]
    assert lines[3].split() == ["1", "j1", "R", "q1", "0", "0", "1", "real"]
    assert len(lines) == 6
    # columns are aligned: every row starts its joint name where the header does
    start = lines[1].index("joint")
    assert all(line[start:].startswith(name) for line, name in
               zip(lines[3:], ("j1", "j2", "j3"), strict=True))


def test_extended_table_shows_offsets_roles_and_mapping():
    table = extend(load_table(MODEL), [parse_request("j3:fx,fy")])
    text = format_dh_table(table)
    assert "π/2 + q3" in text and "fictitious: j3 fy (child)" in text
    mapping = format_mapping(table).splitlines()
    assert mapping[0].split() == ["#", "fictitious", "joint", "measures", "joint",
                                  "component", "frame"]
    assert [line.split()[1:] for line in mapping[2:]] == [
        ["j3_fict_fx", "j3", "fx", "child"], ["j3_fict_fy", "j3", "fy", "child"]]
    assert format_mapping(load_table(MODEL)) == "no fictitious joints"


def test_limits_report_masses_and_gravity():
    text = format_limits(load_table(MODEL))
    assert "total mass 30 kg" in text and "gravity [0, -9.81, 0] m/s^2" in text
    row = next(line for line in text.splitlines() if line.startswith("j2 "))
    assert row.split() == ["j2", "10", "[-0.5,", "0,", "0]", "[-3.14159,", "3.14159]", "rad",
                           "4300"]


def test_model_report_of_an_extended_urdf(tmp_path):
    out = tmp_path / "ext.urdf"
    assert main(["add-fictitious", str(ROOT / "urdf" / "planar3r.urdf"), "-f", "j2:fx",
                 "-o", str(out)]) == 0
    lines = format_model(load_models(out)[0], "ext.urdf").splitlines()
    assert lines[0] == "planar3r (ext.urdf: 4 joints, 1 fictitious, total mass 30 kg)"
    assert lines[5].split() == ["3", "j2_fict_fx", "prismatic", "(x)", "[0,", "0]", "m", "-",
                                "10", "fictitious:", "j2", "fx", "(child)"]


# ------------------------------------------------------------------ verify --result


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[Path, Path]:
    """A tiny 3R pull with fictitious joints at j3, planned into OUTDIR by the CLI."""
    folder = tmp_path_factory.mktemp("verify")
    data = yaml.safe_load((ROOT / "fictload" / "tasks" / "planar3r_pull_1N.yaml").read_text())
    data.update(model=str(MODEL), samples=9, spline={"degree": 3, "control_points": 7},
                fictitious=[{"at": "j3", "components": ["fx", "fy"]}],
                solver={"name": "slsqp", "max_iter": 100})
    data["path"]["tolerance"] = 0.01
    task = folder / "task.yaml"
    task.write_text(yaml.safe_dump(data))
    # Optimal (exit 0): an infeasible phase-1 motion would be verified as if it were a plan.
    assert main(["plan", str(task), "-o", str(folder / "out"), "--quiet", "--no-plots"]) == 0
    return task, folder / "out"


def test_verify_a_planned_result(planned, capsys):
    task, out = planned
    code = main(["verify", str(task), "--result", str(out)])
    text = capsys.readouterr().out
    assert code == 0, text
    assert text.splitlines()[0] == f"motion: planned result in {out}"
    assert "over 9 samples" in text and "all checks passed (9 samples)" in text
    # Each of the five checks has its own PASS line, with its error within its tolerance.
    rows = {line.split()[1]: line.split() for line in text.splitlines()
            if line.startswith(("PASS", "FAIL"))}
    assert list(rows) == ["torques", "oracle", "replay", "balance", "dae"]
    for name, row in rows.items():
        assert row[0] == "PASS" and float(row[2]) <= float(row[4]), (name, row)


def test_verify_result_errors(planned, tmp_path, capsys):
    task, out = planned
    summary = json.loads((out / "summary.json").read_text())
    for name, content, needle in [
            ("missing", None, "cannot read file"),
            ("not-json", "{", "not valid JSON"),
            ("no-spline", json.dumps({"status": "optimal"}), "not a planning result"),
            ("wrong-joints", json.dumps({**summary, "spline": {
                **summary["spline"], "values": [[0.0] * 3] * 7}}), "3 joints in the result"),
    ]:
        folder = tmp_path / name
        folder.mkdir()
        if content is not None:
            (folder / "summary.json").write_text(content)
        assert main(["verify", str(task), "--result", str(folder)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and needle in err and "summary.json" in err, err
