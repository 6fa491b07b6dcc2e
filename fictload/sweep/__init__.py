"""Parameter sweeps: plan one task many times with some of its fields changed.

``fictload sweep TASK.yaml --set PATH=VALUES [--set ...] -o OUTDIR`` plans every *case*
(every combination of the swept values) in parallel and writes, into ``OUTDIR``:

* ``case_000/``, ``case_001/``, ...: the usual ``fictload plan`` outputs of each case;
* ``cases.json``: the task, the swept parameters and each case's values and folder;
* ``summary.csv``: one row per case (see :data:`SUMMARY_HELP`);
* ``sweep.png``: cost, peak torques and peak constraint loads against the parameter.

**--set.** ``PATH`` addresses a field of the task's YAML mapping with dots and indices:
``duration``, ``loads[0].force[0]``, ``torque_limits.j1``, ``solver.max_iter``. Missing
mapping keys are created (so ``solver.name`` works on a task without ``solver``); a typo
is then rejected by the task validation, which names the case and the field. ``VALUES``
is a comma list (``-1,-1000,-5000``) whose items are numbers (int or float), ``true`` /
``false`` / ``null``, YAML flow lists or mappings (``[-1,0,0],[-2,0,0]``), or strings;
or an inclusive range ``start:stop:count`` (``numpy.linspace``; integers when start and
stop are integers and every step is whole). Ranges and plain items can be mixed.

**Cases.** Several ``--set`` give the Cartesian product, the first ``--set`` varying
slowest; ``--zip`` pairs them instead (all must have the same number of values). Cases
are numbered in that order from 0, deterministically. Every case's task is validated as
fully as ``fictload plan`` would (fields, names against the model, the transcription)
before anything runs or is written; so is OUTDIR's writability. With ``--scheduler``, the
address, the scheduler (within ``--connect-timeout``) and its workers (within
``--wait-workers``) are checked first. Relative paths inside the task (``model``) stay
relative to the original task file.

**Running.** ``--workers 1`` runs the cases one by one in this process (no Dask
needed); ``--workers N`` starts a Dask ``LocalCluster`` of N long-lived worker processes
(one thread each, on 127.0.0.1), forked from a fork server that imports fictload
(:mod:`fictload.sweep.preload`) while the cases are validated, so the imports are paid
once per command; default ``os.cpu_count()``. ``--scheduler tcp://host:port`` uses an
existing Dask cluster (its workers preferably started with ``--preload
fictload.sweep.preload``). Both Dask modes need the ``sweep`` extra (``pip install
'fictload[sweep]'``).

**What travels.** Each case carries its task mapping and the model file's content to the
worker, which plans it in a temporary folder of its own and returns the outputs
(``summary.json``, the CSVs, the URDF, the figures) as bytes; this process alone writes
``OUTDIR``, each case folder atomically (a hidden temporary folder renamed into place,
the completion marker ``sweep_case.json`` inside). Workers need fictload (the same
version: checked), no shared file system; nothing appears in OUTDIR after the command
exits.

**Deadlines.** Connecting to the scheduler (``CONNECT_TIMEOUT`` = 10 s, whatever listens
there), waiting for a first worker (``--wait-workers``, 60 s), and getting a worker back
when all are lost (the same deadline) all fail with one line. A case whose workers died
(Dask's ``KilledWorker``) is resubmitted ``RETRIES`` = 2 times before it counts as
``error``.

**Resuming.** ``cases.json`` records the sweep's key (task, swept values, options, model
contents). Rerunning the same sweep into the same OUTDIR skips the finished cases (a line
says how many) and removes stale folders (unfinished case folders, temporary folders);
an OUTDIR of a different sweep is refused unless ``--force``. An interrupt or a lost
cluster writes a partial ``summary.csv`` in which the unfinished cases are ``not run``.

**Exit codes.** 0 every case optimal; 1 some case not optimal (its status and message in
the summary); 2 bad input, or a cluster unusable before anything ran (address, nothing or
not a scheduler there, no workers, another fictload version), nothing written; 3 the
sweep stopped part way (all workers or the scheduler lost), finished cases kept; 130
interrupted (partial summary written).
"""

from .cluster import CONNECT_TIMEOUT, RETRIES, WAIT_WORKERS
from .grammar import (
    COMBINE,
    SweepParameter,
    case_label,
    expand_cases,
    parse_path,
    parse_set,
    parse_values,
    set_path,
)
from .report import SUMMARY_HELP, plot_sweep, summary_table, sweep_figure
from .run import NOT_RUN, SweepResult, run_case, run_sweep, validate_cases
from .store import MARKER, case_folder

__all__ = [
    "COMBINE",
    "CONNECT_TIMEOUT",
    "MARKER",
    "NOT_RUN",
    "RETRIES",
    "SUMMARY_HELP",
    "WAIT_WORKERS",
    "SweepParameter",
    "SweepResult",
    "case_folder",
    "case_label",
    "expand_cases",
    "parse_path",
    "parse_set",
    "parse_values",
    "plot_sweep",
    "run_case",
    "run_sweep",
    "set_path",
    "summary_table",
    "sweep_figure",
    "validate_cases",
]
