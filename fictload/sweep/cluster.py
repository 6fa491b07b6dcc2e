"""Running sweep cases on Dask: a local cluster of long-lived worker processes or a remote
scheduler, with deadlines on every wait and results that come back as data.

Nothing here touches OUTDIR: each case's outputs return to the client as bytes inside its
row (see :func:`fictload.sweep.run.run_case`), and the caller writes them.
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ..exceptions import SweepError, SweepStopped

CONNECT_TIMEOUT = 10.0  # [s] to reach a Dask scheduler and hear it answer as one
WAIT_WORKERS = 60.0  # [s] default wait for a first worker (and after all are lost)
RETRIES = 2  # a case whose workers died (KilledWorker) is resubmitted this many times
POLL = 0.25  # [s] between checks of the cluster while cases run
EXTRA = "pip install 'fictload[sweep]'"
PRELOAD = "fictload.sweep.preload"  # what a worker imports before its first case
PLOTS = "fictload.planning.plots"  # and, for a sweep with figures, matplotlib
LOCAL_WORKER_CONFIG = {
    # Dask's statistical profiler samples the running case's stack every 10 ms (for the
    # dashboard's profile page) and its monitors poll psutil every 0.1 s and 0.5 s: on a
    # 2-core machine, about a tenth of a core taken from the other worker's case (measured:
    # worker process CPU over its planning thread's, 1 s plans: +0.15 s with them, +0.05 s
    # without). The memory limits still hold, checked every second.
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}
"""Dask settings of the local cluster's workers (an existing cluster keeps its own)."""
_ADDRESS = re.compile(r"((tcp|tls|ws|wss|ucx)://)?(\[[0-9a-fA-F:.]+\]|[^:/\[\]\s]+):(\d+)")


def import_distributed() -> Any:
    """The ``distributed`` module, or one line naming the extra to install.

    Raises:
        SweepError: Dask is not installed.
    """
    try:
        import distributed
    except ImportError as exc:
        raise SweepError(f"parallel sweeps (--workers N > 1, --scheduler) need Dask, which "
                         f"is not installed ({exc.name} missing): {EXTRA}") from None
    return distributed


def check_address(address: str) -> str:
    """``address`` normalised to ``scheme://host:port`` (``host:port`` means tcp).

    Raises:
        SweepError: Not an address like ``tcp://host:8786`` (checked before anything
            else runs).
    """
    match = _ADDRESS.fullmatch(address.strip())
    if match is None or not 0 < int(match.group(4)) < 65536:
        raise SweepError(f"--scheduler {address!r}: expected an address like "
                         "tcp://host:8786 or host:8786 (scheme tcp, tls, ws, wss or "
                         "ucx; port 1-65535)")
    return address.strip() if match.group(1) else f"tcp://{address.strip()}"


async def _identity(address: str, timeout: float) -> Any:
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def probe(address: str, timeout: float) -> None:
    """Check that a Dask scheduler answers at ``address`` within ``timeout`` [s], whatever
    listens there: the whole exchange (connect, handshake, one ``identity`` request) runs
    under one deadline, so an HTTP server (a dashboard port) cannot stall it.

    Raises:
        SweepError: Nothing answers, or something that is not a Dask scheduler.
    """
    import asyncio

    started = time.monotonic()
    try:
        reply = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout))
    except TimeoutError:
        raise SweepError(f"cannot connect to the Dask scheduler {address}: no Dask answer "
                         f"within {timeout:g} s (is a scheduler running there, and is this "
                         "its port — 8786 by default, not the dashboard's 8787?)") from None
    except Exception as exc:  # OSError, CommClosedError, a handshake that is not Dask's
        text = " ".join(str(exc).split()) or type(exc).__name__
        if " after " not in text:
            text += f" (after {time.monotonic() - started:.1f} s)"
        raise SweepError(f"cannot connect to the Dask scheduler {address}: {text}") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise SweepError(f"cannot connect to the Dask scheduler {address}: it answers, but "
                         "not as a Dask scheduler")


