"""Sweep scaling benchmark: the same 8-case sweep with 1 and 2 local workers and on a
2-worker Dask scheduler, as a user runs it (a fresh ``fictload sweep`` process each time).

Configurations, run round-robin (so that machine load affects them alike):

* ``--workers 1``: the cases one by one in the command's own process (no Dask);
* ``--workers 2``: a ``LocalCluster`` of two long-lived worker processes, started by
  the command (its start-up is part of the time);
* ``--scheduler``: an existing cluster (``dask scheduler`` and two one-thread ``dask
  worker`` processes on 127.0.0.1, started before the clock and not warmed up).

Each run's time is the whole command's wall time. The cases' own plan times are the
``plan_s`` of their completion markers (the ``plan`` call alone, on the worker); the
per-case overhead is ``(time x workers - sum of plan times) / cases``: the worker-seconds
per case not spent planning (start-up, imports, validation, transfer, writing), and
``time - sum of plan times / workers`` is the sweep's wall-clock overhead.

Run through ``scripts/bench_sweep.py [--repeats 2]``; writes benchmarks/sweep.json and
benchmarks/sweep.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from . import record
from .loopback import LoopbackCluster

TASK = "planar3r_pull_10kN_j1_8700_fict"
SETS = "loads[0].force[0]=-9300:-10000:8"  # 8 cases, all optimal
CASES = 8
TARGET = 1.6  # cases/s with 2 workers over 1 worker, on 2 quiet cores


def _load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def _sweep(out: Path, extra: list[str]) -> dict[str, Any]:
    """Run one sweep command into ``out``; its time, plan times and load."""
    argv = [sys.executable, "-m", "fictload.cli", "sweep", TASK, "--set", SETS, "-o",
            str(out), "--no-plots", "--quiet", *extra]
    load = _load()
    started = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True, timeout=1800,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    elapsed = time.perf_counter() - started
    if done.returncode not in (0, 1):  # 1: some case not optimal, still a timed sweep
        raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: {done.stderr}")
    rows = [json.loads(p.read_text())["row"] for p in sorted(out.glob("case_*/sweep_case.json"))]
    if len(rows) != CASES:
        raise RuntimeError(f"{out}: {len(rows)} finished cases, expected {CASES}")
    return {"time_s": elapsed, "plan_s": [r["plan_s"] for r in rows],
            "statuses": [r["status"] for r in rows],
            "workers_used": len({r["worker"] for r in rows}), "load_before": load,
            "load_after": _load()}


def _autogroup() -> bool | None:
    """Whether Linux shares the CPU fairly between sessions (``sched_autogroup``)."""
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return None


def run(repeats: int = 1) -> dict[str, Any]:
    """Time the three configurations ``repeats`` times each, round-robin."""
    head = record.header()
    runs: dict[str, list[dict[str, Any]]] = {"workers 1": [], "workers 2": [],
                                             "scheduler 2": []}
    with tempfile.TemporaryDirectory(prefix="fictload-bench-sweep-") as tmp, \
            LoopbackCluster(Path(tmp) / "cluster") as cluster:
        address = cluster.start_scheduler()
        for name in ("w0", "w1"):
            cluster.start_worker(name)
        cluster.wait_workers(2)
        for repeat in range(repeats):
            for label, extra in (("workers 1", ["--workers", "1"]),
                                 ("workers 2", ["--workers", "2"]),
                                 ("scheduler 2", ["--scheduler", address])):
                out = Path(tmp) / f"{label.replace(' ', '_')}_{repeat}"
                result = _sweep(out, extra)
                print(f"{label}: {result['time_s']:.1f} s (load {result['load_before']:.1f})",
                      file=sys.stderr, flush=True)
                runs[label].append(result)
    summary = {}
    for label, results in runs.items():
        workers = 1 if label == "workers 1" else 2
        best = min(results, key=lambda r: r["time_s"])
        plan = sum(best["plan_s"])
        summary[label] = {
            "workers": workers, "time_s": best["time_s"],
            "median_time_s": statistics.median(r["time_s"] for r in results),
            "cases_per_s": CASES / best["time_s"], "plan_sum_s": plan,
            "plan_median_s": statistics.median(best["plan_s"]),
            "overhead_per_case_s": (best["time_s"] * workers - plan) / CASES,
            "wall_overhead_s": best["time_s"] - plan / workers,
            "workers_used": best["workers_used"]}
    base = summary["workers 1"]["cases_per_s"]
    for entry in summary.values():
        entry["speedup"] = entry["cases_per_s"] / base
    return {**head, "task": TASK, "sets": SETS, "cases": CASES, "repeats": repeats,
            "sched_autogroup": _autogroup(),
            "target_speedup": TARGET, "runs": runs, "summary": summary,
            "load_average_end": list(os.getloadavg())}


def markdown(data: dict[str, Any]) -> str:
    """The record as Markdown (generated; quoted by docs/sweeps.md)."""
    lines = ["# Sweep scaling", "",
             "Generated by `scripts/bench_sweep.py` (fictload.benchmarks.sweep); do not edit.",
             "", record.describe(data), "",
             f"The same {data['cases']}-case sweep, `fictload sweep {data['task']} --set "
             f"{data['sets']} --no-plots`, each run a fresh command; best of "
             f"{data['repeats']} (round-robin). Plan times are the cases' own `plan` calls "
             "on the workers; overhead per case = (time x workers - sum of plan times) / "
             "cases, in worker-seconds.", "",
             "| configuration | workers | time [s] | cases/s | vs --workers 1 | sum of plan "
             "times [s] | median plan [s] | overhead per case [s] | wall overhead [s] | "
             "load at start |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for label, s in data["summary"].items():
        best = min(data["runs"][label], key=lambda r: r["time_s"])
        lines.append(
            f"| `--{label.replace('scheduler 2', 'scheduler')}` | {s['workers']} | "
            f"{s['time_s']:.1f} | {s['cases_per_s']:.3f} | {s['speedup']:.2f}x | "
            f"{s['plan_sum_s']:.1f} | {s['plan_median_s']:.2f} | "
            f"{s['overhead_per_case_s']:.2f} | {s['wall_overhead_s']:.1f} | "
            f"{best['load_before']:.1f} |")
    two = data["summary"]["workers 2"]["speedup"]
    verdict = "met" if two >= data["target_speedup"] else "missed"
    lines += ["", f"Target: `--workers 2` >= {data['target_speedup']}x the cases/s of "
              f"`--workers 1` on 2 quiet cores: **{verdict}** ({two:.2f}x). Load average "
              f"at the end: {', '.join(f'{x:.1f}' for x in data['load_average_end'])} "
              f"on {data['machine']['cores']} cores" +
              (" (not quiet: other jobs shared the cores, so two workers did not have two "
               "free cores and the ratio is not the one 2 quiet cores give)."
               if data["machine"]["load_average"]
               and data["machine"]["load_average"][0] > 1.0 else "."),
              "", "`--workers 2` includes starting the local cluster (two worker processes "
              "and their imports); `--scheduler` uses a cluster started before the clock "
              "(its workers' first case still pays their imports)."]
    if data.get("sched_autogroup") and data["machine"]["load_average"] \
            and data["machine"]["load_average"][0] > 1.0:
        lines += ["", "This kernel shares the CPU fairly between *sessions* "
                  "(`sched_autogroup_enabled` = 1). On a busy machine the sweep command and "
                  "its local workers, one session, get about one session's share however "
                  "many workers it starts, so `--workers 2` can hardly beat `--workers 1` "
                  "there (its median plan time grows instead); the `--scheduler` workers, "
                  "started in sessions of their own, get a share each. On quiet cores the "
                  "shares do not bind and the rows measure the sweep itself."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Command line of ``scripts/bench_sweep.py``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--output", default=None, help="record folder (default benchmarks/)")
    parser.add_argument("--markdown-only", action="store_true",
                        help="re-render sweep.md from the existing sweep.json, no runs")
    args = parser.parse_args(argv)
    if args.markdown_only:
        folder = Path(args.output) if args.output else record.RECORDS
        data = json.loads((folder / "sweep.json").read_text())
        data.setdefault("sched_autogroup", _autogroup())
    else:
        data = run(args.repeats)
    text = markdown(data)
    paths = record.write("sweep", data, text, args.output)
    print(text)
    print("wrote " + ", ".join(map(str, paths)))
