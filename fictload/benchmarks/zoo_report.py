"""Verdicts and statistics of a zoo run, qpbenchmark-style, and the Markdown record.

**Expected verdict** of a task: its verdict by construction (:mod:`fictload.benchmarks.
zoo`); for an ``unknown`` task, ``feasible`` when some solver's result re-checks feasible
(:mod:`fictload.benchmarks.zoo_check`), else ``infeasible`` (presumed: no solver found a
feasible point).

**Success** of a solver on a task (the right verdict):

* expected ``feasible``: status ``optimal``, the re-check finds the motion feasible
  (largest scaled excess <= :data:`~fictload.benchmarks.zoo_check.FEASIBLE`), and the cost
  is within :data:`COST_TOLERANCE` of the best re-checked feasible cost of any solver;
* expected ``infeasible``: status ``infeasible``; for a path out of reach, also a
  ``rejected`` task whose message says the path is out of reach (``fictload plan``
  refuses it at setup with exit code 2, before any planning: a true and clear answer).

**Wrong verdicts** are the false claims among the failures: ``optimal`` on a task whose
motion does not re-check feasible or that is infeasible by construction,
``infeasible`` on a task that is feasible by construction or where some solver found a
feasible motion, and a task rejected at setup (e.g. a path point called out of reach)
when the generator's known motion tracks its whole path. Other failures
(``iteration_limit``, ``error``, ``timeout``, a local optimum costlier than the best)
are not successes but claim nothing false.

**Times**: the shifted geometric mean ``exp(mean(log(t + s))) - s`` with ``s`` =
:data:`SHIFT` (10 ms), over every task, of the solve time (what ``PlanResult.wall_time``
reports: the multi-start's short solves, the solve, phase-1 and restarts) and of the
end-to-end time (setup + solve, as the result reports them), with qpbenchmark's rule
that a task a solver did not succeed on counts at the deadline; also the whole process
(interpreter, imports, files). The worst ratio is the largest, over the tasks, of a
solver's time over the fastest solver's time on that task (the same counting).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from . import record
from .zoo_check import FEASIBLE

#: Shift of the shifted geometric mean [s].
SHIFT = 0.01
#: Relative cost gap to the best that still counts as the optimum.
COST_TOLERANCE = 1e-3


def shifted_geometric_mean(times: Sequence[float], shift: float = SHIFT) -> float:
    """``exp(mean(log(t + shift))) - shift`` [s] of ``times`` [s]."""
    if not times:
        return math.nan
    return math.exp(sum(math.log(t + shift) for t in times) / len(times)) - shift


def _feasible(entry: Mapping[str, Any]) -> bool:
    return entry.get("violation") is not None and entry["violation"] <= FEASIBLE


def judge(tasks: Sequence[Mapping[str, Any]], results: Mapping[str, Mapping[str, Any]]
          ) -> dict[str, dict[str, Any]]:
    """Per task: the expected verdict, the best cost, and per solver ``success``,
    ``wrong`` (a false claim) and ``cost_gap``.

    Args:
        tasks: The tasks' summaries (:meth:`ZooTask.as_dict`: ``name``, ``verdict``,
            ``recipe``).
        results: Task name -> solver -> record (:func:`fictload.benchmarks.zoo_run.run`).
    """
    out: dict[str, dict[str, Any]] = {}
    for task in tasks:
        runs = results.get(task["name"], {})
        costs = [e["cost"] for e in runs.values() if e.get("cost") is not None
                 and _feasible(e) and e["status"] in ("optimal", "iteration_limit", "error")]
        best = min(costs, default=None)
        expected = task["verdict"]
        if expected == "unknown":
            expected = "feasible" if best is not None else "infeasible"
        verdicts = {}
        for solver, e in runs.items():
            status = e["status"]
            gap = None
            if best is not None and e.get("cost") is not None and _feasible(e):
                gap = (e["cost"] - best) / max(abs(best), 1e-300)
            if expected == "feasible":
                success = status == "optimal" and _feasible(e) and gap is not None \
                    and gap <= COST_TOLERANCE
            else:
                success = status == "infeasible" or (
                    task["recipe"] == "out_of_reach" and status == "rejected"
                    and "out of reach" in e.get("message", ""))
            wrong = None
            if status == "optimal" and not _feasible(e):
                wrong = "optimal, but the re-check finds the motion infeasible"
            elif status == "optimal" and task["verdict"] == "infeasible":
                wrong = "optimal on a task infeasible by construction"
            elif status == "rejected" and task["recipe"] != "out_of_reach":
                wrong = ("rejected as out of reach, but the task's known motion tracks the "
                         "path" if "out of reach" in e.get("message", "") else
                         "rejected at setup")
            elif status == "infeasible" and expected == "feasible":
                wrong = ("infeasible on a task feasible by construction"
                         if task["verdict"] == "feasible" else
                         "infeasible, but another solver found a feasible motion")
            verdicts[solver] = {"status": status, "success": success, "wrong": wrong,
                                "cost_gap": gap}
        out[task["name"]] = {"expected": expected, "known": task["verdict"] != "unknown",
                             "best_cost": best, "solvers": verdicts}
    return out


def _time(entry: Mapping[str, Any], key: str, success: bool, deadline: float) -> float:
    if not success or entry.get(key) is None:
        return deadline
    return float(entry[key])


def summarise(tasks: Sequence[Mapping[str, Any]], results: Mapping[str, Mapping[str, Any]],
              solvers: Sequence[str], deadline: float) -> dict[str, Any]:
    """The per-solver table and the per-task verdicts (see the module docstring)."""
    verdicts = judge(tasks, results)
    table: dict[str, dict[str, Any]] = {}
    times: dict[str, dict[str, dict[str, float]]] = {}
    for solver in solvers:
        times[solver] = {}
        for task in tasks:
            e = results[task["name"]].get(solver, {"status": "missing"})
            ok = verdicts[task["name"]]["solvers"].get(solver, {}).get("success", False)
            if "setup_s" in e and e.get("solve_s") is not None:
                e = {**e, "end_to_end_s": e["setup_s"] + e["solve_s"]}
            times[solver][task["name"]] = {
                key: _time(e, key, ok, deadline)
                for key in ("solve_s", "end_to_end_s", "process_s")}
    for solver in solvers:
        rows = [verdicts[t["name"]]["solvers"].get(solver, {}) for t in tasks]
        entries = [results[t["name"]].get(solver, {}) for t in tasks]
        ratios = []
        for task in tasks:
            mine = times[solver][task["name"]]["solve_s"]
            fastest = min(times[s][task["name"]]["solve_s"] for s in solvers)
            ratios.append(((mine + SHIFT) / (fastest + SHIFT), task["name"]))
        worst = max(ratios)
        gaps = [r["cost_gap"] for r in rows if r.get("cost_gap") is not None
                and r.get("status") == "optimal"]
        known = [(t, r) for t, r in zip(tasks, rows, strict=True) if t["verdict"] != "unknown"]
        largest_qp = [e.get("largest_qp_iterations") for e in entries
                      if e.get("largest_qp_iterations") is not None]
        table[solver] = {
            "tasks": len(tasks),
            "successes": sum(bool(r.get("success")) for r in rows),
            "success_rate": sum(bool(r.get("success")) for r in rows) / max(len(tasks), 1),
            "known_successes": sum(bool(r.get("success")) for _, r in known),
            "known": len(known),
            "wrong": [t["name"] for t, r in zip(tasks, rows, strict=True) if r.get("wrong")],
            "wrong_known": [t["name"] for t, r in known if r.get("wrong")],
            "statuses": _count(r.get("status", "missing") for r in rows),
            "sgm_solve_s": shifted_geometric_mean(
                [times[solver][t["name"]]["solve_s"] for t in tasks]),
            "sgm_end_to_end_s": shifted_geometric_mean(
                [times[solver][t["name"]]["end_to_end_s"] for t in tasks]),
            "sgm_process_s": shifted_geometric_mean(
                [times[solver][t["name"]]["process_s"] for t in tasks]),
            "sgm_solve_measured_s": shifted_geometric_mean(
                [e["solve_s"] for e in entries if e.get("solve_s") is not None]),
            "worst_ratio": worst[0], "worst_ratio_task": worst[1],
            "largest_cost_gap": max(gaps, default=None),
            "costlier_than_best": sum(g > COST_TOLERANCE for g in gaps),
            "largest_qp_iterations": max(largest_qp, default=None),
            "tasks_with_qp_over_1000": sum(bool(e.get("qps_over_1000")) for e in entries),
        }
    return {"solvers": table, "verdicts": verdicts, "counted_times": times}


def _solver_table(summary: Mapping[str, Any]) -> list[str]:
    """The per-solver table's lines."""
    lines = ["| solver | success | known verdicts right | wrong verdicts | solve [s] | "
             "end to end [s] | process [s] | solve, measured [s] | worst ratio | "
             "costlier than best | largest cost gap | largest QP [ProxSuite it.] | "
             "tasks with a QP > 1000 it. |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for solver, s in summary["solvers"].items():
        gap = s["largest_cost_gap"]
        lines.append(
            f"| {solver} | {s['successes']}/{s['tasks']} ({100 * s['success_rate']:.0f} %) "
            f"| {s['known_successes']}/{s['known']} | {len(s['wrong'])} "
            f"({len(s['wrong_known'])} known) | {_fmt(s['sgm_solve_s'])} "
            f"| {_fmt(s['sgm_end_to_end_s'])} | {_fmt(s['sgm_process_s'])} "
            f"| {_fmt(s['sgm_solve_measured_s'])} "
            f"| {s['worst_ratio']:.1f} ({s['worst_ratio_task']}) "
            f"| {s['costlier_than_best']} | {_fmt(gap, '.2e') if gap is not None else '–'} "
            f"| {s['largest_qp_iterations'] if s['largest_qp_iterations'] is not None else '–'}"
            f" | {s['tasks_with_qp_over_1000']} |")
    return lines


def _count(values) -> dict[str, int]:
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return dict(sorted(out.items()))


def _fmt(value: float | None, spec: str = ".3f") -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) \
        else format(value, spec)


