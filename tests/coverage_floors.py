"""Branch-coverage floors per module, checked after ``./scripts/coverage report``.

Run from the repository's top folder on the combined data of the fast and the slow suite
(``.ci/run``'s coverage stage). Every module users reach must keep at least
:data:`MODULE_FLOOR`; the modules below it today are listed in :data:`GAPS` with their
measured value as their own floor (so they cannot drop further, and raising them is
noticed), and the benchmark runners are exempt. The total's floor is
``[tool.coverage.report] fail_under`` in pyproject.toml, enforced by ``coverage report``.
Exit status 1 names every module under its floor.
"""

from __future__ import annotations

import json
import subprocess
import sys

MODULE_FLOOR = 85.0
"""Branch coverage [%] every user-facing module keeps."""

EXEMPT = ("fictload/benchmarks/", "fictload/paper.py")
"""Benchmark and reproduction runners (scripts/bench_*.py, scripts/make_figures.py): they
are measured, but timed runs are their tests, not the suite."""

GAPS: dict[str, float] = {"fictload/view/browser.py": 56.0,
                          "fictload/planning/storage.py": 84.0}
"""User-facing modules measured below :data:`MODULE_FLOOR` (module -> its floor [%]).

Measured on a clean clone, fast + slow suite (2026-12-18), each floor a point under it
(timing-dependent branches):

* ``view/browser.py`` (57.0 %): the headless-Chromium screenshot path runs in the slow view
  tests only, and its error branches (no browser, a page that does not load) in no test;
* ``planning/storage.py`` (84.6 %): the OpenSim Storage reader's rarer header forms and
  error branches."""


def main() -> int:
    report = json.loads(subprocess.run(
        [sys.executable, "-m", "coverage", "json", "-q", "-o", "-"], check=True,
        capture_output=True, text=True).stdout)
    failures = []
    for name, data in sorted(report["files"].items()):
        if name.startswith(EXEMPT):
            continue
        summary = data["summary"]
        covered = summary["covered_lines"] + summary["covered_branches"]
        total = summary["num_statements"] + summary["num_branches"]
        percent = 100.0 * covered / total if total else 100.0
        floor = GAPS.get(name, MODULE_FLOOR)
        if percent + 1e-9 < floor:
            failures.append(f"{name}: {percent:.1f} % branch coverage, floor {floor:.1f} %")
    for line in failures:
        print(f"coverage floor: {line}", file=sys.stderr)
    if not failures:
        print(f"coverage floors: every module at or above its floor ({MODULE_FLOOR:g} %, "
              f"{len(GAPS)} listed gaps, runners exempt)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
