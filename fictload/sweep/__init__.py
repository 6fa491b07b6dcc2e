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
before anything runs or is written; so are OUTDIR's writability and, with
``--scheduler``, the address and the connection to the scheduler. Relative paths inside the
task (``model``) stay relative to the original task file.

**Running.** Cases run in local processes (``concurrent.futures.ProcessPoolExecutor``,
``spawn`` start method, ``--workers`` default ``os.cpu_count()``; ``--workers 1`` runs
in this process), or on a Dask cluster with ``--scheduler tcp://host:port``. Both call
the same top-level function :func:`run_case`. On a cluster every worker must have
fictload installed and see the model files and ``OUTDIR`` at the same absolute paths
(a shared file system); run workers with one thread each (``--nthreads 1``).

A case that raises, or whose status is not ``optimal``, is listed in the summary with
its status and message; the command then exits 1 (0 if every case is optimal, 2 on bad
input).
"""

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
from .run import SweepResult, case_folder, run_case, run_sweep, validate_cases

__all__ = [
    "COMBINE",
    "SUMMARY_HELP",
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
