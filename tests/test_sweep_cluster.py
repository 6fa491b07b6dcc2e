"""Sweeps on a real Dask cluster (scheduler and workers as processes on 127.0.0.1 only):
what clusters do (workers killed, all of them, no workers, something else listening, no
shared disk, Ctrl-C) and what a sweep must do about it (stop with one line and an exit
code, keep what finished, resume, write nothing after it exits).

The command runs as a subprocess (``python -m fictload.cli sweep``) with a bound on every
wait; the tiny 3R pull plans in about a second.
"""

from __future__ import annotations

import csv
import http.server
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from cluster import Cluster, group_alive, listing, wait_until
from helpers import PLANAR3R, TASKS

pytest.importorskip("distributed")

MARKER = "sweep_case.json"  # a finished case folder's completion marker
FORCES = "loads[0].force[0]=-1,-10,-100,-1000"  # four optimal cases
RUN_DEADLINE = 240.0  # [s] for one sweep command on a busy 2-core machine


def write_client_task(folder: Path) -> Path:
    """The tiny 3R pull with its model copied beside it, referenced relatively."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(PLANAR3R, folder / "arm.yaml")
    data = yaml.safe_load((TASKS / "planar3r_pull_1N.yaml").read_text())
    data.update(model="arm.yaml", samples=9, spline={"degree": 3, "control_points": 7},
                solver={"name": "slsqp", "max_iter": 60}, fictitious=[{"at": "j2"}])
    data["path"]["tolerance"] = 0.01
    path = folder / "task.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def sweep_argv(task: Path, out: Path, *extra: str, sets: str = FORCES,
               plots: bool = False) -> list[str]:
    return [sys.executable, "-m", "fictload.cli", "sweep", str(task), "--set", sets, "-o",
            str(out), "--quiet", *([] if plots else ["--no-plots"]), *extra]


def run_sweep_command(argv: list[str], cwd: Path) -> tuple[subprocess.CompletedProcess, float]:
    started = time.monotonic()
    done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True,
                          timeout=RUN_DEADLINE, env={**os.environ, "OMP_NUM_THREADS": "1"})
    return done, time.monotonic() - started


def _default_sigint() -> None:
    # A test run started in the background of a shell inherits an ignored SIGINT, and so
    # would the command; Ctrl-C must reach it as in a terminal.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_sweep(argv: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=_default_sigint,
                            env={**os.environ, "OMP_NUM_THREADS": "1"})


def finish(proc: subprocess.Popen, deadline: float = RUN_DEADLINE) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=deadline)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate(timeout=10)
        raise AssertionError(f"the sweep did not end within {deadline:g} s: {err[-2000:]}"
                             ) from None
    return proc.returncode, out, err


def summary(out: Path) -> list[dict[str, str]]:
    with (out / "summary.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def finished_cases(out: Path) -> list[str]:
    return sorted(p.parent.name for p in out.glob(f"case_*/{MARKER}"))


def one_error_line(err: str, *needles: str) -> None:
    lines = [line for line in err.splitlines() if line.startswith("fictload: error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    """A scheduler (no workers yet); every process it starts is stopped afterwards."""
    c = Cluster(tmp_path / "cluster")
    try:
        c.start_scheduler()
        yield c
    finally:
        c.stop()


# ------------------------------------------------------------------ no shared file system


@pytest.mark.slow
def test_workers_without_the_clients_disk_return_the_results(cluster: Cluster,
                                                              tmp_path: Path) -> None:
    """Workers in other working directories that cannot see the client's folder (the
    task, its model, OUTDIR): the model travels with the cases and the outputs come
    back as data, written by the client alone; nothing changes after the exit."""
    client_side = tmp_path / "client"
    task = write_client_task(client_side)
    workers = [cluster.start_worker(f"w{i}", fence=client_side) for i in range(2)]
    cluster.wait_workers(2)
    out = client_side / "out"
    done, _ = run_sweep_command(
        sweep_argv(task, out, "--scheduler", cluster.address,
                   sets="loads[0].force[0]=-1,-10000", plots=True), cwd=client_side)
    rows = summary(out)
    assert [r["status"] for r in rows] == ["optimal", "infeasible"], rows
    assert done.returncode == 1, done.stderr  # -10000 N is infeasible
    assert "2 workers connected, dashboard at http://127.0.0.1:" in done.stderr
    plan = json.loads((out / "case_000" / "summary.json").read_text())
    assert plan["status"] == "optimal"
    assert float(rows[0]["cost"]) == pytest.approx(plan["cost"], rel=1e-9)
    with (out / "case_000" / "trajectory.csv").open(newline="") as handle:
        table = list(csv.DictReader(handle))
    assert {"t", "q:j1", "q:j2", "q:j3"} <= set(table[0])
    assert float(table[0]["t"]) == 0 and float(table[-1]["t"]) == pytest.approx(2.0)
    assert (out / "case_000" / "torques.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "case_001" / "feasibility.png").read_bytes()[:4] == b"\x89PNG"
    # the cases ran on the fenced workers, whose own folders hold no outputs
    ran_on = {json.loads((out / f"case_00{i}" / MARKER).read_text())["row"]["worker"]
              for i in range(2)}
    pids = {str(w.pid) for w in workers}
    assert {w.rsplit(":", 1)[1] for w in ran_on} <= pids
    for name in ("w0", "w1"):
        assert not list((cluster.root / name).glob("**/summary.json"))
    before = listing(out)
    time.sleep(1.0)
    assert listing(out) == before


# ------------------------------------------------------------------ deadlines


class _Silent(http.server.BaseHTTPRequestHandler):
    def handle(self) -> None:  # accepts, reads nothing, says nothing, until closed
        time.sleep(30)


@pytest.mark.parametrize("kind", ["http", "silent"])
def test_a_non_dask_listener_fails_within_the_deadline(tmp_path: Path, kind: str) -> None:
    handler = http.server.SimpleHTTPRequestHandler if kind == "http" else _Silent
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        task = write_client_task(tmp_path / "client")
        out = tmp_path / "client" / "out"
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        done, elapsed = run_sweep_command(
            sweep_argv(task, out, "--scheduler", address, "--connect-timeout", "2"),
            cwd=tmp_path)
    finally:
        server.shutdown()
        server.server_close()
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, f"cannot connect to the Dask scheduler {address}")
    assert not out.exists()
    assert elapsed < 60  # validation and start-up on a busy machine, plus the 2 s deadline


def test_connect_deadline_holds_against_a_silent_listener() -> None:
    """A listener that accepts and never answers: connect() gives up within its deadline
    (run in a thread, so that a hang fails the test instead of stalling it)."""
    from fictload import SweepError
    from fictload.sweep.run import connect

    outcome: list[BaseException | object] = []

    def attempt() -> None:
        try:
            outcome.append(connect(address, timeout=1.0))
        except BaseException as exc:
            outcome.append(exc)

    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
        thread = threading.Thread(target=attempt, daemon=True)
        started = time.monotonic()
        thread.start()
        thread.join(timeout=10)
        elapsed = time.monotonic() - started
    assert not thread.is_alive(), "connect() still waiting 10 s after a 1 s deadline"
    assert elapsed < 3.0
    assert isinstance(outcome[0], SweepError), outcome
    assert "no Dask answer within 1 s" in str(outcome[0])


def test_no_workers_fails_within_wait_workers(cluster: Cluster, tmp_path: Path) -> None:
    task = write_client_task(tmp_path / "client")
    out = tmp_path / "client" / "out"
    done, _ = run_sweep_command(
        sweep_argv(task, out, "--scheduler", cluster.address, "--wait-workers", "1"),
        cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, "no workers connected", "within 1 s", "dask worker")
    assert not out.exists()


def test_a_worker_of_another_version_is_refused(cluster: Cluster, tmp_path: Path) -> None:
    cluster.start_worker("old", preload=Path(__file__).with_name("worker_version.py"))
    cluster.wait_workers(1)
    task = write_client_task(tmp_path / "client")
    out = tmp_path / "client" / "out"
    done, _ = run_sweep_command(sweep_argv(task, out, "--scheduler", cluster.address),
                                cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, "another fictload version", "has 0.0.0-other")
    assert not out.exists()


# ------------------------------------------------------------------ workers die


@pytest.mark.slow
def test_a_killed_worker_is_retried(tmp_path: Path) -> None:
    """Scheduler with allowed-failures 0: the killed worker's case fails at once with
    KilledWorker, and the sweep resubmits it (retries) instead of calling it an error."""
    c = Cluster(tmp_path / "cluster", env={
        "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"})
    try:
        c.start_scheduler()
        victim, _ = c.start_worker("w0"), c.start_worker("w1")
        c.wait_workers(2)
        with c.client() as client:
            pids = client.run(os.getpid)
            victim_address = next(a for a, p in pids.items() if p == victim.pid)
            task = write_client_task(tmp_path / "client")
            out = tmp_path / "client" / "out"
            proc = start_sweep(sweep_argv(task, out, "--scheduler", c.address), tmp_path)

            def busy():
                return any(str(k).startswith("fictload-case-")
                           for k in client.processing().get(victim_address, ()))

            wait_until(busy, RUN_DEADLINE, "a case running on the victim")
            c.kill(victim)
        code, _, err = finish(proc)
    finally:
        c.stop()
    assert code == 0, err
    assert [r["status"] for r in summary(out)] == ["optimal"] * 4
    assert finished_cases(out) == ["case_000", "case_001", "case_002", "case_003"]


@pytest.mark.slow
def test_all_workers_killed_stops_keeps_what_finished_and_resumes(cluster: Cluster,
                                                                 tmp_path: Path) -> None:
    workers = [cluster.start_worker(f"w{i}") for i in range(2)]
    cluster.wait_workers(2)
    task = write_client_task(tmp_path / "client")
    out = tmp_path / "client" / "out"
    proc = start_sweep(sweep_argv(task, out, "--scheduler", cluster.address,
                                  "--wait-workers", "2",
                                  sets="loads[0].force[0]=-1,-2,-3,-4,-5,-6,-7,-8"), tmp_path)
    wait_until(lambda: finished_cases(out) or proc.poll() is not None, RUN_DEADLINE,
               "a first finished case")
    for worker in workers:
        cluster.kill(worker)
    code, _, err = finish(proc)
    assert code == 3, err
    one_error_line(err, "all Dask workers lost", "partial summary", "rerun")
    kept = finished_cases(out)
    rows = summary(out)
    assert 1 <= len(kept) < 8
    assert [r["status"] for r in rows].count("not run") == 8 - len(kept)
    for row in rows:
        folder = f"case_{int(row['case']):03d}"
        assert (row["status"] == "optimal") == (folder in kept)
    before = listing(out)
    time.sleep(1.0)
    assert listing(out) == before  # nothing after the exit
    # a worker comes back: the rerun skips what finished
    cluster.start_worker("w2")
    cluster.wait_workers(1)
    marks = {k: (out / k / MARKER).stat().st_mtime_ns for k in kept}
    proc = start_sweep(sweep_argv(task, out, "--scheduler", cluster.address,
                                  sets="loads[0].force[0]=-1,-2,-3,-4,-5,-6,-7,-8"), tmp_path)
    code, _, err = finish(proc)
    assert code == 0, err
    assert f"resuming: {len(kept)} of 8 cases already finished" in err
    assert [r["status"] for r in summary(out)] == ["optimal"] * 8
    assert {k: (out / k / MARKER).stat().st_mtime_ns for k in kept} == marks


@pytest.mark.slow
def test_the_schedulers_loss_stops_at_once_and_keeps_what_finished(cluster: Cluster,
                                                                   tmp_path: Path) -> None:
    cluster.start_worker("w0")
    cluster.wait_workers(1)
    task = write_client_task(tmp_path / "client")
    out = tmp_path / "client" / "out"
    proc = start_sweep(sweep_argv(task, out, "--scheduler", cluster.address), tmp_path)
    wait_until(lambda: finished_cases(out) or proc.poll() is not None, RUN_DEADLINE,
               "a first finished case")
    cluster.kill(cluster.procs[0])  # the scheduler
    started = time.monotonic()
    code, _, err = finish(proc, deadline=60)
    assert time.monotonic() - started < 20
    assert code == 3, err
    one_error_line(err, "lost the connection to the Dask scheduler", "partial summary")
    kept = finished_cases(out)
    assert [r["status"] for r in summary(out)].count("not run") == 4 - len(kept)
    before = listing(out)
    time.sleep(1.0)
    assert listing(out) == before


# ------------------------------------------------------------------ Ctrl-C, then resume


@pytest.mark.slow
def test_ctrl_c_mid_sweep_then_resume(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) on a local
    cluster of 2 workers: exit 130, a partial summary, no process left, no file written
    after the exit; the rerun skips the finished cases."""
    task = write_client_task(tmp_path / "client")
    out = tmp_path / "client" / "out"
    sets = "loads[0].force[0]=-1,-2,-3,-4,-5,-6"
    proc = start_sweep(sweep_argv(task, out, "--workers", "2", sets=sets), tmp_path)
    wait_until(lambda: finished_cases(out) or proc.poll() is not None, RUN_DEADLINE,
               "a first finished case")
    os.killpg(proc.pid, signal.SIGINT)
    code, stdout, err = finish(proc, deadline=30)
    assert code == 130, f"{stdout}\n{err[-3000:]}"
    assert "Traceback" not in err  # the workers ignore SIGINT; this process stops them
    assert "interrupted; partial summary" in err
    wait_until(lambda: not group_alive(proc.pid), 15, "the local workers to end")
    before = listing(out)
    time.sleep(2.0)
    assert listing(out) == before
    kept = finished_cases(out)
    rows = summary(out)
    assert len(kept) >= 1
    assert sum(r["status"] == "optimal" for r in rows) == len(kept)
    assert sum(r["status"] == "not run" for r in rows) == 6 - len(kept)
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    marks = {k: (out / k / MARKER).stat().st_mtime_ns for k in kept}
    proc = start_sweep(sweep_argv(task, out, "--workers", "2", sets=sets), tmp_path)
    code, stdout, err = finish(proc)
    assert code == 0, err
    assert f"resuming: {len(kept)} of 6 cases already finished" in err
    assert "6 case folders" in stdout
    assert [r["status"] for r in summary(out)] == ["optimal"] * 6
    assert {k: (out / k / MARKER).stat().st_mtime_ns for k in kept} == marks
