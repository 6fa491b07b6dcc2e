"""A sweep's workers start ready: the local cluster's workers are forked from a fork server
that imported fictload's planning modules (not fresh interpreters that import them on
their first case), ignoring SIGINT as the sweep's Ctrl-C handling needs; and an existing
cluster's ``dask worker --preload fictload.sweep.preload`` loads the same modules.

Real processes on 127.0.0.1: a fresh interpreter starts the local cluster (the fork
server is one per process), a ``dask scheduler`` and ``dask worker`` the other cluster.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from cluster import Cluster

pytest.importorskip("distributed")

DEADLINE = 180.0  # [s] for a cluster to start and answer on a busy 2-core machine
LOADED = ("fictload.planning.planner", "fictload.planning.outputs", "pinocchio",
          "proxsuite", "fictload.sweep.run")


def probe() -> dict[str, object]:
    """Run on a worker: what it has imported, and whether it ignores SIGINT."""
    with open(f"/proc/{os.getpid()}/status") as status:
        ignored = next(int(line.split()[1], 16) for line in status
                       if line.startswith("SigIgn:"))
    import dask

    return {"loaded": [m for m in (*LOADED, "matplotlib") if m in sys.modules],
            "profiler": dask.config.get("distributed.worker.profile.enabled"),
            "sigint_ignored": bool(ignored >> (signal.SIGINT - 1) & 1), "pid": os.getpid()}


_LOCAL = """
import json, signal, sys
sys.path.insert(0, {tests!r})
from test_sweep_workers import probe
from fictload.sweep.cluster import connect, local_cluster, start_fork_server

if __name__ == "__main__":
    assert start_fork_server(plots=False)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    cluster = local_cluster(2, fork_server=True)
    client = connect(cluster)
    client.wait_for_workers(2, timeout=60)
    print(json.dumps(list(client.run(probe).values())))
    client.close()
    cluster.close()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_local_workers_are_forked_with_fictload_loaded_and_ignore_sigint(
        tmp_path: Path) -> None:
    script = tmp_path / "local.py"
    script.write_text(_LOCAL.format(tests=str(Path(__file__).parent)))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=DEADLINE, cwd=tmp_path,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert done.returncode == 0, done.stderr
    workers = json.loads(done.stdout.splitlines()[-1])
    assert len(workers) == 2 and len({w["pid"] for w in workers}) == 2
    for worker in workers:
        # before any case ran: the fork server's imports, not the first case's
        assert worker["loaded"] == list(LOADED), worker  # and no matplotlib (no plots)
        assert worker["sigint_ignored"], worker  # Ctrl-C reaches the sweep command alone
        assert worker["profiler"] is False  # no 10 ms stack sampling beside the cases


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_dask_worker_preload_loads_fictload(tmp_path: Path) -> None:
    import cloudpickle

    # the probe travels by value: the worker cannot import this test module
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    cluster = Cluster(tmp_path / "cluster")
    try:
        cluster.start_scheduler()
        cluster.start_worker("w0", preload=Path("fictload.sweep.preload"))
        cluster.wait_workers(1)
        with cluster.client() as client:
            (worker,) = client.run(probe).values()
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
        cluster.stop()
    assert worker["loaded"] == list(LOADED), worker
