"""Sweeps on a Slurm cluster: the ``[slurm]`` table of a sweep file, and the cluster of its jobs.

``couette-dem sweep SWEEP.toml --out DIR --slurm`` runs the replicas on Dask workers that are
Slurm jobs (dask-jobqueue's ``SLURMCluster``, submitted with ``sbatch``; ``pip install
'couette_dem[sweep]'``). The sweep file may hold the options (the command line's win)::

    [slurm]
    jobs = 8                 # Slurm jobs (Dask workers) kept running
    np = 4                   # MPI ranks per replica (default: the scenes' numerics.ranks)
    replicas_per_job = 2     # replicas a job runs at once
    partition = "compute"    # sbatch -p (default: the cluster's default partition)
    account = "granular"     # sbatch -A
    walltime = "04:00:00"    # sbatch -t (default: the partition's)
    memory = "16GB"          # sbatch --mem per job (default: from the plans, see job_memory)
    prologue = ["module load openmpi"]   # shell lines each job runs before its worker

How the pieces fit:

* **A job is one Dask worker** (``sbatch -n 1 --cpus-per-task = np x replicas_per_job``) with
  one thread per replica it runs at once; each replica starts its engine as
  ``mpirun -np NP --oversubscribe liggghts ...`` inside the job (the launcher is
  ``$COUETTE_DEM_MPIRUN``; ``--oversubscribe`` lets Open MPI place the ranks on the job's CPUs
  although Slurm granted one task). Replicas are independent, so many small jobs queue faster
  than one large one.
* **Jobs are kept**: a job that ends (``scancel``, its walltime, a node lost) is submitted again
  (:meth:`SlurmPool.keep`); Dask gives the replica it was running to another worker, and that
  replica resumes from its restart files (a branch starts again from its trunk), so the sweep
  still ends with every replica once. A replica whose workers die more than Dask's
  ``distributed.scheduler.allowed-failures`` times is failed, and run again by ``--resume``.
* **Files**: the sweep folder, the bed store (``$COUETTE_DEM_BEDS``) and the package must be on a
  file system every node sees; the jobs inherit this process's environment (``sbatch``'s
  default); each job's output is ``DIR/slurm/couette-dem-JOBID.out|.err``.
"""

from __future__ import annotations

import math
import re
import shutil
import warnings
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from couette_dem.common.errors import ConfigError, CouetteError
from couette_dem.common.files import SLURM_LOGS

#: keys of the [slurm] table (and the command line's options), with what each allows
SLURM_KEYS = {
    "jobs": "an integer >= 1: Slurm jobs (Dask workers) kept running",
    "np": "an integer >= 1: MPI ranks per replica",
    "replicas_per_job": "an integer >= 1: replicas a job runs at once",
    "partition": "a Slurm partition name (no spaces)",
    "account": "a Slurm account name (no spaces)",
    "walltime": "a Slurm time limit: MINUTES, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS",
    "memory": "memory per job with its unit, e.g. '4GB' or '500MiB'",
    "prologue": "a list of shell lines each job runs before its worker",
}
_WALLTIME = re.compile(r"^\d+(-\d{1,2})?(:\d{1,2}){0,2}$")
_NAME = re.compile(r"^[^\s#'\"]+$")
#: memory of a job's Dask worker and the analysis of a replica's trace, beside the engines, MB
WORKER_MEMORY_MB = 1024
#: seconds between two looks at the jobs while replicas run (a lost job is submitted again)
KEEP_INTERVAL_S = 5.0
#: the name of the jobs in ``squeue``
JOB_NAME = "couette-dem"


@dataclass(frozen=True)
class SlurmOptions:
    """How a sweep's replicas run on Slurm (the ``[slurm]`` keys; see the module docstring).

    Attributes
    ----------
    jobs : int
        Slurm jobs (Dask workers) kept running, -.
    np : int or None
        MPI ranks per replica, -; None: the largest ``numerics.ranks`` of the sweep's scenes.
    replicas_per_job : int
        Replicas one job runs at once, -.
    partition, account : str or None
        ``sbatch -p`` and ``-A``; None: the cluster's defaults.
    walltime : str or None
        ``sbatch -t``, Slurm's time format (D-HH:MM:SS); None: the partition's default.
    memory : str or None
        ``sbatch --mem`` of a job, bytes with a unit ("16GB"); None: :func:`job_memory`.
    prologue : tuple of str
        Shell lines each job runs before its worker (``module load ...``).
    """

    jobs: int = 1
    np: int | None = None
    replicas_per_job: int = 1
    partition: str | None = None
    account: str | None = None
    walltime: str | None = None
    memory: str | None = None
    prologue: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        """The options as a JSON-ready table."""
        return {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v for f in fields(self)}


def _check(key: str, value: Any, where: str) -> Any:
    """``value`` for ``key`` as SlurmOptions keeps it; ConfigError naming ``where``.key otherwise."""
    from dask.utils import parse_bytes

    field = f"{where}.{key}" if where else f"--{key.replace('_', '-')}"
    ok = True
    if key in ("jobs", "np", "replicas_per_job"):
        ok = isinstance(value, int) and not isinstance(value, bool) and value >= 1
    elif key in ("partition", "account"):
        ok = isinstance(value, str) and bool(_NAME.match(value))
    elif key == "walltime":
        ok = isinstance(value, str) and bool(_WALLTIME.match(value))
    elif key == "memory":
        try:
            ok = isinstance(value, str) and parse_bytes(value) > 0
        except ValueError:
            ok = False
    elif key == "prologue":
        ok = isinstance(value, list | tuple) and all(isinstance(line, str) and "\n" not in line for line in value)
        value = tuple(value) if ok else value
    if not ok:
        raise ConfigError(field, value, SLURM_KEYS[key])
    return value


