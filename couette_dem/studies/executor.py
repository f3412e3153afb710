"""Where a sweep's replicas run: local worker processes, the calling process, or a Dask cluster.

One interface for :mod:`couette_dem.studies.sweep`: ``submit`` a function and its arguments,
``wait`` for the first of the pending futures to end, ``close``. With Dask
(``pip install 'couette_dem[sweep]'``) every replica is one task, possibly an MPI run of its
own (the engine's ``mpirun`` is started inside the worker), so a worker should have as many
cores as a replica's ranks; see scripts/slurm_sweep.py.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent import futures as cf
from typing import Any

from couette_dem.common.errors import CouetteError


class Executor:
    """Local worker processes (``jobs`` > 1), the calling process (``jobs`` = 1) or the Dask
    scheduler at ``scheduler``."""

    def __init__(self, jobs: int, scheduler: str | None) -> None:
        self.client: Any = None
        self.pool: cf.ProcessPoolExecutor | None = None
        if scheduler:
            try:
                from dask.distributed import Client
            except ImportError as err:
                raise CouetteError(
                    "a Dask scheduler was given but dask.distributed is not installed: pip install 'couette_dem[sweep]'"
                ) from err
            self.client = Client(scheduler)
        elif jobs > 1:
            self.pool = cf.ProcessPoolExecutor(max_workers=jobs)

    @property
    def distributed(self) -> bool:
        """Whether the replicas run on a Dask cluster (which queues them itself)."""
        return self.client is not None

    def submit(self, fn: Callable, *args: Any) -> Any:
        """Start ``fn(*args)``; returns its future (already done with one local job)."""
        if self.client is not None:
            return self.client.submit(fn, *args, pure=False)
        if self.pool is not None:
            return self.pool.submit(fn, *args)
        done: cf.Future = cf.Future()
        done.set_result(fn(*args))
        return done

    def wait(self, pending: set) -> set:
        """The futures of ``pending`` that have ended, once at least one has."""
        if self.client is not None:
            from dask.distributed import wait

            return set(wait(list(pending), return_when="FIRST_COMPLETED").done)
        return set(cf.wait(pending, return_when=cf.FIRST_COMPLETED).done)

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
