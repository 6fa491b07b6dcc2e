"""docs/opensim.md is run as written: its console commands (through the CLI's ``main``),
its files (``xml title="..."`` blocks) and its Python blocks, in order, in one folder."""

from __future__ import annotations

import os
import re
import shlex

import numpy as np
import pytest
from helpers import ROOT

from fictload.cli import main

pytest.importorskip("opensim", reason="OpenSim is not installed (pip install "
                                      "fictload[opensim]); docs/opensim.md runs it")

PAGE = ROOT / "docs" / "opensim.md"
_BLOCK = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```", re.S | re.M)


def blocks() -> list[tuple[str, str, str]]:
    """``(language, info, text)`` of every fenced block of the page, in order."""
    return [(m.group(1), m.group(2).strip(), m.group(3))
            for m in _BLOCK.finditer(PAGE.read_text())]


def test_page_runs(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fictload").symlink_to(ROOT / "fictload")  # the page's relative paths
    namespace: dict = {}
    ran = {"console": 0, "python": 0, "xml": 0}
    for language, info, text in blocks():
        if language == "console":
            lines = text.splitlines()
            for k, line in enumerate(lines):
                if not line.startswith("$ fictload "):
                    continue
                capsys.readouterr()
                assert main(shlex.split(line[len("$ fictload "):])) == 0, line
                out = capsys.readouterr().out.splitlines()
                shown = [x for x in lines[k + 1:] if not x.startswith("$ ")]
                if shown:  # the output the page shows is the output
                    assert out[:len(shown)] == shown
                ran["console"] += 1
        elif language == "xml":
            name = re.search(r'title="([^"]+)"', info).group(1)
            (tmp_path / name).write_text(text)
            ran["xml"] += 1
        elif language == "python":
            exec(compile(text, f"{PAGE.name} block", "exec"), namespace)
            ran["python"] += 1
    assert ran == {"console": 3, "python": 3, "xml": 1}
    print("docs JointReaction difference", namespace["worst"])
    assert namespace["worst"] < 1e-6  # JointReaction = fictload's constraint loads
    assert (tmp_path / "from_ik" / "constraint_loads.sto").is_file()
    # OpenSim's IK recovered the motion the markers came from, and fictload read it so.
    from fictload.planning.storage import read_storage_motion

    names = list(namespace["human"].names)
    _, q_ik = read_storage_motion(tmp_path / "ik.mot", names, [True] * len(names))
    print("docs IK fit", np.abs(q_ik - namespace["q_true"]).max())
    assert np.abs(q_ik - namespace["q_true"]).max() < 0.02
    import opensim

    table = opensim.TimeSeriesTable(str(tmp_path / "ik.mot"))  # OpenSim's own reading
    assert list(table.getColumnLabels()) == names
    assert np.array_equal(q_ik, np.radians(table.getMatrix().to_numpy()))
    traj = opensim.TimeSeriesTable(str(tmp_path / "from_ik" / "motion.sto"))
    q_read = traj.getMatrix().to_numpy()
    assert np.abs(q_read - q_ik).max() < 0.02  # GCV smooths the IK jitter, no more
    assert os.path.getsize(tmp_path / "planar3r_loads.mot") > 0


def test_page_error_line_is_the_real_one(tmp_path, capsys):
    """The error the page quotes for an unmatched coordinate is what fictload prints."""
    shown = next(t for lang, _, t in blocks() if lang == "text").strip()
    mot = tmp_path / "ik.mot"
    mot.write_text("ik\ninDegrees=yes\nendheader\ntime\tpelvis_tx\tspine1_lat\n"
                   "0\t0\t0\n1\t0\t0\n")
    assert main(["loads", "human21", "--motion", str(mot), "-f", "elbow_flex",
                 "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().replace(str(tmp_path) + "/", "")
    assert err.startswith(shown.removesuffix("..."))
    assert not (tmp_path / "out").exists()
