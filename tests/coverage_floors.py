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

GAPS: dict[str, float] = {}
"""User-facing modules measured below :data:`MODULE_FLOOR` (module -> its floor [%]): none.

The two listed before (2026-12-18 morning) are closed: ``view/browser.py`` read 57.0 %
because coverage did not follow Playwright's greenlets (``concurrency`` in pyproject's
``[tool.coverage.run]`` now does; its error branches have tests in
``tests/test_browser_driver.py``), and ``planning/storage.py`` (84.6 %) has its header
forms and refusals in ``tests/test_storage_errors.py``. Both measured at 100.0 % on the
fast suite plus the browser tests (2026-12-18 afternoon, benchmarks/coverage.md)."""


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
