"""Benchmark records: results with the date, commit and machine they were measured on.

Each benchmark writes ``benchmarks/<name>.json`` (the data) and ``benchmarks/<name>.md``
(tables generated from it, included by the documentation site), so that no number is pasted by hand.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

#: Where the records live (the repository's ``benchmarks/`` folder).
RECORDS = Path(__file__).resolve().parents[2] / "benchmarks"

_PACKAGES = ("fictload", "numpy", "scipy", "pin", "proxsuite", "casadi", "threadpoolctl")


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _blas() -> list[dict[str, Any]]:
    """The BLAS/OpenMP libraries numpy and scipy loaded, with their thread counts."""
    import numpy  # noqa: F401  (loads its BLAS)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info

    keys = ("internal_api", "version", "num_threads", "threading_layer", "architecture")
    return [{k: info[k] for k in keys if k in info} for info in threadpool_info()]


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _commit() -> dict[str, Any]:
    root = RECORDS.parent

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                                  check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    return {"commit": git("rev-parse", "HEAD") or "unknown",
            "branch": git("rev-parse", "--abbrev-ref", "HEAD"),
            "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))}


def machine() -> dict[str, Any]:
    """CPU model, core count, load, BLAS libraries and thread settings of this machine."""
    try:
        load = list(os.getloadavg())
    except OSError:
        load = []
    threads = {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                           "MKL_NUM_THREADS") if k in os.environ}
    return {"cpu": _cpu_model(), "cores": os.cpu_count(), "platform": platform.platform(),
            "load_average": load, "thread_env": threads, "blas": _blas()}


def header() -> dict[str, Any]:
    """Date (UTC), commit and machine: the first part of every record."""
    return {"date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            **_commit(), "machine": machine(), "versions": _versions()}


def describe(head: dict[str, Any]) -> str:
    """The header as Markdown lines (for the generated ``.md``)."""
    m, v = head["machine"], head["versions"]
    blas = ", ".join(f"{b.get('internal_api')} {b.get('version')} ({b.get('num_threads')} "
                     "threads)" for b in m["blas"]) or "unknown"
    dirty = " (uncommitted changes)" if head["dirty"] else ""
    return "\n".join([
        f"- date: {head['date']}",
        f"- commit: `{head['commit'][:12]}` on `{head['branch']}`{dirty}",
        f"- machine: {m['cpu']}, {m['cores']} cores, {m['platform']}; load average at "
        f"start {', '.join(f'{x:.1f}' for x in m['load_average'])}",
        f"- BLAS: {blas}; thread variables: {m['thread_env'] or 'none'}",
        "- versions: " + ", ".join(f"{k} {val}" for k, val in v.items()),
    ])


def write(name: str, data: dict[str, Any], markdown: str,
          folder: Path | None = None) -> tuple[Path, Path]:
    """Writes ``<folder>/<name>.json`` and ``<name>.md``; returns both paths."""
    folder = Path(folder) if folder is not None else RECORDS
    folder.mkdir(parents=True, exist_ok=True)
    json_path, md_path = folder / f"{name}.json", folder / f"{name}.md"
    json_path.write_text(json.dumps(data, indent=1, default=float) + "\n")
    md_path.write_text(markdown.rstrip() + "\n")
    return json_path, md_path
