"""Where a sweep runs: so many replicas at once, each on so many MPI ranks, from ``--cores N``
or ``--jobs J --np R --replicas-per-job K`` (``sweep --plan``, :mod:`couette_dem.studies.sweep_plan`).
"""

from __future__ import annotations

from dataclasses import dataclass

from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.studies.spec import SweepSpec


@dataclass(frozen=True)
class Allocation:
    """Where a sweep runs: ``slots`` replicas at once, each on ``ranks`` MPI ranks.

    Attributes
    ----------
    slots : int
        Replicas run at once (``--jobs`` x ``--replicas-per-job``, or ``--cores`` // ranks), -.
    ranks : int or None
        MPI ranks per replica (``--np``); None: each scene's ``numerics.ranks``.
    cores : int or None
        Cores of the allocation, -; None when the ranks are each scene's.
    description : str
        The allocation in words, for the report.
    """

    slots: int
    ranks: int | None
    cores: int | None
    description: str


def allocation(
    cores: int | None = None,
    jobs: int | None = None,
    ranks: int | None = None,
    replicas_per_job: int | None = None,
    *,
    spec: SweepSpec | None = None,
) -> Allocation:
    """The allocation of ``--cores N`` (replicas on ``ranks`` each, default the largest
    ``numerics.ranks`` of ``spec``'s scenes, as many as fit), or of ``--jobs J`` x ``--np R`` x
    ``--replicas-per-job K`` (J K replicas at once); the sweep's default (one replica at a
    time) when neither is given. ConfigError on a bad value or combination."""
    flags = {"--cores": cores, "--jobs": jobs, "--np": ranks, "--replicas-per-job": replicas_per_job}
    for flag, value in flags.items():
        if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
            raise ConfigError(flag, value, "must be an integer >= 1")
    if cores is not None:
        if jobs is not None or replicas_per_job is not None:
            raise ConfigError("--cores", cores, "either --cores N or --jobs J --np R --replicas-per-job K, not both")
        per = ranks or _scene_ranks(spec)
        if cores < per:
            raise ConfigError("--cores", cores, f"at least the ranks of one replica ({per})")
        text = f"{cores} cores: {cores // per} replica(s) at once on {per} rank(s) each"
        return Allocation(cores // per, per, cores, text)
    j, k = jobs or 1, replicas_per_job or 1
    each = f"{ranks} rank(s)" if ranks else "the scenes' ranks"
    return Allocation(j * k, ranks, j * k * ranks if ranks else None, f"{j} job(s) x {k} replica(s) per job x {each}")


def _scene_ranks(spec: SweepSpec | None) -> int:
    """The largest ``numerics.ranks`` of the points' scenes (1 without a spec)."""
    if spec is None:
        return 1
    return max(config.scene_from_dict(p.scene_for(p.seeds[0])).numerics.ranks for p in spec.points)
