"""A branched replica's run: a finished run (the trunk) continued from its newest restart file,
the grains kicked (:mod:`couette_dem.engine.branch`), measured for the trunk's measuring length.

A branch shares its trunk's prepared bed, geometry and plan (its folder holds the trunk's
scene), starts where the trunk's start-up transient is long past, and differs from it and from
its sibling branches by its kick alone: its own ``seed``. The kick's standard deviation per
velocity component is ``perturbation`` times the plate-edge speed omega0 r_eff. Its provenance
records the trunk, the start step, the seed and the kick (``branch``).
"""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

from couette_dem.common.errors import ConfigError, CouetteError
from couette_dem.common.files import BRANCH_RESTART
from couette_dem.engine.job import EngineJob
from couette_dem.engine.runner import EngineProfile
from couette_dem.geometry.constants import effective_radius
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.interrupted import under_way
from couette_dem.runs.provenance import BranchRecord
from couette_dem.runs.run import (
    RunOutcome,
    _bed_of,
    _finish,
    _provenance,
    _record,
    disk_full_is_clear,
    with_ranks,
)
from couette_dem.scene.plan import Plan, make_plan


def kick_sigma(scene, perturbation: float) -> float:
    """Standard deviation of the kick per velocity component, m/s: ``perturbation`` (-) times
    the plate-edge speed omega0 r_eff of ``scene``."""
    return float(perturbation) * scene.drive.omega * effective_radius(scene.cell.inner_radius, scene.cell.outer_radius)


def run_branch(
    trunk: str | Path,
    out: str | Path,
    *,
    seed: int,
    perturbation: float = 1e-3,
    ranks: int | None = None,
    force: bool = False,
    progress: bool = False,
    plot: bool = False,
    profile: EngineProfile | None = None,
) -> RunOutcome:
    """Run a branch of the finished run ``trunk`` in the run folder ``out``.

    Parameters
    ----------
    trunk : str or Path
        A finished run folder with grains (its newest restart file is the branch's start).
    out : str or Path
        The branch's run folder.
    seed : int
        The kick's seed (>= 1; the engine's seeds are :func:`couette_dem.engine.branch.prime_seeds`).
    perturbation : float
        Standard deviation of the kick per velocity component over the plate-edge speed, -
        (> 0, at most 0.1).
    ranks : int, optional
        MPI ranks (default the trunk's scene's); the kick's draws depend on them.
    force : bool
        Replace an existing run folder at ``out``.
    progress, plot : bool
        Show a progress bar; write ``trace.png``.

    Raises
    ------
    ConfigError
        A bad seed or perturbation, or a trunk that is not a finished run with grains and a
        restart file, before any engine starts.
    """
    if not (isinstance(perturbation, float | int) and not isinstance(perturbation, bool) and 0 < perturbation <= 0.1):
        raise ConfigError("branch.perturbation", perturbation, "a number in (0, 0.1]: kick rms / plate-edge speed")
    if not isinstance(seed, int) or isinstance(seed, bool) or not 1 <= seed < 2**31:
        raise ConfigError("run.seed", seed, "an integer in [1, 2^31)")
    source = RunFolder(trunk)
    if not source.finished():
        raise ConfigError("trunk", str(source.path), "a finished run folder (trace.h5 and a finished provenance)")
    restarts = source.restart_files()
    bed = _bed_of(source)
    if not restarts or bed is None:
        raise ConfigError("trunk", str(source.path), "a run with grains that kept its newest restart file")
    step, restart = restarts[-1]
    plan = make_plan(with_ranks(source.scene(), ranks))
    folder = RunFolder(out)
    folder.check_output(force=force, resume=False)
    profile = profile or EngineProfile()
    profile.resolve(plan.scene.numerics.ranks)
    with folder.lock(), disk_full_is_clear(folder):
        folder.check_output(force=force, resume=False)  # again, now that no other run writes here
        return _branch(plan, source, folder, restart, step, seed, perturbation, profile, progress, plot)


def _branch(
    plan: Plan,
    source: RunFolder,
    folder: RunFolder,
    restart: Path,
    step: int,
    seed: int,
    perturbation: float,
    profile: EngineProfile,
    progress: bool,
    plot: bool,
) -> RunOutcome:
    """Run the branch of ``source`` at ``step`` (its restart file ``restart``) in ``folder``."""
    text = source.scene_text()
    bed = _bed_of(source)
    folder.reset(text)
    shutil.copyfile(restart, folder.path / BRANCH_RESTART)
    sigma = kick_sigma(plan.scene, perturbation)
    origin = BranchRecord(
        trunk=str(source.path.resolve()),
        trunk_seed=plan.scene.run.seed,
        seed=seed,
        start_step=step,
        perturbation=float(perturbation),
        kick_sigma=sigma,
    )
    prov = under_way(replace(_provenance(plan, text, profile, bed), branch=origin), step, plan.scene.numerics.ranks)
    folder.write_provenance(prov)
    job = EngineJob.branch(plan, BRANCH_RESTART, step, bed, sigma=sigma, seed=seed)
    result = job.run(folder.path, profile, progress=progress)
    if "COUETTE_BRANCH" not in result.markers:
        raise CouetteError(f"the engine did not report the branch's kick (see {folder.screen})")
    prov = _record(prov, result, plan, first_step=step, atom_steps=plan.n_atoms * plan.steps["measure"])
    outcome = _finish(plan, folder, prov, plot, resumed_from=None, start_step=step)
    (folder.path / BRANCH_RESTART).unlink(missing_ok=True)
    return outcome
