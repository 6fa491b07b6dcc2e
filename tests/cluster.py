"""A real Dask cluster for the sweep tests: ``dask scheduler`` and ``dask worker`` processes
on 127.0.0.1 only, every wait bounded, every process stopped (``Cluster.stop``).

A worker can be *fenced* off a folder (the client's side of a cluster without a shared
file system): a preload installs an audit hook that refuses every open, listing, creation,
rename or removal of a path inside the folder, as if it were on another machine.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

LOOPBACK = "127.0.0.1"
START_DEADLINE = 60.0  # [s] for a scheduler or worker to come up on a busy machine
FENCE = Path(__file__).with_name("worker_fence.py")


def free_port() -> int:
    with socket.socket() as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def wait_until(condition, deadline: float, what: str, poll: float = 0.05):
    """Poll ``condition()`` until it returns a true value, at most ``deadline`` seconds."""
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {deadline:g} s waiting for {what}")


class Cluster:
    """A scheduler and workers as child processes (each in its own process group)."""

    def __init__(self, root: Path, env: dict[str, str] | None = None) -> None:
        self.root = root
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1",
                    **(env or {})}
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        self.address = ""

    def _start(self, argv: list[str], cwd: Path, log: str,
               env: dict[str, str] | None = None) -> subprocess.Popen:
        cwd.mkdir(parents=True, exist_ok=True)
        proc = subprocess.Popen([sys.executable, "-m", *argv], cwd=cwd,
                                env={**self.env, **(env or {})},
                                stdout=(self.root / f"{log}.log").open("wb"),
                                stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append(proc)
        return proc

    def start_scheduler(self) -> str:
        info = self.root / "scheduler.json"
        port = free_port()
        proc = self._start(["distributed.cli.dask_scheduler", "--host", LOOPBACK, "--port",
                            str(port), "--dashboard-address", f"{LOOPBACK}:0",
                            "--scheduler-file", str(info)], self.root / "scheduler",
                           "scheduler")

        def ready():
            if proc.poll() is not None:
                raise AssertionError(f"dask scheduler exited: {self.log('scheduler')}")
            return info.exists() and json.loads(info.read_text() or "{}").get("address")

        self.address = wait_until(ready, START_DEADLINE, "the dask scheduler")
        return self.address

    def start_worker(self, name: str, fence: Path | None = None) -> subprocess.Popen:
        """A one-thread worker without nanny, in its own working directory."""
        cwd = self.root / name
        argv = ["distributed.cli.dask_worker", self.address, "--nthreads", "1",
                "--no-nanny", "--host", LOOPBACK, "--no-dashboard", "--name", name,
                "--local-directory", str(cwd / "dask")]
        env = None
        if fence is not None:
            argv += ["--preload", str(FENCE)]
            env = {"FICTLOAD_TEST_FENCE": str(fence)}
        proc = self._start(argv, cwd, name, env)
        self.workers.append(proc)
        return proc

    def client(self):
        from distributed import Client

        return Client(self.address, timeout=START_DEADLINE, set_as_default=False)

    def wait_workers(self, count: int) -> None:
        with self.client() as client:
            client.wait_for_workers(count, timeout=START_DEADLINE)

    def log(self, name: str) -> str:
        path = self.root / f"{name}.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    @staticmethod
    def kill(proc: subprocess.Popen) -> None:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)

    def stop(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in self.procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill(proc)


def group_alive(pgid: int) -> bool:
    """Whether any process of process group ``pgid`` is still running (zombies aside)."""
    import psutil

    for proc in psutil.process_iter(["pid", "status"]):
        try:
            if os.getpgid(proc.pid) == pgid and proc.status() != psutil.STATUS_ZOMBIE:
                return True
        except (ProcessLookupError, psutil.Error):
            continue
    return False


def listing(folder: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``folder`` with its size and modification time [ns]."""
    return {p.relative_to(folder).as_posix(): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}
