"""Dask worker preload for the sweep tests: this worker claims another fictload version,
as a worker with an older install would."""

import fictload

fictload.__version__ = "0.0.0-other"


def dask_setup(worker) -> None:  # the preload entry point; the version is already set
    worker.fictload_version = fictload.__version__
