"""Plain-Python fiber bundles: the yardstick of the benchmark and a second method for the tests.

Written for clarity, not speed: explicit per-fiber loads (no common offset), explicit lists,
Python integers for the random stream. :func:`rfbm_bundle_py` follows the same rule and draws
the same random numbers in the same order as the compiled kernel
(:func:`couette_dem.fbm.rfbm.rfbm_bundle`), so the two must agree bundle by bundle up to
round-off. :func:`els_bundle_py` loads an unsorted bundle with equal sharing by brute force.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

_MASK = (1 << 64) - 1
_GAMMA = 0x9E3779B97F4A7C15
_SALT = 0xD1B54A32D192ED03


def mix64_py(z: int) -> int:
    """SplitMix64 finaliser on Python integers."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def stream_key_py(seed: int, stream: int, index: int) -> int:
    """Key of the stream ``stream`` of bundle ``index``."""
    inner = mix64_py(mix64_py(seed) ^ ((stream * _SALT) & _MASK))
    return mix64_py((inner + index * _GAMMA) & _MASK)


def uniform_py(key: int, counter: int) -> float:
    """The ``counter``-th uniform in (0, 1) of the stream ``key``, the same draw as the
    compiled :func:`couette_dem.fbm.thresholds.uniform_at` (its top value, which rounds to 1.0,
    is the largest double below 1)."""
    z = mix64_py((key + (counter + 1) * _GAMMA) & _MASK)
    return min(((z >> 11) + 0.5) * 2.0**-53, 1.0 - 2.0**-53)


def rfbm_bundle_py(x: Sequence[float], key: int, record: list | None = None) -> tuple[float, list[float], list[int]]:
    """Random load sharing bundle, loaded quasi-statically to complete failure.

    Parameters
    ----------
    x : sequence of float
        Thresholds.
    key : int
        The bundle's sharing stream (see :func:`stream_key_py`, stream 1).
    record : list, optional
        If given, ``(external load, sum of intact loads)`` is appended after every cascade.

    Returns
    -------
    strength : float
        External load at the final cascade.
    loads_before : list of float
        Loads of the fibers intact when the final cascade starts.
    bursts : list of int
        Sizes of the cascades, the final one excluded.
    """
    n_total = len(x)
    intact = list(range(n_total))  # order matters: the random picks index into it
    where = list(range(n_total))
    load = [0.0] * n_total
    force = 0.0
    counter = 0
    bursts: list[int] = []
    while True:
        gap = min(x[i] - load[i] for i in intact)
        if gap > 0:
            force += gap * len(intact)
            for i in intact:
                load[i] += gap
        trigger = min(intact, key=lambda i: x[i] - load[i])
        queue = [i for i in intact if load[i] >= x[i] or i == trigger]
        queued = set(queue)
        before = [load[i] for i in intact]
        n_start = len(intact)
        while queue and intact:
            f = queue.pop(0)
            r = where[f]
            last = intact.pop()
            if last != f:
                intact[r] = last
                where[last] = r
            amount, load[f] = load[f], 0.0
            if not intact:
                break
            if len(intact) == 1:
                targets = [(intact[0], amount)]
            else:
                n = len(intact)
                r1 = int(uniform_py(key, counter) * n)
                r2 = int(uniform_py(key, counter + 1) * (n - 1))
                p = uniform_py(key, counter + 2)
                counter += 3
                if r2 >= r1:
                    r2 += 1
                targets = [(intact[r1], p * amount), (intact[r2], (1.0 - p) * amount)]
            for g, share in targets:
                load[g] += share
                if load[g] >= x[g] and g not in queued:
                    queued.add(g)
                    queue.append(g)
        if not intact:
            return force, before, bursts
        bursts.append(n_start - len(intact))
        if record is not None:
            record.append((force, sum(load[i] for i in intact)))


def els_bundle_py(x: Iterable[float]) -> tuple[float, list[int]]:
    """Equal load sharing bundle by brute force: explicit loads, no sorting.

    Returns
    -------
    strength : float
        The largest external load held (the load that triggers the final cascade).
    bursts : list of int
        Cascade sizes, the final one excluded.
    """
    intact = list(x)
    force = 0.0
    bursts: list[int] = []
    while True:
        weakest = min(intact)
        force = max(force, len(intact) * weakest)
        intact.remove(weakest)  # it is at its threshold (F / n == x up to round-off): it breaks
        size = 1
        while intact:
            share = force / len(intact)
            weak = [t for t in intact if t <= share]
            if not weak:
                break
            intact = [t for t in intact if t > share]
            size += len(weak)
        if not intact:
            return force, bursts
        bursts.append(size)
