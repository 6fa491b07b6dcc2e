"""Tests written against the mutants that survived the second measurement (scripts/mutation,
benchmarks/mutation.md, 2026-12-18 afternoon): each pins a requirement the suite left open."""

from __future__ import annotations

import numpy as np
import pytest

from fictload import ExternalLoad, model_from_table
from fictload.mechanics.verify import Verifier, sine_motion
from fictload.models.bundled import PAPER_3R_FICTITIOUS, bundled_table


@pytest.mark.parametrize(("duration", "samples"), [(2.0, 5), (0.5, 3)])
def test_verifier_run_samples_the_whole_motion_from_time_zero(duration, samples):
    """``Verifier.run``: its checks on ``samples`` uniform times over [0, duration] (the
    start of the motion, where a planned motion is pinned to its first path point, is
    one of them), and the replay over the same duration."""
    table = bundled_table("planar3r")
    original = model_from_table(table)
    extended = model_from_table(table, PAPER_3R_FICTITIOUS)
    motion = sine_motion(original.lower, original.upper, duration)
    asked: list[np.ndarray] = []

    def recorded(t):
        asked.append(np.array(t, dtype=float, copy=True))
        return motion(t)

    verifier = Verifier(original, extended, (ExternalLoad("j3_link", force=(-50.0, 0, 0)),))
    checks = verifier.run(recorded, duration, samples=samples, replay=False)
    assert [c.name for c in checks] == ["torques", "oracle", "balance", "dae"]
    assert all(c.passed for c in checks), checks
    assert len(asked) == 1
    np.testing.assert_array_equal(asked[0], np.linspace(0.0, duration, samples))
    assert asked[0][0] == 0.0 and asked[0][-1] == duration
    assert f"over {samples} samples" in checks[0].detail
