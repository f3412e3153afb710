"""The random load sharing bundle driven through an indexed min-heap: O(N log N) a bundle.

The rule and our reading of it are those of :mod:`couette_dem.fbm.rfbm`; so are the numbers.
:func:`couette_dem.fbm.rfbm.rfbm_bundle` finds the next fiber to fail by a scan over the intact
fibers' slacks at every load step, so a bundle of N fibers costs ~N^2. Here the slacks sit in a
binary min-heap indexed by fiber (``heap`` holds fibers, ``hpos[g]`` where fiber ``g`` sits in
it, keyed by ``slack[g]``):

* driving reads the weakest fiber at the top, and whether another ties with it from the top's
  two children (fibers equal to the minimum form a subtree under the top);
* a fiber's slack that shrinks by its share sifts up (decrease-key), a broken fiber leaves the
  heap (its place taken by the heap's last entry, sifted up or down);

so a load step costs O(log N) per broken fiber. The compact swap-remove arrays ``ids`` and
``pos`` stay, since the random picks are by position among the intact fibers: the same picks
from the same counter-based stream as the scanning kernel, the same floating-point operations in
the same order, hence the same strengths, final sizes, loads and bursts bit for bit (tested).
Where the weakest fiber is not alone at its threshold (ties, of probability zero for continuous
thresholds; or fibers that break at zero load), the step queues the fibers at their threshold by
a scan in position order, as the scanning kernel does.

The loads before the final rupture are those at the start of the final cascade, which is known
to be final only once it runs; instead of saving every fiber's load before each cascade (N per
step, ~N^2 a bundle), each cascade logs what it changes (the swap-removes and the slacks before
each share) and the final one is undone from its log, which costs its own length.

:func:`rfbm_run` loads M bundles with this kernel from :data:`HEAP_FROM` fibers on, and
with the scanning one below, where its vectorised scan is the faster (or with the one asked
for: ``kernel="heap"`` or ``"scan"``), a block of bundles per thread.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike

from couette_dem.common.errors import ConfigError

from .rfbm import rfbm_bundle
from .thresholds import STREAM_SHARING, stream_key, uniform_at


@njit(cache=True, inline="always")
def _sift_up(heap, hkey, hpos, k, v):
    """Move the entry at heap index ``k``, whose slack is now ``v``, up to its place."""
    g = heap[k]
    while k > 0:
        parent = (k - 1) >> 2
        if hkey[parent] <= v:
            break
        h = heap[parent]
        heap[k] = h
        hkey[k] = hkey[parent]
        hpos[h] = k
        k = parent
    heap[k] = g
    hkey[k] = v
    hpos[g] = k


@njit(cache=True, inline="always")
def _sift_down(heap, hkey, hpos, k, size):
    """Move the entry at heap index ``k`` down to its place in ``heap[:size]``."""
    g = heap[k]
    v = hkey[k]
    while True:
        c = 4 * k + 1
        if c >= size:
            break
        vc = hkey[c]
        last = min(c + 4, size)
        for j in range(c + 1, last):
            if hkey[j] < vc:
                c = j
                vc = hkey[j]
        if vc >= v:
            break
        h = heap[c]
        heap[k] = h
        hkey[k] = vc
        hpos[h] = k
        k = c
    heap[k] = g
    hkey[k] = v
    hpos[g] = k


@njit(cache=True, inline="always")
def _heap_remove(heap, hkey, hpos, g, size):
    """Take fiber ``g`` out of ``heap[:size]``; its last entry fills the hole."""
    k = hpos[g]
    size -= 1
    if k != size:
        v = hkey[size]
        heap[k] = heap[size]
        hpos[heap[k]] = k
        if v < hkey[k]:
            _sift_up(heap, hkey, hpos, k, v)
        else:
            hkey[k] = v
            _sift_down(heap, hkey, hpos, k, size)


@njit(cache=True, inline="always")
def _take_share(slack, heap, hkey, hpos, sh_g, sh_v, nsh, g, share, save):
    """Fiber ``g`` takes ``share`` of a failed fiber's load (its slack shrinks, it sifts up);
    with ``save`` its slack before is logged. Returns the log's new length."""
    if save:
        sh_g[nsh] = g
        sh_v[nsh] = slack[g]
        nsh += 1
    slack[g] -= share
    _sift_up(heap, hkey, hpos, hpos[g], slack[g])
    return nsh


@njit(cache=True)
def _save_start(x, slack, ids, saved, brk_f, brk_r, nbrk, sh_g, sh_v, nsh, n, offset):
    """Undo the cascade's log (swap-removes and shares, newest first) and write the loads of
    the fibers intact at its start into ``saved``, in their positions of then; returns their count."""
    for j in range(nsh - 1, -1, -1):
        slack[sh_g[j]] = sh_v[j]
    for j in range(nbrk - 1, -1, -1):
        r = brk_r[j]
        ids[n] = ids[r]
        ids[r] = brk_f[j]
        n += 1
    for r in range(n):
        saved[r] = x[ids[r]] - slack[ids[r]] + offset
    return n


