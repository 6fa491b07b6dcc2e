"""One BLAS/OpenMP thread for numerical work: repeatable results and no oversubscription.

Threaded BLAS splits a product differently with each thread count, so the last bits of
every matrix product, and after a few hundred SQP iterations the iterates themselves,
depend on ``OPENBLAS_NUM_THREADS`` (seen: the human energy task optimal in 118 iterations
with one thread, at its 200-iteration cap with two). The matrices here are small (at most
a few hundred rows), where threads buy little and, on a busy machine or in a sweep's
worker processes, cost a lot (numbers in ``benchmarks/planner.md``). So every solve, and
:func:`fictload.plan` as a whole, runs with the thread pools of numpy/SciPy's BLAS and of
OpenMP limited to one thread (through ``threadpoolctl``), whatever ``OMP_NUM_THREADS`` or
``OPENBLAS_NUM_THREADS`` say. ``FICTLOAD_THREADS=k`` sets another limit (``0``: leave the
pools alone), for measurements; results then depend on ``k`` again.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from typing import ParamSpec, TypeVar

_P = ParamSpec("_P")
_R = TypeVar("_R")


def single_threaded(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """Decorator: ``function`` runs with every BLAS/OpenMP pool at one thread.

    Nested calls (``plan`` calling a solver) simply re-enter the same limit.
    """

    @functools.wraps(function)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        from threadpoolctl import threadpool_limits

        limit = int(os.environ.get("FICTLOAD_THREADS", "1"))
        if limit <= 0:
            return function(*args, **kwargs)
        with threadpool_limits(limits=limit):
            return function(*args, **kwargs)

    return wrapper
