"""Branched replicas: a measuring run continued from another run's restart file, every moving
grain's velocity kicked by a small random amount, so that the new run decorrelates from its
trunk (granular shear flow is chaotic) without paying a bed and a start-up transient of its own.

The kick is Gaussian, of standard deviation ``sigma`` (m/s) per velocity component, drawn by the
engine (``normal()`` in an atom-style variable, ``kick.in``) from three seeds that the replica's
own ``run.seed`` gives (:func:`prime_seeds`: the engine takes primes above 10000 only). The
draws depend on the MPI decomposition, so a branch is reproducible at one number of ranks.
"""

from __future__ import annotations

import math
from pathlib import Path

from couette_dem.common.files import RESUME_DECK_FILE
from couette_dem.engine import deck
from couette_dem.engine.state import Bed
from couette_dem.engine.templates import InputSet, fmt_number, render
from couette_dem.scene.plan import Plan

#: the engine's random number generators take seeds that are primes above this
ENGINE_SEED_FLOOR = 10000
#: stride between the seeds of consecutive run.seed values (a prime, so streams do not overlap)
_SEED_STRIDE = 7919


def _is_prime(n: int) -> bool:
    if n < 2 or n % 2 == 0:
        return n == 2
    return all(n % d for d in range(3, math.isqrt(n) + 1, 2))


def prime_seeds(seed: int, count: int = 3) -> list[int]:
    """``count`` distinct primes above :data:`ENGINE_SEED_FLOOR`, a function of ``seed`` (>= 1)
    alone: the engine seeds of a branch's kick."""
    if not isinstance(seed, int) or seed < 1:
        raise ValueError(f"seed must be an integer >= 1, not {seed!r}")
    n = ENGINE_SEED_FLOOR + _SEED_STRIDE * seed
    out: list[int] = []
    while len(out) < count:
        n += 1
        if _is_prime(n):
            out.append(n)
    return out


def kick_block(sigma: float, seed: int, start_step: int) -> str:
    """The deck block that kicks every moving grain (``kick.in``); ``sigma`` in m/s (> 0)."""
    if not (isinstance(sigma, float | int) and math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"the kick's sigma must be a finite number > 0 (m/s), not {sigma!r}")
    sx, sy, sz = prime_seeds(seed)
    return render(
        "kick",
        {
            "kick_sigma": fmt_number(float(sigma)),
            "kick_seed_x": sx,
            "kick_seed_y": sy,
            "kick_seed_z": sz,
            "start_step": start_step,
        },
    )


def render_branch_inputs(
    plan: Plan, restart_file: str | Path, bed: Bed | None, *, start_step: int, sigma: float, seed: int
) -> InputSet:
    """The deck of a branch: the trunk's measuring run from its restart file ``restart_file``
    (relative to the branch's folder) written at ``start_step``, the grains kicked, then
    measured for the plan's measuring length (``plan.steps['measure']`` steps)."""
    text = deck.build_resume_deck(
        plan,
        restart_file,
        bed,
        run_to=start_step + plan.steps["measure"],
        before=kick_block(sigma, seed, start_step),
    )
    return InputSet(files={RESUME_DECK_FILE: text}, deck=RESUME_DECK_FILE)
