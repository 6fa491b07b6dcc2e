"""Imports stay lazy: ``import fictload`` and the CLI's start-up pull in no heavy stack, and
importing the solvers has no side effect (ProxSuite's build is chosen on first use)."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("yourdfpy", "trimesh", "networkx", "matplotlib", "scipy.interpolate", "casadi",
         "proxsuite", "pinocchio")


def imported_after(statement: str) -> set[str]:
    program = f"import sys, json\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    run = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                         check=True)
    return set(json.loads(run.stdout))


def test_import_fictload_and_the_cli_load_no_heavy_stack():
    for statement in ("import fictload", "import fictload.cli"):
        assert not imported_after(statement) & set(HEAVY), statement


def test_solvers_import_without_proxsuite_or_casadi():
    loaded = imported_after("import fictload.solvers.sqp, fictload.solvers.ipopt")
    assert "proxsuite" not in loaded and "casadi" not in loaded