@njit(cache=True, inline="always")
def _tied(hkey, n, m):
    """Whether another fiber's slack equals the top's ``m``: fibers equal to the minimum form a
    subtree under the top, so one of its children is."""
    for j in range(1, min(5, n)):
        if hkey[j] == m:
            return True
    return False


@njit(cache=True)
def _reset_heap(x, slack, ids, pos, heap, hkey, hpos, inq):
    """Intact, unloaded bundle in heap order; returns the sum of the thresholds and of their magnitudes."""
    n = x.shape[0]
    total = 0.0
    scale = 0.0
    for r in range(n):
        slack[r] = x[r]
        ids[r] = r
        pos[r] = r
        heap[r] = r
        hkey[r] = x[r]
        hpos[r] = r
        inq[r] = False
        total += x[r]
        scale += abs(x[r])
    for k in range((n - 2) // 4, -1, -1):
        _sift_down(heap, hkey, hpos, k, n)
    return total, scale


@njit(cache=True, inline="always")
def _queue_at_threshold(x, slack, ids, queue, inq, n, offset, rest):
    """Queue every intact fiber at its threshold, in position order (ties, fibers at zero load).
    Returns the queue's length and ``rest`` less their thresholds."""
    tail = 0
    for r in range(n):
        g = ids[r]
        if slack[g] <= offset:
            queue[tail] = g
            inq[g] = True
            rest -= x[g]
            tail += 1
    return tail, rest


@njit(cache=True)
def _load_error(x, slack, ids, n, offset, force):
    """``|sum of the intact fibers' loads - force| / force``."""
    total = 0.0
    for r in range(n):
        total += x[ids[r]] - slack[ids[r]] + offset
    return abs(total - force) / force if force > 0 else abs(total)


@njit(cache=True)
def rfbm_heap_bundle(x, key, work, iwork, inq, hist, check, save):
    """Load one bundle with random sharing to complete failure, in O(N log N).

    The numbers of :func:`couette_dem.fbm.rfbm.rfbm_bundle` (the same results), with the
    weakest fiber kept at the top of a heap instead of found by a scan.

    Parameters
    ----------
    x : float64[N]
        Thresholds.
    key : uint64
        The bundle's sharing stream.
    work : float64[5, N]
        Work rows (contents ignored on entry): slacks by fiber, the loads before the final
        rupture (``work[1]``), the heap's keys, the slack log (2 N).
    iwork : int32[9, N]
        Work rows: ``ids``, ``pos``, ``heap``, ``hpos``, ``queue``, the break log (fibers,
        positions) and the share log's fibers (2 N).
    inq : bool[N]
        Work array: queued to break.
    hist : int64[N + 1]
        Burst histogram, incremented (final burst excluded).
    check : bool
        Track the total-load conservation error.
    save : bool
        Keep the loads before the final rupture in ``work[1]``.

    Returns
    -------
    strength : float
        External load at the final cascade.
    n_final : int
        Fibers intact when it starts; their loads are in ``work[1, :n_final]`` if ``save``.
    error : float
        Largest ``|sum of loads - F| / F`` after any cascade (0 unless ``check``).
    """
    n = x.shape[0]
    slack, saved, hkey, sh_v = work[0], work[1], work[2], work[3:].reshape(-1)
    ids, pos, heap, hpos, queue, brk_f, brk_r = iwork[0], iwork[1], iwork[2], iwork[3], iwork[4], iwork[5], iwork[6]
    sh_g = iwork[7:].reshape(-1)
    rest, scale = _reset_heap(x, slack, ids, pos, heap, hkey, hpos, inq)  # rest: thresholds of the intact, unqueued
    offset = 0.0
    force = 0.0
    counter = np.uint64(0)
    error = 0.0
    while True:
        m = hkey[0]  # drive to the next failure
        ties = _tied(hkey, n, m)
        single = m > offset and not ties
        if m > offset:
            force += (m - offset) * n
            offset = m
        if single:
            queue[0] = heap[0]
            inq[heap[0]] = True
            rest -= x[heap[0]]
            tail = 1
        else:
            tail, rest = _queue_at_threshold(x, slack, ids, queue, inq, n, offset, rest)
        head = 0
        tol = 1e-9 * (force + scale)
        n_start = n
        nbrk = 0
        nsh = 0
        while head < tail and n > 0:  # cascade at fixed force
            if force - rest > tol:  # no stable state is left: the final cascade (see rfbm_bundle)
                break
            f = queue[head]
            head += 1
            r = pos[f]
            load = x[f] - slack[f] + offset
            _heap_remove(heap, hkey, hpos, f, n)
            n -= 1
            ids[r] = ids[n]
            pos[ids[r]] = r
            if save:
                brk_f[nbrk] = f
                brk_r[nbrk] = r
                nbrk += 1
            if n == 0:
                break
            r1 = 0
            r2 = 0
            if n == 1:
                nsh = _take_share(slack, heap, hkey, hpos, sh_g, sh_v, nsh, ids[0], load, save)
            else:
                r1 = int(uniform_at(key, counter) * n)
                r2 = int(uniform_at(key, counter + np.uint64(1)) * (n - 1))
                p = uniform_at(key, counter + np.uint64(2))
                counter += np.uint64(3)
                if r2 >= r1:
                    r2 += 1
                nsh = _take_share(slack, heap, hkey, hpos, sh_g, sh_v, nsh, ids[r1], p * load, save)
                nsh = _take_share(slack, heap, hkey, hpos, sh_g, sh_v, nsh, ids[r2], (1.0 - p) * load, save)
            for rr in (r1, r2):
                g = ids[rr]
                if slack[g] <= offset and not inq[g]:
                    inq[g] = True
                    rest -= x[g]
                    queue[tail] = g
                    tail += 1
        if n == 0 or head < tail:  # the final cascade, run out or cut short
            if save:
                _save_start(x, slack, ids, saved, brk_f, brk_r, nbrk, sh_g, sh_v, nsh, n, offset)
            return force, n_start, error
        hist[n_start - n] += 1
        if check:
            error = max(error, _load_error(x, slack, ids, n, offset, force))


@njit(cache=True, parallel=True)
def _rfbm_rows(x, seed, start, n_blocks, keep, check, scan):
    m, n = x.shape
    strength = np.empty(m)
    n_final = np.empty(m, dtype=np.int64)
    error = np.zeros(m)
    loads = np.full((min(keep, m), n), np.nan)
    hist = np.zeros((n_blocks, n + 1), dtype=np.int64)
    for blk in prange(n_blocks):
        lo = blk * m // n_blocks
        hi = (blk + 1) * m // n_blocks
        work = np.empty((5, n))
        iwork = np.empty((9, 1 if scan else n), dtype=np.int32)  # half the memory traffic of int64
        iscan = np.empty((3, n if scan else 1), dtype=np.int64)
        inq = np.empty(n, dtype=np.bool_)
        saved = work[1]
        for b in range(lo, hi):
            key = stream_key(seed, np.uint64(STREAM_SHARING), np.uint64(start + b))
            if scan:
                s, k, e = rfbm_bundle(
                    x[b], key, work[0], iscan[0], iscan[1], iscan[2], inq, saved, hist[blk], check, b < keep
                )
            else:
                s, k, e = rfbm_heap_bundle(x[b], key, work, iwork, inq, hist[blk], check, b < keep)
            strength[b] = s
            n_final[b] = k
            error[b] = e
            if b < keep and s > 0:
                mean = s / k
                for j in range(k):
                    loads[b, j] = saved[j] / mean
    return strength, n_final, error, loads, hist.sum(axis=0)


#: the kernels of :func:`rfbm_run`: the heap's (O(N log N) a bundle), the scan's (~N^2, the
#: reference, and the faster below ~1e3 fibers, where a vectorised scan beats the heap's
#: scattered reads: ``couette-dem bench fbm``), or the one of the two for the bundle's size
KERNELS = ("auto", "heap", "scan")
#: ``kernel="auto"`` drives with the heap from this many fibers on
HEAP_FROM = 1500


def rfbm_run(
    x: ArrayLike,
    seed: int | np.integer,
    start: int = 0,
    keep: int = 0,
    check: bool = False,
    kernel: str = "auto",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Load bundles with random load sharing to complete failure.

    Parameters
    ----------
    x : ndarray, shape (M, N)
        Thresholds of bundles ``start .. start+M-1``.
    seed : numpy.uint64
        Run seed; bundle ``start + i`` uses the sharing stream keyed by ``(seed, start + i)``.
    start : int
        Global index of the first row.
    keep : int
        Keep the normalised loads before the final rupture of the first ``keep`` rows.
    check : bool
        Measure the load conservation error after every cascade.
    kernel : {"auto", "heap", "scan"}
        :func:`rfbm_heap_bundle` (O(N log N) a bundle), :func:`~couette_dem.fbm.rfbm.rfbm_bundle`
        (a scan a load step, ~N^2), or the heap from :data:`HEAP_FROM` fibers on and the scan
        below; the same numbers.

    Returns
    -------
    strength : ndarray (M,)
        External load at failure (divide by N for the load per fiber).
    n_final : ndarray of int (M,)
        Fibers intact just before the final rupture.
    error : ndarray (M,)
        Largest relative conservation error of each bundle (zeros unless ``check``).
    loads : ndarray (min(keep, M), N)
        Loads before the final rupture over their bundle's mean, NaN-padded.
    burst_hist : ndarray of int (N + 1,)
        Burst counts by size, final cascades excluded.
    """
    if kernel not in KERNELS:
        raise ConfigError("kernel", kernel, f"one of {list(KERNELS)}")
    x = np.ascontiguousarray(x, dtype=float)
    if x.shape[-1] >= 2**31:
        raise ConfigError("fibers", x.shape[-1], "fewer than 2**31 (the heap's indexes are int32)")
    n_blocks = max(1, min(x.shape[0], 64))
    scan = kernel == "scan" or (kernel == "auto" and x.shape[-1] < HEAP_FROM)
    return _rfbm_rows(x, np.uint64(seed), np.int64(start), n_blocks, int(keep), bool(check), scan)
