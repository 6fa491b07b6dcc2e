"""What a sweep's worker imports before its first case: fictload's planning and output
modules and the libraries they load (Pinocchio, ProxSuite, SciPy's optimisers,
threadpoolctl), about a second of a fresh process's start on a quiet core.

Imported by the fork server of a local cluster (``--workers N``: the server imports it
once, the workers are forked from it with everything loaded; see
:func:`fictload.sweep.cluster.start_fork_server`) and meant for the workers of an
existing cluster: ``dask worker ADDRESS --nthreads 1 --preload fictload.sweep.preload``.
A sweep with figures adds :data:`fictload.sweep.cluster.PLOTS` (matplotlib).
"""

from __future__ import annotations

import proxsuite  # noqa: F401  (imported by the first QP solve, not by the planner module)
import threadpoolctl  # noqa: F401

from ..planning import outputs, planner, task  # noqa: F401
from . import run  # noqa: F401  (run_case, unpickled by the workers)
