"""One BLAS/OpenMP thread for numerical work: repeatable results and no oversubscription.

Threaded BLAS splits a product differently with each thread count, so the last bits of
every matrix product, and after a few hundred SQP iterations the iterates themselves,
depend on ``OPENBLAS_NUM_THREADS`` (seen: the human energy task optimal in 118 iterations
with one thread, at its 200-iteration cap with two). The matrices here are small (at most
a few hundred rows), where threads buy little and, on a busy machine or in a sweep's
worker processes, cost a lot (numbers in ``benchmarks/planner.md``). So every solve, and
:func:`fictload.plan` as a whole, runs with the thread pools of numpy/SciPy's BLAS and of
OpenMP limited to one thread (through ``threadpoolctl``), whatever the environment says.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

_P = ParamSpec("_P")
_R = TypeVar("_R")


def single_threaded(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """Decorator: ``function`` runs with every BLAS/OpenMP pool at one thread."""

    @functools.wraps(function)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):
            return function(*args, **kwargs)

    return wrapper
