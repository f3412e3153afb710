"""The SLURM example (scripts/slurm_sweep.py) asks SLURM for every rank of the replicas a job
runs at once, and gives its Dask worker one thread per replica (no SLURM needed to check)."""

import importlib.util
import re
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "slurm_sweep.py"


def _module():
    spec = importlib.util.spec_from_file_location("slurm_sweep", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(("ranks", "replicas"), [(4, 2), (1, 6)])
def test_a_job_books_every_rank_and_runs_one_replica_per_thread(ranks, replicas):
    pytest.importorskip("dask_jobqueue")
    cluster = _module().make_cluster(
        ranks=ranks, replicas_per_job=replicas, memory="8GB", walltime="01:00:00", prologue=["module load openmpi"]
    )
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert f"#SBATCH --cpus-per-task={ranks * replicas}" in script
    assert "#SBATCH -n 1" in script and "#SBATCH -t 01:00:00" in script
    assert re.search(rf"--nthreads {replicas}\b", script)
    assert script.index("module load openmpi") < script.index("dask_worker")
