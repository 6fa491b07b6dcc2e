"""What a sweep writes besides the case folders: ``summary.csv`` and ``sweep.png``."""

from __future__ import annotations

import csv
import io
import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .grammar import SweepParameter, value_text

SUMMARY_HELP = (
    "summary.csv columns: case, one column per swept parameter, status (the plan's, or "
    "'not run' in the partial summary of an interrupted or stopped sweep), cost, iterations, "
    "wall_time_s (solver), peak_tau:<joint> (max |tau| over the dense grid, real joints), "
    "peak_force:<joint> / peak_moment:<joint> (max magnitude of the fictitious force / "
    "moment components measured at that joint), margin (smallest best static margin of "
    "the feasibility check, fraction of the limit; empty if it did not run), error (why a "
    "case is not optimal)")


def _union(rows: Sequence[Mapping[str, Any]], key: str) -> list[str]:
    out: list[str] = []
    for row in rows:
        out += [name for name in row.get(key, {}) if name not in out]
    return out


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}" if math.isfinite(value) else ""
    return value_text(value)


def summary_table(rows: Sequence[Mapping[str, Any]],
                  params: Sequence[SweepParameter]) -> str:
    """The text of ``summary.csv`` (see :data:`SUMMARY_HELP`)."""
    peaks = [(key, name) for key in ("peak_tau", "peak_force", "peak_moment")
             for name in _union(rows, key)]
    header = ["case", *(p.path for p in params), "status", "cost", "iterations",
              "wall_time_s", *(f"{key}:{name}" for key, name in peaks), "margin", "error"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([
            row["case"], *(_cell(row["values"][p.path]) for p in params), row["status"],
            _cell(row.get("cost")), _cell(row.get("iterations")),
            _cell(row.get("wall_time_s")),
            *(_cell(row.get(key, {}).get(name)) for key, name in peaks),
            _cell(row.get("margin")), " ".join(str(row.get("error", "")).split())])
    return buffer.getvalue()


def plot_sweep(rows: Sequence[Mapping[str, Any]], params: Sequence[SweepParameter],
               path: Path) -> Path:
    """Write ``sweep.png`` (see :func:`sweep_figure`); returns ``path``."""
    fig = sweep_figure(rows, params)
    import matplotlib.pyplot as plt

    try:
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path


def sweep_figure(rows: Sequence[Mapping[str, Any]], params: Sequence[SweepParameter]) -> Any:
    """Cost, peak |tau| and peak constraint force against the swept parameter.

    The x axis is the first numeric swept parameter (the case number if none is); each
    combination of the other parameters gets its own line. Optimal cases are filled
    markers, other cases with a trajectory hollow red-edged ones, cases without one
    (infeasible by the static check, errors) red crosses on the x axis.

    Returns:
        The matplotlib figure (one axes per panel); the caller closes it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xparam = next((p for p in params if p.numeric), None)
    others = [p for p in params if p is not xparam]

    def xof(row: Mapping[str, Any]) -> float:
        return float(row["values"][xparam.path]) if xparam else float(row["case"])

    groups: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        label = ", ".join(f"{p.path}={value_text(row['values'][p.path])}" for p in others)
        groups.setdefault(label, []).append(row)
    panels = [("cost", "cost", lambda r: {"": r.get("cost")})]
    panels.append(("peak |tau| [N m]", "tau", lambda r: r.get("peak_tau", {})))
    if any(r.get("peak_force") for r in rows):
        panels.append(("peak constraint force [N]", "F", lambda r: r.get("peak_force", {})))
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels)), sharex=True,
                             squeeze=False)
    failed_label = "not optimal, no trajectory"
    for ax, (ylabel, _, get) in zip(axes[:, 0], panels, strict=True):
        names = _union([{"v": get(r)} for r in rows], "v") if rows else []
        for (glabel, grows), name in itertools.product(groups.items(), names):
            grows = sorted(grows, key=xof)
            pts = [(xof(r), get(r).get(name), r["status"] == "optimal") for r in grows
                   if get(r).get(name) is not None]
            if not pts:
                continue
            label = ", ".join(s for s in (name, glabel) if s) or None
            line = ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=4,
                           label=label)[0]
            bad = [p for p in pts if not p[2]]
            if bad:
                ax.plot([p[0] for p in bad], [p[1] for p in bad], "o", ms=8, mfc="none",
                        mec="red", color=line.get_color())
        missing = [xof(r) for r in rows
                   if all(v is None for v in get(r).values()) or not get(r)]
        if missing:
            ax.plot(missing, [0.0] * len(missing), "x", color="red", ms=8, clip_on=False,
                    transform=ax.get_xaxis_transform(), label=failed_label)
        values = [v for r in rows for v in get(r).values() if v is not None and v > 0]
        if values and max(values) / min(values) > 100:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel(xparam.path if xparam else "case")
    if xparam is None:
        axes[-1, 0].set_xticks([float(r["case"]) for r in rows])
    fig.suptitle(f"sweep: {len(rows)} cases, "
                 f"{sum(r['status'] != 'optimal' for r in rows)} not optimal", fontsize=10)
    fig.tight_layout()
    return fig