def connect(scheduler: Any, timeout: float | None = None) -> Any:
    """A ``distributed.Client`` for ``scheduler``.

    Args:
        scheduler: An address (``tcp://host:port``; ``host:port`` means tcp; tls, ws,
            wss, ucx are passed to Dask as they are), or anything ``Client`` accepts
            (a ``LocalCluster``).
        timeout: Deadline [s] to reach the scheduler (default :data:`CONNECT_TIMEOUT`).

    Raises:
        SweepError: A malformed address, nothing or not a scheduler there, no Dask.
    """
    timeout = timeout or CONNECT_TIMEOUT
    distributed = import_distributed()
    if isinstance(scheduler, str):
        scheduler = check_address(scheduler)
        if scheduler.startswith("tcp://"):
            probe(scheduler, timeout)
    try:
        return distributed.Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"cannot connect to the Dask scheduler {scheduler}: "
                         f"{' '.join(str(exc).split())}") from None


def start_fork_server(plots: bool = False) -> bool:
    """Start the fork server the local cluster's workers are forked from, importing
    :mod:`fictload.sweep.preload` (and the figures' modules with ``plots``) in the
    background while this process validates the cases.

    A worker forked from it starts with fictload, Pinocchio, ProxSuite and Dask loaded:
    the imports (about a second of CPU per worker) are paid once per sweep command, not
    once per worker, and overlap the validation instead of following it. The server is
    started with SIGINT ignored (when called from the main thread), which it and every
    worker forked from it keep: Ctrl-C reaches the sweep command alone. Started once per
    process (a second call finds it running); it exits with this process.

    Returns:
        Whether a fork server runs (no: a platform without ``forkserver``; the workers
        are then spawned and import on their own).
    """
    import multiprocessing
    from multiprocessing import forkserver

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["distributed", PRELOAD, *([PLOTS] if plots else [])])
    with _sigint_ignored():
        forkserver.ensure_running()
    return True


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored in this process (from the main thread; elsewhere nothing changes)
    while processes are started: they inherit the ignored signal, so Ctrl-C (sent to the
    whole process group) reaches this process alone, which writes the partial summary
    and then stops the workers, instead of workers dying mid-case with tracebacks."""
    import signal
    import threading

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


def local_cluster(workers: int, fork_server: bool = False) -> Any:
    """A ``LocalCluster`` of ``workers`` long-lived processes of one thread each on
    127.0.0.1 (imports and setup are paid once per worker, not per case); the dashboard
    on a free port. The workers run with :data:`LOCAL_WORKER_CONFIG` (no profiler,
    slower monitors).

    Args:
        workers: Worker processes.
        fork_server: Fork them from the server :func:`start_fork_server` started
            (already importing fictload) instead of spawning fresh interpreters.
    """
    import logging

    import dask

    distributed = import_distributed()
    config = {"distributed.worker.multiprocessing-method":
              "forkserver" if fork_server else "spawn", **LOCAL_WORKER_CONFIG}
    # Spawned workers inherit the ignored SIGINT; forked ones, the fork server's.
    with _sigint_ignored(), dask.config.set(config):  # the nannies pass config on
        return distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                        processes=True, host="127.0.0.1",
                                        dashboard_address="127.0.0.1:0",
                                        silence_logs=logging.CRITICAL)


@contextlib.contextmanager
def quiet_dask_logs() -> Iterator[None]:
    """Silence Dask's and Tornado's log records below CRITICAL in this process while the
    sweep runs: its reconnect attempts and shutdown tracebacks would bury the sweep's own
    one-line report of what happened. The levels are restored afterwards."""
    import logging

    prefixes = ("distributed", "tornado", "asyncio")
    # Dask's logging configuration sets levels on the child loggers too.
    names = [name for name in logging.root.manager.loggerDict
             if name.split(".")[0] in prefixes]
    loggers = [logging.getLogger(name) for name in {*prefixes, *names}]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def worker_version() -> str:
    """The fictload version of the process it runs in (called on the workers)."""
    from .. import __version__

    return __version__


def wait_for_workers(client: Any, timeout: float) -> str:
    """Wait up to ``timeout`` [s] for a first worker, then check every worker runs this
    fictload version. Returns the line ``N workers connected, dashboard at ...``.

    Raises:
        SweepError: No worker within the deadline, a worker that cannot import fictload,
            or one with another version.
    """
    from .. import __version__

    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise SweepError(f"no workers connected to the Dask scheduler {client.scheduler.address} "
                         f"within {timeout:g} s (--wait-workers); start some with: "
                         f"dask worker {client.scheduler.address} --nthreads 1") from None
    try:
        versions = client.run(worker_version)
    except Exception as exc:  # the worker cannot unpickle fictload's function
        raise SweepError(f"a Dask worker cannot run fictload: {type(exc).__name__}: "
                         f"{' '.join(str(exc).split())} (install the same fictload on "
                         "every worker)") from None
    other = {w: v for w, v in versions.items() if v != __version__}
    if other:
        raise SweepError("Dask workers with another fictload version than this client's "
                         f"{__version__}: " + ", ".join(f"{w} has {v}" for w, v in
                                                        sorted(other.items())))
    info = client.scheduler_info(n_workers=0)
    dashboard = (f"dashboard at {client.dashboard_link}" if "dashboard" in
                 info.get("services", {}) else "no dashboard")
    count = len(versions)
    return f"{count} worker{'s' if count != 1 else ''} connected, {dashboard}"


def run_on_dask(jobs: Sequence[tuple[Any, ...]], client: Any, task: Callable[..., Any],
                done: Callable[[int, dict[str, Any]], None], error_row: Callable[..., dict],
                wait_workers: float, retries: int = RETRIES) -> None:
    """Run ``task(*job)`` for every job on the cluster and hand each row to ``done``.

    Args:
        jobs: Argument tuples, case number first.
        client: A connected ``distributed.Client``.
        task: The top-level function run on the workers.
        done: Called in this thread as each case finishes (row includes errors).
        error_row: ``error_row(case, message)``: the row of a case that raised.
        wait_workers: Deadline [s] to get a worker back once all are lost.
        retries: Resubmissions of a case whose workers died (``KilledWorker``).

    Raises:
        SweepStopped: Every worker lost for ``wait_workers`` seconds, or the scheduler
            lost; the cases not finished are cancelled.
    """
    from concurrent.futures import CancelledError

    from distributed import KilledWorker, wait

    token = f"{time.time_ns()}"
    pending: dict[Any, tuple[tuple[Any, ...], int]] = {}

    def submit(job: tuple[Any, ...], attempt: int) -> None:
        future = client.submit(task, *job, key=f"fictload-case-{job[0]}-{attempt}-{token}",
                               pure=False)
        pending[future] = (job, attempt)

    for job in jobs:
        submit(job, 0)
    lost_since: float | None = None
    checked = 0.0
    try:
        while pending:
            try:
                with client.as_current():  # wait() takes the current client
                    finished, _ = wait(list(pending), timeout=POLL,
                                       return_when="FIRST_COMPLETED")
            except TimeoutError:
                finished = set()
            except CancelledError:  # every future of a client that lost its scheduler
                raise SweepStopped(f"lost the connection to the Dask scheduler "
                                   f"{client.scheduler.address}") from None
            for future in finished:
                job, attempt = pending.pop(future)
                if future.status == "finished":
                    done(job[0], future.result())
                elif future.status == "cancelled":
                    raise SweepStopped("the Dask scheduler cancelled the cases (it "
                                       "restarted or was lost)")
                else:
                    exc = future.exception()
                    if isinstance(exc, KilledWorker) and attempt < retries:
                        submit(job, attempt + 1)
                    else:
                        message = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                        if isinstance(exc, KilledWorker):
                            message += f" (its workers died {attempt + 1} times; retries={retries})"
                        done(job[0], error_row(job[0], message))
            if client.status != "running":
                raise SweepStopped(f"lost the connection to the Dask scheduler "
                                   f"{client.scheduler.address} (client {client.status})")
            now = time.monotonic()
            if pending and now - checked > 1.0:
                checked = now
                workers = client.scheduler_info(n_workers=0).get("n_workers", 0)
                if workers:
                    lost_since = None
                elif lost_since is None:
                    lost_since = now
                elif now - lost_since > wait_workers:
                    raise SweepStopped(f"all Dask workers lost: none for {wait_workers:g} s "
                                       "(--wait-workers)")
    finally:
        if pending and client.status == "running":  # a lost scheduler has nothing to cancel
            try:
                client.cancel(list(pending), force=True)
            except Exception:  # the scheduler may be gone: nothing left to cancel
                import logging

                logging.getLogger(__name__).debug("cancel failed", exc_info=True)
