"""Random load sharing fiber bundle (RFBM), as in Dalton et al.

The paper's rule
----------------
    "The FBM adopted here assumes instead that whenever a fiber fails its load is
    re-distributed in random proportions p in [0,1] and q=1-p among two other fibers chosen
    randomly from the remaining fibers (Random FBM)."

The driving is described once, for democratic sharing, which the random rule replaces only in
how a failed fiber's load is passed on: "Then the stress on the system is further increased
until the following fiber breaks, and so on."

Our reading
-----------
The paper does not say how the external load ``F`` reaches the fibers. We read it as follows.

* **Driving.** The external load is carried by the intact fibers; when it grows by ``dF``,
  each intact fiber's load grows by the same ``dF / n`` (``n`` intact fibers), as it does in
  the democratic bundle the paper starts from. Load that fibers received by redistribution
  stays where the random sharing put it, so loads become heterogeneous. Quasi-statically,
  ``dF = n * min_i (x_i - l_i)`` over the intact fibers: the smallest increase that brings
  one fiber to its threshold ``x_i``.
* **Failure.** A fiber breaks when its load reaches its threshold (``l_i >= x_i``). Its
  whole load goes in proportions ``p`` and ``q = 1 - p``, ``p`` uniform on [0, 1], to two
  distinct fibers drawn uniformly among the fibers still intact (which may include fibers
  already overloaded and waiting to break: they pass the load on when they break). If only
  one fiber is left, it takes the whole load.
* **Cascade.** At fixed ``F``, overloaded fibers break one at a time, first overloaded first
  broken, until no intact fiber is overloaded (the bundle is stable and driving resumes), or
  none is left. The total load on the intact fibers equals ``F`` throughout (checked).
* **Strength.** ``F`` never decreases, so the bundle strength ``S`` is the external load
  that triggers the final cascade, the one that breaks all fibers. We report ``S / N``, the
  load per fiber at failure (Daniels' convention).
* **Loads before the final rupture.** The loads of the fibers intact at ``F = S``, just as
  the final cascade starts (the triggering fiber at its threshold included): the last
  stable configuration, "fiber-loads at failure" in the caption of Fig. 3. They are reported
  divided by their bundle's mean ``S / n`` (the q-model convention, force over mean force).
* **Bursts.** The number of fibers broken in one cascade, i.e. per quasi-static load
  increase; the final cascade is counted apart.

Why this reading: "instead" changes the democratic model only at a failure, so the driving
stays democratic (every intact fiber takes the same share of a load increase); equal
redistribution then gives back the democratic bundle (to round-off, checked in the tests); and the
q-model the paper invokes is about how load is passed on, not about how it enters.

Sharing a failed fiber's load equally among all survivors instead gives back the democratic
bundle (the ``random=False`` branch of :func:`load_step`); with the random rule the load
concentrates, the strength drops on average, and the loads acquire the exponential tail of the
q-model the paper invokes.

Numerics
--------
The intact fibers are kept in compact arrays (swap-remove), as slacks ``x_i - b_i`` where
``b_i`` is the load received by redistribution, plus one common offset ``U`` (the load every
intact fiber received from driving): load ``l_i = x_i - slack_i + U``. Driving is then one
minimum over a contiguous array and sets ``U`` to it exactly, so the triggering fiber is
exactly at its threshold. Each bundle draws its own counter-based stream (see
:mod:`couette_dem.fbm.thresholds`), so results do not depend on chunking or threads. Its
uniforms are below 1, so the picks ``int(u * n)`` and ``int(u * (n - 1))`` stay among the
``n`` intact fibers. (The kernels here inline :func:`~couette_dem.fbm.thresholds.uniform_at`,
and numba keys the on-disk cache of this module to this file alone: after an edit of
``thresholds.py``, :func:`couette_dem.fbm.warmup.drop_stale_caches` empties it.)
:func:`load_step` is one step of the rule (the healing bundle drives with it);
:func:`rfbm_bundle` runs the same steps in one loop, stops the final cascade once it cannot end,
and gives the same numbers bit for bit (tested, as is its agreement with the plain-Python loop
of :mod:`couette_dem.fbm.reference`); both find the weakest fiber by a scan, ~N^2 a bundle.
:func:`couette_dem.fbm.rfbm_heap.rfbm_run` drives bundles of many fibers with
:func:`~couette_dem.fbm.rfbm_heap.rfbm_heap_bundle` instead, which keeps the slacks in a heap
(O(N log N) a bundle) and gives the same numbers again; below ~1e3 fibers the scan is the
faster, and it runs :func:`rfbm_bundle`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .thresholds import uniform_at


@njit(cache=True, inline="always")
def _break(x, slack, ids, pos, f, n, offset):
    """Break the intact fiber ``f``: the last of the ``n`` intact fibers takes its place in
    ``slack``, ``ids`` and ``pos`` (swap-remove). Inlined, as :func:`_share_randomly`.

    Returns
    -------
    load, n
        The load ``f`` carried, ``x[f] - slack + offset``, and the intact count, ``n - 1``.
    """
    r = pos[f]
    load = x[f] - slack[r] + offset
    n -= 1
    slack[r] = slack[n]
    ids[r] = ids[n]
    pos[ids[r]] = r
    return load, n


@njit(cache=True, inline="always")
def _share_randomly(slack, n, load, key, counter):
    """Pass a failed fiber's ``load`` on by the random rule, the one step both kernels share.

    Proportions ``p`` and ``1 - p`` (``p`` uniform on [0, 1)) go to two distinct fibers drawn
    uniformly among the ``n`` intact ones (positions in ``slack[:n]``, whose slacks shrink by
    their share); a fiber left alone takes the whole load. Inlined at compile time, so the
    kernels pay no call.

    Returns
    -------
    r1, r2, counter
        The positions that took the load (both 0 when ``n == 1``) and the stream counter past
        the three uniforms drawn.
    """
    if n == 1:
        slack[0] -= load
        return 0, 0, counter
    r1 = int(uniform_at(key, counter) * n)
    r2 = int(uniform_at(key, counter + np.uint64(1)) * (n - 1))
    p = uniform_at(key, counter + np.uint64(2))
    if r2 >= r1:
        r2 += 1
    slack[r1] -= p * load
    slack[r2] -= (1.0 - p) * load
    return r1, r2, counter + np.uint64(3)


@njit(cache=True)
def load_step(x, slack, ids, pos, queue, inq, saved, n, offset, force, key, counter, random, save):
    """One quasi-static load step: drive to the next failure, then cascade at fixed load.

    The intact fibers are ``ids[:n]`` with slacks ``slack[:n]``; fiber ``ids[r]`` carries
    ``x[ids[r]] - slack[r] + offset``. On return the fibers broken in this step are
    ``queue[:n_start - n]`` in the order they broke, and ``saved[:n_start]`` holds the loads
    of the ``n_start`` fibers intact when the cascade started (after driving) if ``save``.

    Parameters
    ----------
    random : bool
        Random sharing (two survivors, proportions p and 1 - p) if true, else equal sharing.
    save : bool
        Fill ``saved`` (one more pass over the intact fibers).

    Returns
    -------
    n_start, n, offset, force, counter
    """
    m = slack[0]
    arg = 0
    ties = 1
    for r in range(1, n):
        v = slack[r]
        if v < m:
            m = v
            arg = r
            ties = 1
        elif v == m:
            ties += 1
    single = m > offset and ties == 1  # only the weakest fiber is at its threshold
    if m > offset:
        force += (m - offset) * n
        offset = m
    head = 0
    tail = 0
    if save:
        for r in range(n):
            saved[r] = x[ids[r]] - slack[r] + offset
    if single:
        queue[0] = ids[arg]
        inq[ids[arg]] = True
        tail = 1
    else:
        for r in range(n):
            if slack[r] <= offset:
                queue[tail] = ids[r]
                inq[ids[r]] = True
                tail += 1
    n_start = n
    while head < tail and n > 0:
        load, n = _break(x, slack, ids, pos, queue[head], n, offset)
        head += 1
        if n == 0:
            break
        if not random:
            offset += load / n
            for rr in range(n):
                g = ids[rr]
                if slack[rr] <= offset and not inq[g]:
                    inq[g] = True
                    queue[tail] = g
                    tail += 1
            continue
        r1, r2, counter = _share_randomly(slack, n, load, key, counter)
        for rr in (r1, r2):
            g = ids[rr]
            if slack[rr] <= offset and not inq[g]:
                inq[g] = True
                queue[tail] = g
                tail += 1
    return n_start, n, offset, force, counter


@njit(cache=True)
def total_load(x, slack, ids, n, offset):
    """Sum of the loads of the intact fibers."""
    total = 0.0
    for r in range(n):
        total += x[ids[r]] - slack[r] + offset
    return total


@njit(cache=True, inline="always")
def _weakest(slack, n):
    """Smallest of ``slack[:n]``, its first position, and how many fibers share it.

    A four-way minimum (the minimum of doubles is exact in any order), then two passes the
    compiler vectorises: the fiber and the ties of one pass with a running minimum (as in
    :func:`load_step`), in half the time.
    """
    m0 = slack[0]
    m1 = m0
    m2 = m0
    m3 = m0
    r = 0
    while r + 4 <= n:
        v = slack[r]
        m0 = v if v < m0 else m0
        v = slack[r + 1]
        m1 = v if v < m1 else m1
        v = slack[r + 2]
        m2 = v if v < m2 else m2
        v = slack[r + 3]
        m3 = v if v < m3 else m3
        r += 4
    while r < n:
        v = slack[r]
        m0 = v if v < m0 else m0
        r += 1
    m0 = m1 if m1 < m0 else m0
    m2 = m3 if m3 < m2 else m2
    m = m2 if m2 < m0 else m0
    ties = 0
    for r in range(n):
        ties += slack[r] == m
    arg = 0
    while arg < n - 1 and slack[arg] != m:
        arg += 1
    return m, arg, ties


@njit(cache=True)
def _reset(x, slack, ids, pos, inq):
    """Intact, unloaded bundle; returns the sum of the thresholds and of their magnitudes."""
    total = 0.0
    scale = 0.0
    for r in range(x.shape[0]):
        slack[r] = x[r]
        ids[r] = r
        pos[r] = r
        inq[r] = False
        total += x[r]
        scale += abs(x[r])
    return total, scale


@njit(cache=True)
def rfbm_bundle(x, key, slack, ids, pos, queue, inq, saved, hist, check, save):
    """Load one bundle with random sharing to complete failure (compiled kernel).

    The rule of :func:`load_step` (``random=True``), written out in one loop: a call per step
    would cost more than the step (array reference counts). Two shortcuts that change no
    result:

    * the weakest fiber is found by :func:`_weakest` (the fiber and ties of
      :func:`load_step`'s single pass, in half the time);
    * the final cascade stops as soon as it cannot end: a stable bundle carries ``F`` on its
      intact fibers with every load below its threshold, so once ``F`` exceeds the sum of the
      thresholds of the intact fibers not yet queued to break (by more than 1e-9 of
      ``F + sum |x|``, far above the round-off of the loads), every fiber breaks. What that
      cascade would still compute is used by nobody: the strength, ``n_final`` and the loads
      before the rupture are known when it starts, and it is not a burst.

    Parameters
    ----------
    x : float64[N]
        Thresholds.
    key : uint64
        The bundle's sharing stream.
    slack, saved : float64[N]; ids, pos, queue : int64[N]; inq : bool[N]
        Work arrays (contents ignored on entry).
    hist : int64[N + 1]
        Burst histogram, incremented (final burst excluded).
    check : bool
        Track the total-load conservation error.
    save : bool
        Keep the loads before the final rupture in ``saved``.

    Returns
    -------
    strength : float
        External load at the final cascade.
    n_final : int
        Fibers intact when it starts; their loads are in ``saved[:n_final]`` if ``save``.
    error : float
        Largest ``|sum of loads - F| / F`` after any cascade (0 unless ``check``).
    """
    n = x.shape[0]
    rest, scale = _reset(x, slack, ids, pos, inq)  # rest: thresholds of the intact, unqueued fibers
    offset = 0.0
    force = 0.0
    counter = np.uint64(0)
    error = 0.0
    while True:
        m, arg, ties = _weakest(slack, n)  # drive to the next failure
        single = m > offset and ties == 1
        if m > offset:
            force += (m - offset) * n
            offset = m
        head = 0
        tail = 0
        if save:
            for r in range(n):
                saved[r] = x[ids[r]] - slack[r] + offset
        if single:
            g = ids[arg]
            queue[0] = g
            inq[g] = True
            rest -= x[g]
            tail = 1
        else:
            for r in range(n):
                if slack[r] <= offset:
                    g = ids[r]
                    queue[tail] = g
                    inq[g] = True
                    rest -= x[g]
                    tail += 1
        tol = 1e-9 * (force + scale)
        n_start = n
        # cascade at fixed force
        while head < tail and n > 0:
            if force - rest > tol:  # no stable state is left: this is the final cascade
                return force, n_start, error
            load, n = _break(x, slack, ids, pos, queue[head], n, offset)
            head += 1
            if n == 0:
                break
            r1, r2, counter = _share_randomly(slack, n, load, key, counter)
            for rr in (r1, r2):
                g = ids[rr]
                if slack[rr] <= offset and not inq[g]:
                    inq[g] = True
                    rest -= x[g]
                    queue[tail] = g
                    tail += 1
        if n == 0:
            return force, n_start, error
        hist[n_start - n] += 1
        if check:
            total = total_load(x, slack, ids, n, offset)
            err = abs(total - force) / force if force > 0 else abs(total)
            if err > error:
                error = err
