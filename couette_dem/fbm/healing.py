"""Fibers that heal: a bundle driven in steady stick-slip (after Selinger et al. 1991).

The paper suggests that fibers which "heal" keep the bundle "constantly at the edge of
failure" in the stick-slip regime. Our scheme, deliberately simple:

* Time is counted in **load steps**. One step: (1) the broken fibers whose delay has run out
  heal; (2) the external load ``F`` rises quasi-statically until the next fiber failure, and
  the cascade runs at fixed ``F`` (the rules of :mod:`couette_dem.fbm.rfbm`, random or equal
  sharing); the step records ``F`` and the burst size.
* A fiber broken during step ``t`` heals at the start of step ``t + delay``, with a fresh
  threshold drawn from the same distribution and **no load**: it takes its share of later
  load increases (``dF / n``) and of later redistributions, nothing of the past.
* When a cascade breaks every fiber, the bundle has yielded: that is a **slip** ("The final
  break-down corresponds to the system yield and triggers a slip event"). The external load
  drops to zero and the force network re-forms: at the next step every fiber is restored,
  with fresh thresholds and no load, and the next stick phase starts. (Had the fibers broken
  in the slip healed one by one, a lone healed fiber would carry the whole load increase and
  the bundle would degenerate into single-fiber slips.)
* ``delay=None`` (never heal during a stick phase): every stick-slip cycle is then a fresh
  bundle without healing, and the first cycle is exactly bundle 0 of
  :func:`couette_dem.fbm.run_bundles` with the same seed: the first slip happens at its
  strength, with the same loads and bursts.

The fresh thresholds come from their own stream (``STREAM_HEALING``), so healing never shifts
the random numbers of the sharing rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from couette_dem.common.errors import ConfigError

from .rfbm import load_step
from .run import check_counts
from .thresholds import STREAM_HEALING, STREAM_SHARING, Thresholds, as_seed, as_thresholds, bundle_uniforms, stream_key


@dataclass
class HealingTrace:
    """Load trace of a bundle with healing fibers.

    Attributes
    ----------
    force : ndarray (steps,)
        External load per fiber (``F / N``) at which each step's failure happened (0 when
        no fiber was intact).
    n_intact : ndarray of int (steps,)
        Intact fibers at the end of each step.
    burst : ndarray of int (steps,)
        Fibers broken in each step.
    slip_steps : ndarray of int
        Steps whose cascade broke every fiber.
    slip_strength : ndarray
        ``F / N`` at those slips (the yield loads of the stick-slip cycles).
    """

    force: np.ndarray
    n_intact: np.ndarray
    burst: np.ndarray
    slip_steps: np.ndarray
    slip_strength: np.ndarray


@njit(cache=True)
def _heal_kernel(
    x, pool, key, delay, t_start, n_steps, work, ring, ring_t, ints, floats, counter, force_tr, n_tr, burst_tr
):
    """Advance the healing bundle from step ``t_start``; returns the step reached.

    Stops early (returning that step) when ``pool`` runs out of fresh thresholds; all state
    lives in the arguments, so the caller refills the pool and calls again.
    """
    n_total = x.shape[0]
    slack, saved = work[0], work[1]
    ids, pos, queue = ring[0], ring[1], ring[2]
    inq = ring[3] != 0
    heal = ring[4]
    n, r_head, r_count, used = ints[0], ints[1], ints[2], 0
    offset, force = floats[0], floats[1]
    ctr = counter[0]
    random = ints[3] != 0
    t = t_start
    while t < n_steps:
        while r_count > 0 and ring_t[r_head] <= t:
            if used == pool.shape[0]:
                break
            f = heal[r_head]
            r_head = (r_head + 1) % n_total
            r_count -= 1
            x[f] = pool[used]
            used += 1
            slack[n] = x[f] + offset  # a healed fiber starts with no load
            ids[n] = f
            pos[f] = n
            inq[f] = False
            n += 1
        if r_count > 0 and ring_t[r_head] <= t:
            break  # pool exhausted
        if n > 0:
            n_start, n, offset, force, ctr = load_step(
                x, slack, ids, pos, queue, inq, saved, n, offset, force, key, ctr, random, False
            )
            force_tr[t] = force
            n_tr[t] = n
            burst_tr[t] = n_start - n
            if n == 0:  # slip: the bundle yielded; the load drops and every fiber re-forms
                force = 0.0
                offset = 0.0
                r_head = 0
                r_count = n_total
                for f in range(n_total):
                    heal[f] = f
                    ring_t[f] = t + 1
            elif delay > 0:
                for j in range(n_start - n):
                    w = (r_head + r_count) % n_total
                    heal[w] = queue[j]
                    ring_t[w] = t + delay
                    r_count += 1
        t += 1
    ints[0], ints[1], ints[2] = n, r_head, r_count
    floats[0], floats[1] = offset, force
    counter[0] = ctr
    for r in range(n_total):
        ring[3, r] = 1 if inq[r] else 0
    return t, used


def drive_with_healing(
    n_fibers: int,
    thresholds: str | Thresholds | object,
    delay: int | None,
    n_steps: int,
    *,
    sharing: str = "random",
    seed: int = 0,
) -> HealingTrace:
    """Drive one bundle with healing fibers through ``n_steps`` load steps.

    Parameters
    ----------
    n_fibers : int
        N >= 2.
    thresholds : str, Thresholds or frozen scipy.stats distribution
        Distribution of the initial and of the healed thresholds.
    delay : int or None
        Load steps between a fiber's failure and its healing (>= 1); None: never heal.
    n_steps : int
        Load steps to simulate.
    sharing : {"random", "equal"}
    seed : int
        The initial thresholds and sharing choices are those of bundle 0 of
        :func:`couette_dem.fbm.run_bundles` with this seed.

    Returns
    -------
    HealingTrace
    """
    check_counts(n_fibers, 1)
    if delay is not None and (isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 1):
        raise ConfigError("delay", delay, "an integer >= 1 (load steps), or None for no healing")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ConfigError("steps", n_steps, "an integer >= 1")
    if sharing not in ("random", "equal"):
        raise ConfigError("sharing", sharing, "one of ['equal', 'random']")
    dist = as_thresholds(thresholds)
    seed64 = as_seed(seed)
    x = dist.draw(seed64, 0, 1, n_fibers)[0].copy()
    key = stream_key(seed64, np.uint64(STREAM_SHARING), np.uint64(0))
    n = n_fibers
    work = np.empty((2, n))
    work[0] = x
    ring = np.zeros((5, n), dtype=np.int64)
    ring[0] = np.arange(n)
    ring[1] = np.arange(n)
    ring_t = np.zeros(n, dtype=np.int64)
    ints = np.array([n, 0, 0, 1 if sharing == "random" else 0], dtype=np.int64)
    floats = np.zeros(2)
    counter = np.zeros(1, dtype=np.uint64)
    force = np.zeros(n_steps)
    n_tr = np.zeros(n_steps, dtype=np.int64)
    burst = np.zeros(n_steps, dtype=np.int64)
    size = max(4096, 64 * n)  # fresh thresholds per refill; fixed, so shorter runs are prefixes
    t, refill = 0, 0
    while t < n_steps:
        pool = dist.from_uniform(bundle_uniforms(seed64, refill, 1, size, STREAM_HEALING)[0])
        t, _ = _heal_kernel(
            x,
            pool,
            key,
            0 if delay is None else int(delay),
            t,
            int(n_steps),
            work,
            ring,
            ring_t,
            ints,
            floats,
            counter,
            force,
            n_tr,
            burst,
        )
        refill += 1
    slips = np.flatnonzero((n_tr == 0) & (burst > 0))
    return HealingTrace(
        force=force / n_fibers, n_intact=n_tr, burst=burst, slip_steps=slips, slip_strength=force[slips] / n_fibers
    )