def read_table(table: Any, source: str) -> SlurmOptions:
    """The ``[slurm]`` table of a sweep file, checked (ConfigError naming the key, its value and
    what is allowed)."""
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [slurm]", table, "a table of " + ", ".join(SLURM_KEYS))
    values = {}
    for key, value in table.items():
        if key not in SLURM_KEYS:
            raise ConfigError(f"{source}: slurm.{key}", value, f"unknown key; allowed: {', '.join(SLURM_KEYS)}")
        values[key] = _check(key, value, f"{source}: slurm")
    return SlurmOptions(**values)


def with_options(base: SlurmOptions | None, **given: Any) -> SlurmOptions:
    """``base`` (a sweep file's table, or the defaults) with the command line's options that were
    given (not None) in their place, each checked."""
    chosen = {k: _check(k, v, "") for k, v in given.items() if v is not None}
    return replace(base or SlurmOptions(), **chosen)


def command_line(on: bool, table: SlurmOptions | None, **given: Any) -> SlurmOptions | None:
    """The options of ``--slurm`` (``on``): the sweep file's ``table`` with the command line's
    options that were given in their place; None without ``--slurm``, where an option of Slurm
    alone (not ``jobs`` or ``np``) is refused."""
    if on:
        return with_options(table, **given)
    for key, value in given.items():
        if value is not None and key not in ("jobs", "np"):
            raise ConfigError("--" + key.replace("_", "-"), value, "a Slurm option: only with --slurm")
    return None


def job_memory(options: SlurmOptions, replica_mb: float) -> str:
    """A job's ``--mem``: the options' own, else ``replicas_per_job`` replicas of ``replica_mb``
    (the plans' predicted memory of all ranks of a replica, MB) and :data:`WORKER_MEMORY_MB`,
    rounded up to a whole GiB."""
    if options.memory is not None:
        return options.memory
    mb = options.replicas_per_job * replica_mb + WORKER_MEMORY_MB
    return f"{math.ceil(mb / 1024)}GiB"


def make_cluster(options: SlurmOptions, ranks: int, memory: str, log_folder: str | Path | None = None) -> Any:
    """A dask-jobqueue ``SLURMCluster`` (no job submitted yet) whose jobs each run
    ``options.replicas_per_job`` replicas of ``ranks`` MPI ranks, each with ``memory``."""
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError as err:
        raise CouetteError("--slurm needs dask-jobqueue: pip install 'couette_dem[sweep]'") from err
    return SLURMCluster(
        # dask's cores are the worker's threads: one per replica running at once, each starting
        # its own mpirun; Slurm books the CPUs of all their ranks
        cores=options.replicas_per_job,
        processes=1,
        job_cpu=ranks * options.replicas_per_job,
        memory=memory,
        walltime=options.walltime,
        # without a walltime of ours the partition's default holds, not dask-jobqueue's 30 minutes
        job_directives_skip=[] if options.walltime else ["#SBATCH -t "],
        queue=options.partition,
        account=options.account,
        job_name=JOB_NAME,
        job_script_prologue=list(options.prologue),
        log_directory=None if log_folder is None else str(log_folder),
        scheduler_options={"dashboard_address": None},
    )


class SlurmJobLost(UserWarning):
    """A sweep's Slurm job ended before the sweep did; its replicas run again elsewhere."""


class SlurmPool:
    """The cluster of a sweep: ``options.jobs`` Slurm jobs, kept while it runs."""

    def __init__(self, options: SlurmOptions, ranks: int, replica_mb: float, out: Path) -> None:
        if shutil.which("sbatch") is None:
            raise CouetteError("--slurm: sbatch is not on PATH (this machine is not a Slurm login node)")
        self.jobs = options.jobs
        self.logs = out / SLURM_LOGS
        self.logs.mkdir(parents=True, exist_ok=True)
        self.seen: set[str] = set()  # ids of the jobs running at the last look
        self.cluster = make_cluster(options, ranks, job_memory(options, replica_mb), self.logs)
        self.cluster.scale(jobs=self.jobs)

    @property
    def scheduler_address(self) -> str:
        return str(self.cluster.scheduler_address)

    def keep(self) -> list[str]:
        """Submit again the jobs that have ended (dask-jobqueue forgets a lost worker's job
        ``distributed.deploy.lost-worker-timeout`` after it left, and scaling brings it back);
        returns the ids of the jobs found ended since the last look, each also told as a
        :class:`SlurmJobLost` warning."""
        current = {str(job.job_id) for job in self.cluster.workers.values() if getattr(job, "job_id", None)}
        ended = sorted(self.seen - current)
        for job_id in ended:
            warnings.warn(
                f"Slurm job {job_id} ended while the sweep ran (scancel, its walltime or its node lost; "
                f"its output: {self.logs}/{JOB_NAME}-{job_id}.err): another job is submitted, and the "
                "replicas it ran are run again, resuming from their restart files",
                SlurmJobLost,
                stacklevel=2,
            )
        self.seen = current
        self.cluster.scale(jobs=self.jobs)
        return ended

    def close(self) -> None:
        """Cancel the jobs and stop the scheduler."""
        self.cluster.close()