def markdown(data: Mapping[str, Any], title: str = "Zoo benchmark",
             before: Mapping[str, Any] | None = None) -> str:
    """The record as Markdown: the per-solver table (and that of an earlier record
    ``before`` on the same set, if given), wrong verdicts, every task."""
    summary = data["summary"]
    solvers = list(summary["solvers"])
    tasks = data["tasks"]
    kinds = _count(t["verdict"] for t in tasks)
    lines = [f"# {title}", "",
             "Generated by `scripts/bench_zoo.py` (do not edit by hand); the set, the "
             "verdict rules and the timing rules: `docs/benchmarks-zoo.md`.", "",
             record.describe(data), "",
             f"- set: {len(tasks)} tasks from seed {data['seed']} ("
             + ", ".join(f"{v} {k}" for k, v in kinds.items())
             + f" by construction); deadline {data['deadline_s']:g} s per plan, "
             f"iteration cap {data['max_iter']}, {data['jobs']} plan(s) at a time", "",
             "## Per solver", "",
             "*success*: the right verdict (known by construction, or judged against the "
             "best solver: optimal, re-checked feasible, cost within 0.1 % of the best). "
             "Times: shifted geometric mean (shift 10 ms) over all tasks, a task without "
             "success counted at the deadline; *solve* = the result's solve time "
             "(multi-start short solves + solve + phase-1), *end to end* = setup + solve, "
             "*process* = the whole `plan` process (interpreter and imports included); "
             "*measured* = the solve times as measured, successes or not. *worst ratio*: "
             "largest solve-time ratio (shifted) to the fastest solver on a task.", "",
             *_solver_table(summary)]
    lines += ["", "Statuses: " + "; ".join(
        f"{solver}: " + ", ".join(f"{k} {v}" for k, v in s["statuses"].items())
        for solver, s in summary["solvers"].items())]
    if before is not None:
        same = [t["digest"] for t in before["tasks"]] == [t["digest"] for t in tasks]
        lines += ["", f"## Before: commit `{before['commit'][:12]}` on `{before['branch']}`, "
                  f"{before['date']}", "",
                  ("The same tasks (every file's digest agrees)." if same else
                   "**Not the same tasks** (file digests differ): compare with care."),
                  f"Load average at its start: "
                  f"{', '.join(f'{x:.1f}' for x in before['machine']['load_average'])}; "
                  f"{before['jobs']} plan(s) at a time.", "",
                  *_solver_table(before["summary"]), ""]
        for solver, s in before["summary"]["solvers"].items():
            lines.append(f"- wrong verdicts of {solver} before: "
                         + (", ".join(s["wrong"]) or "none"))
    lines += ["", "## Wrong verdicts", ""]
    any_wrong = False
    for name, v in summary["verdicts"].items():
        for solver, r in v["solvers"].items():
            if r["wrong"]:
                any_wrong = True
                msg = data["results"][name][solver].get("message", "")
                lines.append(f"- {name}, {solver}: {r['wrong']} (`{msg[:160]}`)")
    if not any_wrong:
        lines.append("None.")
    lines += ["", "## Every task", "",
              "| task | known | expected | best cost | "
              + " | ".join(f"{s} status | {s} solve [s] | {s} gap" for s in solvers) + " |",
              "|---|---|---|---|" + "---|---|---|" * len(solvers)]
    for task in tasks:
        v = summary["verdicts"][task["name"]]
        cells = []
        for solver in solvers:
            e = data["results"][task["name"]].get(solver, {})
            r = v["solvers"].get(solver, {})
            mark = "" if r.get("success") else (" ✗" if r.get("wrong") else " ·")
            cells += [f"{e.get('status', '–')}{mark}", _fmt(e.get("solve_s"), ".2f"),
                      _fmt(r.get("cost_gap"), ".1e") if r.get("cost_gap") is not None
                      else "–"]
        lines.append(f"| {task['name']} | {task['verdict']} | {v['expected']} | "
                     f"{_fmt(v['best_cost'], '.8g') if v['best_cost'] is not None else '–'} | "
                     + " | ".join(cells) + " |")
    lines += ["", "✗: a wrong verdict; ·: not a success (no false claim)."]
    return "\n".join(lines)
