"""Every script in examples/ runs, succeeds, prints what it promises and writes nothing.

Like Pinocchio's examples (registered as tests), the examples cannot drift from the API.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
EXPECTED = {
    "constraint_loads.py": ["values [N]: [10000.     98.1]", "gravity"],
    "extend_to_urdf.py": ["j3_fict_fx", "nq = 5"],
    "plan_pull.py": ["optimal", "peak constraint loads at j3"],
    "urdf_robot.py": ["5 fictitious", "data.f oracle"],
    "verify_extension.py": ["PASS dae"],
}


def test_every_example_has_expectations() -> None:
    assert {p.name for p in EXAMPLES} == set(EXPECTED)


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script: Path, tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for fragment in EXPECTED[script.name]:
        assert fragment in proc.stdout, (fragment, proc.stdout)
    assert list(tmp_path.iterdir()) == [], "an example wrote into the working directory"
