"""The Slurm options of a sweep (no Slurm needed): the [slurm] table and the command line's
options checked with clear errors, the command line over the table, and the batch script a job
is submitted with (every rank of the replicas it runs at once booked, one Dask thread per
replica, the prologue before the worker)."""

import argparse
import re

import pytest

from couette_dem.cli import main, sweep_cmds
from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.studies.slurm import SlurmOptions, job_memory, make_cluster
from couette_dem.studies.sweep_file import read_sweep_file
from tests import scenes

GRID = '[sweep]\n"drive.omega" = [0.05, 0.1]\n'


def _sweep_file(tmp_path, body):
    (tmp_path / "base.toml").write_text(config.dumps_toml(scenes.CALIBRATION))
    path = tmp_path / "sweep.toml"
    path.write_text('base = "base.toml"\n' + GRID + body)
    return path


@pytest.mark.parametrize(
    ("table", "words"),
    [
        ("jobs = 0", ["slurm.jobs", "0", "an integer >= 1"]),
        ("replicas_per_job = 1.5", ["slurm.replicas_per_job", "1.5", "an integer >= 1"]),
        ('walltime = "4 hours"', ["slurm.walltime", "4 hours", "D-HH:MM:SS"]),
        ('memory = "lots"', ["slurm.memory", "lots", "'4GB'"]),
        ('partition = "a b"', ["slurm.partition", "a b", "no spaces"]),
        ("prologue = 'module load openmpi'", ["slurm.prologue", "a list of shell lines"]),
        ("nodes = 2", ["slurm.nodes", "unknown key", "replicas_per_job"]),
    ],
)
def test_a_bad_slurm_table_is_refused_naming_the_key_the_value_and_what_is_allowed(tmp_path, table, words):
    with pytest.raises(ConfigError) as err:
        read_sweep_file(_sweep_file(tmp_path, "[slurm]\n" + table + "\n"))
    for word in words:
        assert word in str(err.value)


def _args(argv):
    parser = argparse.ArgumentParser()
    sweep_cmds.register(parser.add_subparsers())
    return parser.parse_args(["sweep", "SWEEP.toml", "--out", "o", *argv])


def test_the_command_line_wins_over_the_table_and_slurm_options_need_slurm(tmp_path, capsys):
    path = _sweep_file(tmp_path, '[slurm]\njobs = 8\nreplicas_per_job = 2\nwalltime = "04:00:00"\nprologue = ["x"]\n')
    spec = read_sweep_file(path)
    assert spec.slurm == SlurmOptions(jobs=8, replicas_per_job=2, walltime="04:00:00", prologue=("x",))
    chosen = sweep_cmds.slurm_options(_args(["--slurm", "--jobs", "3", "--np", "2", "--memory", "6GB"]), spec)
    assert chosen == SlurmOptions(jobs=3, np=2, replicas_per_job=2, walltime="04:00:00", memory="6GB", prologue=("x",))
    assert sweep_cmds.slurm_options(_args([]), spec) is None  # the table alone runs nothing on Slurm
    with pytest.raises(ConfigError, match="--walltime"):
        sweep_cmds.slurm_options(_args(["--slurm", "--walltime", "soon"]), spec)
    rc = main(["sweep", str(path), "--out", str(tmp_path / "o"), "--partition", "gpu"])
    assert rc == 2 and "--partition = 'gpu' is invalid: a Slurm option: only with --slurm" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(("ranks", "replicas"), [(4, 2), (1, 6)])
def test_a_job_books_every_rank_and_runs_one_replica_per_thread(ranks, replicas):
    pytest.importorskip("dask_jobqueue")
    options = SlurmOptions(
        replicas_per_job=replicas,
        walltime="01:00:00",
        partition="compute",
        account="granular",
        prologue=("module load openmpi",),
    )
    cluster = make_cluster(options, ranks, "8GB")
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert f"#SBATCH --cpus-per-task={ranks * replicas}" in script
    assert "#SBATCH -n 1" in script and "#SBATCH -t 01:00:00" in script
    assert "#SBATCH -p compute" in script and "#SBATCH -A granular" in script and "#SBATCH --mem=8G" in script
    assert re.search(rf"--nthreads {replicas}\b", script)
    assert script.index("module load openmpi") < script.index("dask_worker")


def test_without_a_walltime_the_partition_decides_and_memory_follows_the_plans():
    pytest.importorskip("dask_jobqueue")
    cluster = make_cluster(SlurmOptions(), 1, job_memory(SlurmOptions(replicas_per_job=3), 400.0))
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert "#SBATCH -t" not in script and "--cpus-per-task=1" in script
    assert "#SBATCH --mem=3G" in script  # 3 x 400 MB + 1 GB for the worker, in whole GiB
    assert job_memory(SlurmOptions(memory="20GB"), 400.0) == "20GB"
