"""Where a sweep's replicas run: local worker processes, the calling process, or a Dask cluster.

One interface for :mod:`couette_dem.studies.sweep`: ``submit`` a function and its arguments,
``wait`` for the first of the pending futures to end, ``outcome`` of one, ``close``. With Dask
(``pip install 'couette_dem[sweep]'``) every replica is one task, possibly an MPI run of its
own (the engine's ``mpirun`` is started inside the worker), so a worker should have as many
cores as a replica's ranks; on Slurm (:mod:`couette_dem.studies.slurm`) the workers are jobs,
and those that end are submitted again while the replicas run.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from concurrent import futures as cf
from typing import TYPE_CHECKING, Any

from couette_dem.common.errors import CouetteError

if TYPE_CHECKING:
    from couette_dem.studies.slurm import SlurmPool


class Executor:
    """Local worker processes (``jobs`` > 1), the calling process (``jobs`` = 1), the Dask
    scheduler at ``scheduler``, or the jobs of ``slurm``."""

    def __init__(self, jobs: int, scheduler: str | None, slurm: SlurmPool | None = None) -> None:
        self.client: Any = None
        self.pool: cf.ProcessPoolExecutor | None = None
        self.slurm = slurm
        if slurm is not None:
            scheduler = slurm.scheduler_address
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
        """The futures of ``pending`` that have ended, once at least one has; on Slurm, the jobs
        are looked at every :data:`~couette_dem.studies.slurm.KEEP_INTERVAL_S` meanwhile."""
        if self.client is not None:
            from dask.distributed import wait

            if self.slurm is None:
                return set(wait(list(pending), return_when="FIRST_COMPLETED").done)
            from couette_dem.studies.slurm import KEEP_INTERVAL_S

            while True:
                self.slurm.keep()
                try:
                    return set(wait(list(pending), timeout=KEEP_INTERVAL_S, return_when="FIRST_COMPLETED").done)
                except (TimeoutError, asyncio.TimeoutError):  # one and the same from Python 3.11
                    continue
        return set(cf.wait(pending, return_when=cf.FIRST_COMPLETED).done)

    @staticmethod
    def outcome(future: Any) -> tuple[Any, str | None]:
        """The future's result and None, or None and why it has none: the task itself never
        raises, so this is the cluster's word (Dask's ``KilledWorker``: its workers died
        ``distributed.scheduler.allowed-failures`` + 1 times while running it)."""
        try:
            return future.result(), None
        except Exception as err:
            return None, f"{type(err).__name__}: {err}"

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
        if self.slurm is not None:
            self.slurm.close()
