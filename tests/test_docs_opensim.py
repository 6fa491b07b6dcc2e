"""docs/opensim.md is run as written: its console commands (through the CLI's ``main``),
its files (``xml title="..."`` blocks) and its Python blocks, in order, in one folder.

The page imports OpenSim, so it runs in a separate process (:mod:`osim_oracle`: OpenSim's
bundled CasADi clashes with the ``casadi`` package in one process)."""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from osim_oracle import NO_OPENSIM, SKIP_REASON, opensim_pool

from fictload.cli import main

opensim_process = pytest.fixture(scope="module")(opensim_pool)

PAGE = ROOT / "docs" / "opensim.md"
_BLOCK = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```", re.S | re.M)


def blocks() -> list[tuple[str, str, str]]:
    """``(language, info, text)`` of every fenced block of the page, in order."""
    return [(m.group(1), m.group(2).strip(), m.group(3))
            for m in _BLOCK.finditer(PAGE.read_text())]


def run_page(folder: Path) -> dict:
    """Run the page in ``folder`` (in the OpenSim process); returns what the checks need:
    block counts, the JointReaction difference, the IK data and fictload's reading."""
    os.chdir(folder)
    (folder / "fictload").symlink_to(ROOT / "fictload")  # the page's relative paths
    namespace: dict = {}
    ran = {"console": 0, "python": 0, "xml": 0}
    for language, info, text in blocks():
        if language == "console":
            lines = text.splitlines()
            for k, line in enumerate(lines):
                if not line.startswith("$ fictload "):
                    continue
                out = io.StringIO()
                with contextlib.redirect_stdout(out):
                    code = main(shlex.split(line[len("$ fictload "):]))
                assert code == 0, line
                shown = [x for x in lines[k + 1:] if not x.startswith("$ ")]
                if shown:  # the output the page shows is the output
                    assert out.getvalue().splitlines()[:len(shown)] == shown
                ran["console"] += 1
        elif language == "xml":
            name = re.search(r'title="([^"]+)"', info).group(1)
            (folder / name).write_text(text)
            ran["xml"] += 1
        elif language == "python":
            exec(compile(text, f"{PAGE.name} block", "exec"), namespace)
            ran["python"] += 1
    import opensim

    from fictload.planning.storage import read_storage_motion

    names = list(namespace["human"].names)
    ik = opensim.TimeSeriesTable("ik.mot")  # OpenSim's own reading of its IK result
    fitted = opensim.TimeSeriesTable("from_ik/motion.sto")
    return {"ran": ran, "worst": namespace["worst"], "names": names,
            "q_true": namespace["q_true"],
            "q_fictload": read_storage_motion("ik.mot", names, [True] * len(names))[1],
            "ik_labels": list(ik.getColumnLabels()), "ik_degrees": ik.getMatrix().to_numpy(),
            "fitted": fitted.getMatrix().to_numpy()}


@pytest.mark.slow  # 8-12 s here: two fictload loads runs, AnalyzeTool, OpenSim's IK
@pytest.mark.skipif(NO_OPENSIM, reason=SKIP_REASON)
def test_page_runs(tmp_path, opensim_process):
    got = opensim_process.submit(run_page, tmp_path).result()
    assert got["ran"] == {"console": 3, "python": 3, "xml": 1}
    print("docs JointReaction difference", got["worst"])
    assert got["worst"] < 1e-6  # JointReaction = fictload's constraint loads [N, N m]
    assert (tmp_path / "from_ik" / "constraint_loads.sto").is_file()
    # fictload reads OpenSim's IK result as OpenSim does, bit for bit.
    assert got["ik_labels"] == got["names"]
    assert np.array_equal(got["q_fictload"], np.radians(got["ik_degrees"]))
    # OpenSim's IK recovered the motion the markers came from, as the page says.
    fit = np.abs(got["q_fictload"] - got["q_true"]).max()
    print("docs IK fit", fit)
    assert fit < 0.02
    assert np.abs(got["fitted"] - got["q_fictload"]).max() < 0.02  # GCV smooths IK jitter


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
