"""Loads along a recorded motion (fictload.planning.recorded, ``fictload loads``)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, read_columns

from fictload.cli import main
from fictload.mechanics.constraints import ConstraintLoadSolver
from fictload.mechanics.verify import embed
from fictload.planning.bspline import BSplineBasis
from fictload.planning.recorded import motion_loads, read_loads, read_motion
from fictload.planning.smoothing import smoothing_splines
from fictload.robot.fictitious import parse_request
from fictload.robot.loading import load_models

MOTIONS = ROOT / "fictload" / "motions"
PLANAR3R = ROOT / "fictload" / "models" / "planar3r.yaml"
RECORDED = MOTIONS / "planar3r_pull_1N_recorded.csv"
LOADS = MOTIONS / "planar3r_pull_1N_loads.yaml"


@pytest.fixture(scope="module")
def planned():
    """The planned 3R motion the bundled recording was made from, and its true loads."""
    ref = json.loads((MOTIONS / "planar3r_pull_1N_plan.json").read_text())
    extended, original = load_models(PLANAR3R, [parse_request("j3:fx,fy")])
    basis = BSplineBasis(degree=ref["degree"], n_control=ref["control_points"],
                         duration=ref["duration"])
    P = np.array(ref["values"])

    def motion(t):
        return tuple(b @ P for b in basis.matrices(np.asarray(t, dtype=float)))

    return ref, extended, original, motion, read_loads(LOADS)


def _write(path: Path, t: np.ndarray, joints: list[str], q, qd=None, qdd=None) -> Path:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        header = ["t", *(f"q:{j}" for j in joints)]
        blocks = [t[:, None], q]
        for key, block in (("qd", qd), ("qdd", qdd)):
            if block is not None:
                header += [f"{key}:{j}" for j in joints]
                blocks.append(block)
        writer.writerow(header)
        writer.writerows(np.hstack(blocks).tolist())
    return path


def test_exact_with_derivatives_and_data_f_oracle(planned, tmp_path):
    """Given q, q', q'' the loads at the samples are exactly the planned ones, and the
    fictitious-joint forces agree with the original model's data.f (verify's oracle)."""
    ref, extended, original, motion, loads = planned
    t = np.linspace(0.0, ref["duration"], 41)
    q, qd, qdd = motion(t)
    path = _write(tmp_path / "m.csv", t, ref["joints"], q, qd, qdd)
    result = motion_loads(extended, original, read_motion(path, ref["joints"]), loads)
    got = result.constraint_loads(t)["j3"]
    want = ConstraintLoadSolver(extended, loads).solve(
        embed(extended, q), embed(extended, qd), embed(extended, qdd))["j3"]
    scale = np.abs(want.values).max()
    assert np.abs(got.values - want.values).max() <= 1e-9 * scale
    assert np.abs(got.wrench - want.wrench).max() <= 1e-9 * np.abs(want.wrench).max()
    # The split by source sums to the wrench.
    total = sum(got.by_source.values())
    assert np.abs(total - got.wrench).max() <= 1e-9 * np.abs(got.wrench).max()
    checks = {c.name: c for c in result.verify(samples=21, replay=False)}
    assert checks["oracle"].passed and checks["oracle"].error <= 1e-9, checks["oracle"].line()
    assert all(c.passed for c in checks.values()), [c.line() for c in checks.values()]


def test_bundled_noisy_recording_recovers_planned_loads(planned):
    """0.002 rad of noise at 100 Hz; GCV-smoothed quintic spline: measured max error 6.1 N
    (5.3 % of the 114 N peak), rms 1.7 N (1.5 %). Bounds with margin: 8 % and 3 %."""
    ref, extended, original, motion, loads = planned
    rec = read_motion(RECORDED, ref["joints"])
    assert rec.qd is None and len(rec.times) == 201
    result = motion_loads(extended, original, rec, loads)
    t = rec.times
    want = ConstraintLoadSolver(extended, loads).solve(*(embed(extended, x)
                                                         for x in motion(t)))["j3"]
    got = result.constraint_loads(t)["j3"]
    peak = np.abs(want.values).max()
    err = np.abs(got.values - want.values)
    assert err.max() <= 0.08 * peak, f"max error {err.max():.3g} N of peak {peak:.3g} N"
    assert np.sqrt((err**2).mean()) <= 0.03 * peak
    # Against the noise-free samples the angles are within a few noise levels.
    assert np.abs(result.profiles(t)[0] - motion(t)[0]).max() <= 4 * ref["noise"]


def test_smoothing_spline_interpolates_at_zero_and_gcv_beats_interpolation():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 101)
    clean = np.sin(2 * np.pi * t)[:, None]
    noisy = clean + rng.normal(0, 1e-3, clean.shape)
    exact, _ = smoothing_splines(t, noisy, lam=0.0)
    assert np.abs(exact[0](t) - noisy[:, 0]).max() <= 1e-8
    smooth, (lam,) = smoothing_splines(t, noisy)
    acc_true = -(2 * np.pi) ** 2 * clean[:, 0]
    err_gcv = np.abs(smooth[0].derivative(2)(t[10:-10]) - acc_true[10:-10]).max()
    err_raw = np.abs(exact[0].derivative(2)(t[10:-10]) - acc_true[10:-10]).max()
    assert lam > 0 and err_gcv < 0.1 * err_raw, (err_gcv, err_raw)


def test_cli_loads_csv_and_folder(tmp_path, capsys):
    out = tmp_path / "loads.csv"
    code = main(["loads", str(PLANAR3R), "--motion", str(RECORDED), "-f", "j3:fx,fy",
                 "--loads", str(LOADS), "-o", str(out)])
    assert code == 0
    with out.open() as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert len(rows) == 202
    for name in ("t", "tau:j1", "tau:j3_fict_fx", "j3:fx", "j3:fy", "j3:world_mz",
                 "j3:gravity:fx", "j3:external:fy", "j3:inertial:fx"):
        assert name in header, name
    data = np.array(rows[1:], dtype=float)
    parts = sum(data[:, header.index(f"j3:{s}:fx")] for s in ("gravity", "external",
                                                               "inertial"))
    assert np.allclose(parts, data[:, header.index("j3:fx")], rtol=1e-8, atol=1e-8)
    # fictitious tau is the constraint-load component
    assert np.allclose(data[:, header.index("tau:j3_fict_fx")], data[:, header.index("j3:fx")])
    folder = tmp_path / "run"
    assert main(["loads", str(PLANAR3R), "--motion", str(RECORDED), "-f", "j3:fx,fy",
                 "--loads", str(LOADS), "-o", str(folder), "--no-plots"]) == 0
    assert {"summary.json", "model.urdf", "trajectory.csv", "trajectory_dense.csv",
            "constraint_loads.csv", "constraint_loads_dense.csv"} <= {
        p.name for p in folder.iterdir()}
    # The folder's tables hold the same loads as the single CSV, at the recorded times.
    loads, motion = (read_columns(folder / f"{n}.csv") for n in ("constraint_loads",
                                                                  "trajectory"))
    np.testing.assert_allclose(loads["t"], data[:, 0], atol=1e-6)
    np.testing.assert_allclose(motion["t"], data[:, 0], atol=1e-6)
    for name in ("j3:fx", "j3:fy", "j3:world_mz", "j3:gravity:fx"):
        np.testing.assert_allclose(loads[name], data[:, header.index(name)], rtol=1e-9,
                                   atol=1e-9)
    np.testing.assert_allclose(motion["tau:j1"], data[:, header.index("tau:j1")], rtol=1e-9)
    dense = read_columns(folder / "constraint_loads_dense.csv")
    assert dense["t"][0] == 0.0 and dense["t"][-1] == pytest.approx(data[-1, 0], abs=1e-6)
    # Between the samples the dense loads stay within the sampled loads' range (+10 %).
    span = np.ptp(data[:, header.index("j3:fx")])
    assert np.all(np.abs(dense["j3:fx"]) <= np.abs(data[:, header.index("j3:fx")]).max()
                  + 0.1 * span)
    assert json.loads((folder / "summary.json").read_text())["scene"]["loads"][0]["force"] \
        == [-1.0, 0.0, 0.0]


@pytest.mark.parametrize("text, message", [
    ("t,j1,j2\n0,0,0\n1,0,0\n", "no column j3 or q:j3"),
    ("t,j1,j2,j3\n0,0,0,0\n0,1,1,1\n1,0,0,0\n", "times must increase: sample 2"),
    ("t,j1,j2,j3,qd:j1\n0,0,0,0,0\n1,0,0,0,0\n", "qd:<joint> and qdd:<joint> for every"),
    ("t,j1,j2,j3\n0,0,0,x\n1,0,0,0\n", "not a numeric table"),
])
def test_bad_motion_files_exit_2_naming_the_file(tmp_path, capsys, text, message):
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    out = tmp_path / "out.csv"
    code = main(["loads", str(PLANAR3R), "--motion", str(bad), "-f", "j3", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and str(bad) in err and message in err, err
    assert not out.exists()


def test_loads_needs_fictitious(tmp_path, capsys):
    out = tmp_path / "x.csv"
    assert main(["loads", str(PLANAR3R), "--motion", str(RECORDED), "-o", str(out)]) == 2
    assert "--fictitious" in capsys.readouterr().err
    assert not out.exists()
