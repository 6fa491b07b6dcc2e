"""Sweep scaling benchmark: two 8-case sweeps, each with 1 and 2 local workers and on a
2-worker Dask scheduler, as a user runs them (a fresh ``fictload sweep`` process each time).

The sweeps (:data:`SWEEPS`):

* ``arm`` (the target's sweep): a user sweeping the load magnitude on a 6-DOF arm — the
  paper's 1 N pull task (41 samples, 13 control points) on a planar 6-link arm with
  fictitious joints at j4, the pull from 250 N to 2000 N: cases of a few seconds each,
  the size of a sweep worth running in parallel;
* ``short``: the 3R 10 kN pull near its torque limits, cases of about one second: the
  sweep where the fixed overhead (start-up, the local cluster, the tail) shows most.

Configurations, run round-robin (so that machine load affects them alike):

* ``--workers 1``: the cases one by one in the command's own process (no Dask);
* ``--workers 2``: a ``LocalCluster`` of two long-lived worker processes, started by
  the command (its start-up is part of the time);
* ``--scheduler``: an existing cluster (``dask scheduler`` and two one-thread ``dask
  worker --preload fictload.sweep.preload`` processes on 127.0.0.1, as docs/sweeps.md
  recommends, started before the clock).

Each run's time is the whole command's wall time. The cases' own plan times are the
``plan_s`` of their completion markers (the ``plan`` call alone, on the worker); the
per-case overhead is ``(time x workers - sum of plan times) / cases``: the worker-seconds
per case not spent planning (start-up, imports, validation, transfer, writing, the
tail), and ``time - sum of plan times / workers`` is the sweep's wall-clock overhead.
*Start-up* is the time from the command's start to its first case's start (interpreter,
imports, case validation, the local cluster), *tail* from the last case's end to the
command's exit (the last case's transfer and folder, summary.csv, stopping the cluster).

Run through ``scripts/bench_sweep.py [--repeats 2] [--budget 230]`` (2 rounds, about 3.5
minutes on 2 quiet cores; a round that would pass the budget is not started); writes
benchmarks/sweep.json and benchmarks/sweep.md.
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

import yaml

from ..models.bundled import planar_chain
from ..names import resolve_task
from ..robot.dh_io import save_table
from . import record
from .loopback import LoopbackCluster

CASES = 8
TARGET = 1.6  # cases/s with 2 workers over 1 worker, on 2 quiet cores
TARGET_SWEEP = "arm"
BUDGET = 230.0  # [s]: no round is started that would end the benchmark later
CONFIGURATIONS = ("workers 1", "workers 2", "scheduler 2")


def arm_task(folder: Path) -> Path:
    """The ``arm`` sweep's task file in ``folder``: the paper's 1 N pull (its path,
    timing, discretisation and energy cost) on a planar 6-link arm (3 m, 30 kg shared
    evenly; :func:`fictload.models.bundled.planar_chain`) without torque limits, with
    fictitious joints (fx, fy) at j4 reporting the constraint force there."""
    model = folder / "planar6r.yaml"
    save_table(planar_chain(6), model)
    data = yaml.safe_load(resolve_task("planar3r_pull_1N_fict").read_text())
    data.update(model=model.name, end_effector={"link": "j6_link", "point": [0, 0, 0]},
                torque_limits=None,
                fictitious=[{"at": "j4", "components": ["fx", "fy"], "frame": "child"}])
    data["loads"][0]["link"] = "j6_link"
    path = folder / "planar6r_pull.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


#: name -> (what it is, task (bundled name, or a function writing the task file into a
#: folder), its --set). Each gives CASES cases.
SWEEPS: dict[str, tuple[str, Any, str]] = {
    "arm": ("6-DOF arm (planar 6R, 41 samples, 13 control points), pull 250-2000 N",
            arm_task, "loads[0].force[0]=-250:-2000:8"),
    "short": ("3R 10 kN pull (j1 8700), ~1 s cases", "planar3r_pull_10kN_j1_8700_fict",
              "loads[0].force[0]=-9300:-10000:8"),
}


def _load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def _sweep(task: str, sets: str, out: Path, extra: list[str]) -> dict[str, Any]:
    """Run one sweep command into ``out``; its time, plan times, start-up, tail, load."""
    argv = [sys.executable, "-m", "fictload.cli", "sweep", task, "--set", sets, "-o",
            str(out), "--no-plots", "--quiet", *extra]
    load = _load()
    began = time.time()
    started = time.perf_counter()
    code, stderr, cpu = _run_measured(argv)
    elapsed = time.perf_counter() - started
    ended = began + elapsed
    if code not in (0, 1):  # 1: some case not optimal, still a timed sweep
        raise RuntimeError(f"{' '.join(argv)} exited {code}: {stderr}")
    rows = [json.loads(p.read_text())["row"] for p in sorted(out.glob("case_*/sweep_case.json"))]
    if len(rows) != CASES:
        raise RuntimeError(f"{out}: {len(rows)} finished cases, expected {CASES}")
    return {"time_s": elapsed, "cpu_s": cpu, "plan_s": [r["plan_s"] for r in rows],
            "statuses": [r["status"] for r in rows],
            "startup_s": min(r["started_at"] for r in rows) - began,
            "tail_s": ended - max(r["ended_at"] for r in rows),
            "workers_used": len({r["worker"] for r in rows}), "load_before": load,
            "load_after": _load()}


def _run_measured(argv: list[str], poll: float = 0.2) -> tuple[int, str, float]:
    """Run ``argv``; its exit code, stderr, and the CPU time [s] of its process tree (the
    command, the fork server, the workers; sampled every ``poll`` seconds, so a process
    loses at most its last ``poll`` seconds: idle workers stopping at the end)."""
    import psutil  # a dependency of Dask's distributed, which the sweeps need

    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err, text=True,
                                env={**os.environ, "OMP_NUM_THREADS": "1"})
        root = psutil.Process(proc.pid)
        cpu: dict[int, float] = {}
        deadline = time.monotonic() + 1800
        while proc.poll() is None:
            if time.monotonic() > deadline:
                proc.kill()
                raise RuntimeError(f"{' '.join(argv)}: no end within 1800 s")
            try:
                procs = [root, *root.children(recursive=True)]
            except psutil.Error:  # the command just ended
                procs = []
            for each in procs:
                try:
                    times = each.cpu_times()
                    cpu[each.pid] = times.user + times.system
                except psutil.Error:
                    pass
            time.sleep(poll)
        err.seek(0)
        return proc.returncode, err.read(), sum(cpu.values())


def _autogroup() -> bool | None:
    """Whether Linux shares the CPU fairly between sessions (``sched_autogroup``)."""
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return None


def _summary(results: list[dict[str, Any]], workers: int) -> dict[str, Any]:
    best = min(results, key=lambda r: r["time_s"])
    plan = sum(best["plan_s"])
    return {"workers": workers, "time_s": best["time_s"], "cpu_s": best.get("cpu_s"),
            "median_time_s": statistics.median(r["time_s"] for r in results),
            "cases_per_s": CASES / best["time_s"], "plan_sum_s": plan,
            "plan_median_s": statistics.median(best["plan_s"]),
            "overhead_per_case_s": (best["time_s"] * workers - plan) / CASES,
            "wall_overhead_s": best["time_s"] - plan / workers,
            "startup_s": best["startup_s"], "tail_s": best["tail_s"],
            "load_before": best["load_before"], "workers_used": best["workers_used"]}


def run(repeats: int = 2, sweeps: tuple[str, ...] = tuple(SWEEPS),
        budget: float = BUDGET) -> dict[str, Any]:
    """Time the configurations of every sweep ``repeats`` times each, round-robin; a
    round that would end after ``budget`` [s] (judged by the slowest round so far) is not
    started (the record says how many ran)."""
    head = record.header()
    began = time.perf_counter()
    runs: dict[str, dict[str, list[dict[str, Any]]]] = {
        s: {c: [] for c in CONFIGURATIONS} for s in sweeps}
    tasks: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="fictload-bench-sweep-") as tmp, \
            LoopbackCluster(Path(tmp) / "cluster") as cluster:
        address = cluster.start_scheduler()
        for name in ("w0", "w1"):
            cluster.start_worker(name, preload=Path("fictload.sweep.preload"))
        cluster.wait_workers(2)
        for name in sweeps:
            task = SWEEPS[name][1]
            tasks[name] = str(task(Path(tmp)) if callable(task) else task)
        rounds: list[float] = []
        for repeat in range(repeats):
            if rounds and time.perf_counter() - began + max(rounds) > budget:
                print(f"sweep benchmark: stopping after {repeat} rounds (--budget "
                      f"{budget:g} s)", file=sys.stderr, flush=True)
                break
            round_started = time.perf_counter()
            for name in sweeps:
                for label, extra in (("workers 1", ["--workers", "1"]),
                                     ("workers 2", ["--workers", "2"]),
                                     ("scheduler 2", ["--scheduler", address])):
                    out = Path(tmp) / f"{name}_{label.replace(' ', '_')}_{repeat}"
                    result = _sweep(tasks[name], SWEEPS[name][2], out, extra)
                    print(f"{name}, {label}: {result['time_s']:.1f} s (load "
                          f"{result['load_before']:.1f})", file=sys.stderr, flush=True)
                    runs[name][label].append(result)
            rounds.append(time.perf_counter() - round_started)
    summary: dict[str, dict[str, Any]] = {}
    for name, by_label in runs.items():
        summary[name] = {label: _summary(results, 1 if label == "workers 1" else 2)
                         for label, results in by_label.items()}
        base = summary[name]["workers 1"]["cases_per_s"]
        for entry in summary[name].values():
            entry["speedup"] = entry["cases_per_s"] / base
    return {**head, "sweeps": {n: {"what": SWEEPS[n][0], "sets": SWEEPS[n][2],
                                   "task": (Path(tasks[n]).name if callable(SWEEPS[n][1])
                                            else tasks[n])} for n in sweeps},
            "cases": CASES, "repeats": len(rounds), "repeats_asked": repeats,
            "budget_s": budget, "target_sweep": TARGET_SWEEP,
            "sched_autogroup": _autogroup(), "target_speedup": TARGET, "runs": runs,
            "summary": summary, "bench_wall_s": time.perf_counter() - began,
            "load_average_end": list(os.getloadavg())}


def _table(data: dict[str, Any], name: str) -> list[str]:
    sweep = data["sweeps"][name]
    lines = [f"### `{name}`: {sweep['what']}", "",
             f"`fictload sweep {sweep['task']} --set {sweep['sets']} --no-plots`", "",
             "| configuration | workers | time [s] | cases/s | vs --workers 1 | sum of plan "
             "times [s] | median plan [s] | overhead per case [s] | wall overhead [s] | "
             "start-up [s] | tail [s] | CPU [s] | load at start |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for label, s in data["summary"][name].items():
        lines.append(
            f"| `--{label.replace('scheduler 2', 'scheduler')}` | {s['workers']} | "
            f"{s['time_s']:.1f} | {s['cases_per_s']:.3f} | {s['speedup']:.2f}x | "
            f"{s['plan_sum_s']:.1f} | {s['plan_median_s']:.2f} | "
            f"{s['overhead_per_case_s']:.2f} | {s['wall_overhead_s']:.1f} | "
            f"{s['startup_s']:.1f} | {s['tail_s']:.1f} | "
            f"{'–' if s.get('cpu_s') is None else format(s['cpu_s'], '.1f')} | "
            f"{s['load_before']:.1f} |")
    return lines


def markdown(data: dict[str, Any]) -> str:
    """The record as Markdown (generated; quoted by docs/sweeps.md)."""
    lines = ["# Sweep scaling", "",
             "Generated by `scripts/bench_sweep.py` (fictload.benchmarks.sweep); do not edit.",
             "", record.describe(data), "",
             f"Two {data['cases']}-case sweeps, each run as a fresh `fictload sweep` "
             f"command; best of {data['repeats']} (round-robin"
             + (f"; {data['repeats_asked']} asked, the next would have passed the "
                f"{data['budget_s']:g} s budget"
                if data.get("repeats_asked", data["repeats"]) > data["repeats"] else "")
             + f"; the whole benchmark took {data['bench_wall_s'] / 60:.1f} min). Plan "
             "times are the cases' own `plan` calls on the workers; overhead per case = "
             "(time x workers - sum of plan times) / cases, in worker-seconds; wall "
             "overhead = time - sum of plan times / workers; start-up = command start to "
             "the first case's start (interpreter, imports, validation, the local "
             "cluster); tail = the last case's end to the command's exit; CPU = the CPU "
             "time of the command's process tree (the command, the fork server, the "
             "workers; not the existing cluster's), which other jobs on the machine "
             "change far less than the wall times.", ""]
    for name in data["sweeps"]:
        lines += [*_table(data, name), ""]
    target = data["target_sweep"]
    two = data["summary"][target]["workers 2"]["speedup"]
    verdict = "met" if two >= data["target_speedup"] else "missed"
    busy = bool(data["machine"]["load_average"]) and data["machine"]["load_average"][0] > 1.0
    others = ", ".join(f"`{n}` {data['summary'][n]['workers 2']['speedup']:.2f}x"
                       for n in data["sweeps"] if n != target)
    lines += [f"Target: `--workers 2` >= {data['target_speedup']}x the cases/s of "
              f"`--workers 1` on 2 quiet cores, on the `{target}` sweep: **{verdict}** "
              f"({two:.2f}x{'; ' + others if others else ''}). Load average at the end: "
              f"{', '.join(f'{x:.1f}' for x in data['load_average_end'])} on "
              f"{data['machine']['cores']} cores" +
              (" (not quiet: other jobs shared the cores, so two workers did not have two "
               "free cores and the ratio is not the one 2 quiet cores give)." if busy
               else "."),
              "", f"Why `{target}` is the target's sweep: a parallel sweep is worth "
              "starting when its cases take seconds; with ~1 s cases (`short`) the fixed "
              "start-up and tail, which `--workers 1` pays too but shorter, are a larger "
              "share of the whole, so its ratio is lower for the same machinery.",
              "", "`--workers 2` includes starting the local cluster: its two workers are "
              "forked from a fork server that imports fictload while the command "
              "validates the cases; `--scheduler` uses a cluster started before the "
              "clock, its workers started with `--preload fictload.sweep.preload`."]
    if data.get("sched_autogroup") and busy:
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
    parser.add_argument("--repeats", type=int, default=2,
                        help="rounds of every sweep and configuration (default 2)")
    parser.add_argument("--budget", type=float, default=BUDGET,
                        help=f"seconds: start no round that would end later (default "
                             f"{BUDGET:g}; one round always runs)")
    parser.add_argument("--sweeps", default=",".join(SWEEPS),
                        help=f"comma list of sweeps to run (default: {','.join(SWEEPS)})")
    parser.add_argument("--output", default=None, help="record folder (default benchmarks/)")
    parser.add_argument("--markdown-only", action="store_true",
                        help="re-render sweep.md from the existing sweep.json, no runs")
    args = parser.parse_args(argv)
    if args.markdown_only:
        folder = Path(args.output) if args.output else record.RECORDS
        data = json.loads((folder / "sweep.json").read_text())
        data.setdefault("sched_autogroup", _autogroup())
    else:
        names = tuple(n.strip() for n in args.sweeps.split(",") if n.strip())
        unknown = [n for n in names if n not in SWEEPS]
        if unknown or TARGET_SWEEP not in names:
            parser.error(f"--sweeps: expected names of {', '.join(SWEEPS)} including "
                         f"{TARGET_SWEEP}, got {args.sweeps!r}")
        data = run(args.repeats, names, args.budget)
    text = markdown(data)
    paths = record.write("sweep", data, text, args.output)
    print(text)
    print("wrote " + ", ".join(map(str, paths)))
