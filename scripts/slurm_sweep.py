"""Run a sweep file on a SLURM cluster through dask-jobqueue (``pip install dask-jobqueue``).

How the pieces fit:

* **A worker is one SLURM job** (``-n 1 --cpus-per-task = ranks x replicas_per_job``) that runs
  ``replicas_per_job`` replicas at once: the worker has that many threads, and each thread runs
  one replica, which starts the engine as ``mpirun -np RANKS --oversubscribe liggghts ...``
  inside the job's allocation (the launcher is ``$COUETTE_DEM_MPIRUN``; ``--oversubscribe``
  lets Open MPI place the ranks on the job's CPUs although SLURM granted one task).
* **Jobs**: ``cluster.scale(jobs=J)`` asks for J such jobs; J x replicas_per_job replicas run
  at once. Replicas are independent (a sweep never needs two on one network), so many small
  jobs queue faster than one large one.
* **Memory**: per replica, the ``check`` command's prediction (RSS = 171 MB + 1.36 kB per atom
  + 0.028 kB per contact pair at the measured rates), times replicas_per_job, plus ~1 GB for the
  worker.
* **Beds** are shared through ``$COUETTE_DEM_BEDS`` on a shared file system: replicas that
  need the same prepared bed wait on its lock rather than making it twice.
* **Resume**: a killed or timed-out allocation loses only the replicas it was running; run the
  same command with ``--resume`` and the finished replicas are kept.

    python scripts/slurm_sweep.py scripts/studies/fig2.toml --out /scratch/fig2 \\
        --ranks 4 --replicas-per-job 2 --jobs 8 --walltime 04:00:00 --memory 16GB

``--print-job-script`` prints the batch script dask-jobqueue would submit and exits (no SLURM
needed: this is how ``tests/test_slurm_example.py`` checks it).
"""

from __future__ import annotations

import argparse


def make_cluster(
    *,
    ranks: int,
    replicas_per_job: int,
    memory: str,
    walltime: str,
    queue: str | None = None,
    account: str | None = None,
    prologue: list[str] | None = None,
):
    """A ``SLURMCluster`` whose jobs each run ``replicas_per_job`` replicas of ``ranks`` MPI ranks."""
    from dask_jobqueue import SLURMCluster

    return SLURMCluster(
        # dask's cores are the worker's threads: one per replica running at once, each
        # starting its own mpirun; SLURM books the CPUs of all their ranks
        cores=replicas_per_job,
        processes=1,
        job_cpu=ranks * replicas_per_job,
        memory=memory,
        walltime=walltime,
        queue=queue,
        account=account,
        job_script_prologue=prologue or [],
        scheduler_options={"dashboard_address": None},
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("sweep_file")
    p.add_argument("--out", required=True)
    p.add_argument("--ranks", type=int, default=4, help="MPI ranks per replica")
    p.add_argument("--replicas-per-job", type=int, default=2)
    p.add_argument("--jobs", type=int, default=4, help="SLURM jobs (workers)")
    p.add_argument("--memory", default="16GB", help="memory per job")
    p.add_argument("--walltime", default="04:00:00")
    p.add_argument("--queue", default=None)
    p.add_argument("--account", default=None)
    p.add_argument("--prologue", action="append", default=[], help="a shell line run first in each job")
    p.add_argument("--resume", action="store_true")
    p.add_argument("--print-job-script", action="store_true")
    args = p.parse_args(argv)
    cluster = make_cluster(
        ranks=args.ranks,
        replicas_per_job=args.replicas_per_job,
        memory=args.memory,
        walltime=args.walltime,
        queue=args.queue,
        account=args.account,
        prologue=args.prologue,
    )
    try:
        if args.print_job_script:
            print(cluster.job_script())
            return 0
        from couette_dem.studies.spec import read_sweep_file
        from couette_dem.studies.sweep import run_sweep

        cluster.scale(jobs=args.jobs)
        run_sweep(
            read_sweep_file(args.sweep_file),
            args.out,
            ranks=args.ranks,
            scheduler=cluster.scheduler_address,
            resume=args.resume,
            progress=True,
        )
    finally:
        cluster.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
