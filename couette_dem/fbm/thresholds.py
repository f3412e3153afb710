"""Fiber thresholds: the SPEC strings, their distributions, and per-bundle random streams.

A SPEC names a family and, optionally, its parameters::

    uniform                      low=0, high=1
    exponential                  scale=1, loc=0
    weibull:shape=2,scale=1      P(x) = 1 - exp(-(x/scale)**shape)
    gumbel:loc=1,scale=0.5       Gumbel of maxima, P(x) = exp(-exp(-(x-loc)/scale))
    gumbel_min:loc=1,scale=0.5   Gumbel of minima, P(x) = 1 - exp(-exp((x-loc)/scale))
    lognormal:sigma=0.5,scale=1  ln x ~ Normal(ln scale, sigma**2) (scale is the median)

Thresholds below zero (possible with the Gumbel families) belong to fibers that break at zero
load. Any frozen :mod:`scipy.stats` distribution is accepted as well (Python API only); its
thresholds are its ``ppf`` of the same uniforms.

Random streams
--------------
Every random number of a run is a pure function of ``(seed, stream, bundle index, draw
number)``: a counter-based generator, the SplitMix64 finaliser applied to
``key(seed, stream, bundle) + counter * golden_gamma``. A bundle's thresholds and its random
sharing choices therefore do not depend on how the bundles are split into chunks, on the
order in which they are simulated, or on the number of threads.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike
from scipy import special, stats

from couette_dem.common.errors import ConfigError

#: stream numbers: thresholds, sharing choices (p and the two survivors), healed thresholds
STREAM_THRESHOLDS = 0
STREAM_SHARING = 1
STREAM_HEALING = 2

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_STREAM_SALT = np.uint64(0xD1B54A32D192ED03)
_TWO_M53 = 2.0**-53
#: the largest double below 1, 1 - 2**-53
_BELOW_ONE = 1.0 - 2.0**-53

#: family -> ordered (parameter, default) pairs
FAMILIES = {
    "uniform": (("low", 0.0), ("high", 1.0)),
    "exponential": (("scale", 1.0), ("loc", 0.0)),
    "weibull": (("shape", 2.0), ("scale", 1.0)),
    "gumbel": (("loc", 1.0), ("scale", 0.5)),
    "gumbel_min": (("loc", 1.0), ("scale", 0.5)),
    "lognormal": (("sigma", 0.5), ("scale", 1.0)),
}
_POSITIVE = {"scale", "shape", "sigma"}
#: families whose :meth:`Thresholds.from_uniform` is the inverse survival function
USES_ISF = frozenset({"exponential", "weibull", "gumbel_min"})


@njit(cache=True, inline="always")
def mix64(z):
    """SplitMix64 finaliser (a bijection of uint64 with good avalanche)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def stream_key(seed, stream, index):
    """Key of the stream ``stream`` of bundle ``index`` (all uint64)."""
    return mix64(mix64(mix64(seed) ^ (stream * _STREAM_SALT)) + index * _GAMMA)


@njit(cache=True, inline="always")
def uniform_at(key, counter):
    """The ``counter``-th uniform of the stream ``key``, in the open interval (0, 1).

    ``(k + 1/2) 2**-53`` for the top 53 bits ``k`` of the mixed counter. Above ``k = 2**52``
    the half is not representable and rounds to even, so the last ``k = 2**53 - 1`` would give
    exactly 1.0 (once in 2**53 draws; a seed that does it is in ``tests/fbm/test_fbm.py``), and then
    ``int(u * n) = n`` picks a slot past the intact fibers of the RFBM kernel. That draw is
    returned as the largest double below 1 instead; every other draw is unchanged, and
    ``int(u * n) < n`` for every ``n < 2**53``.
    """
    z = mix64(key + (counter + np.uint64(1)) * _GAMMA)
    u = (float(z >> _S11) + 0.5) * _TWO_M53
    return u if u < 1.0 else _BELOW_ONE


@njit(cache=True, parallel=True)
def _uniform_rows(seed, stream, start, count, n):
    out = np.empty((count, n))
    for i in prange(count):
        key = stream_key(seed, stream, np.uint64(start + i))
        for j in range(n):
            out[i, j] = uniform_at(key, np.uint64(j))
    return out


def as_seed(seed: int | np.integer) -> np.uint64:
    """Check a seed (an integer in [0, 2**64)) and return it as ``numpy.uint64``."""
    if seed is None:
        raise ConfigError("seed", seed, "an integer in [0, 2**64)", "runs are reproducible by seed")
    try:
        value = int(seed)
    except (TypeError, ValueError):
        raise ConfigError("seed", seed, "an integer in [0, 2**64)") from None
    if value != seed or not 0 <= value < 2**64:
        raise ConfigError("seed", seed, "an integer in [0, 2**64)")
    return np.uint64(value)


def bundle_uniforms(
    seed: int | np.integer, start: int, count: int, n: int, stream: int = STREAM_THRESHOLDS
) -> np.ndarray:
    """Uniforms in (0, 1) of bundles ``start .. start+count-1``, shape ``(count, n)``.

    Row ``i`` depends only on ``(seed, stream, start + i)``.
    """
    return _uniform_rows(as_seed(seed), np.uint64(stream), np.int64(start), int(count), int(n))


@dataclass(frozen=True)
class Thresholds:
    """A distribution of fiber thresholds.

    Attributes
    ----------
    family : str
        One of :data:`FAMILIES`, or ``"scipy"`` for a frozen scipy.stats distribution.
    params : dict
        The family's parameters (all of them, defaults filled in).
    frozen : scipy.stats frozen distribution
        The same distribution, for ``pdf``/``cdf`` and the Daniels asymptotics.
    """

    family: str
    params: dict = field(default_factory=dict)
    frozen: Any = None  # a frozen scipy.stats distribution (scipy ships no type information)

    @property
    def spec(self) -> str:
        """The SPEC string that gives this distribution back (or a description for scipy)."""
        if self.family == "scipy":
            dist = self.frozen.dist
            return f"scipy:{dist.name}{tuple(self.frozen.args)}{self.frozen.kwds or ''}"
        args = ",".join(f"{k}={v:g}" for k, v in self.params.items())
        return f"{self.family}:{args}"

    def from_uniform(self, u: ArrayLike) -> np.ndarray | float:
        """Thresholds from uniforms ``u`` in (0, 1), by a monotone closed form (vectorised).

        Families whose inverse cdf needs ``log1p(-u)`` use the inverse survival function
        instead, ``isf(u) = ppf(1 - u)`` (``u`` and ``1 - u`` are equally distributed): it is
        exact and several times faster. Exponential, Weibull and Gumbel of minima use ``isf``;
        uniform, Gumbel of maxima, log-normal and scipy distributions use ``ppf``
        (see :data:`USES_ISF`).
        """
        if self.family == "scipy":
            return np.asarray(self.frozen.ppf(u), dtype=float)
        out = self._transform(np.array(u, dtype=float))
        return out[()] if out.ndim == 0 else out

    def _transform(self, v):
        """:meth:`from_uniform` of the float array ``v``, computed in place (``v`` is returned).

        The same operations in the same order as the closed forms, so the same numbers, without
        a temporary array per operation.
        """
        p = self.params
        if self.family == "uniform":  # low + (high - low) u
            v *= p["high"] - p["low"]
            v += p["low"]
        elif self.family == "exponential":  # loc - scale ln u
            np.log(v, out=v)
            v *= p["scale"]
            np.subtract(p["loc"], v, out=v)
        elif self.family == "weibull":  # scale (-ln u)^(1/shape)
            np.log(v, out=v)
            np.negative(v, out=v)
            if p["shape"] == 2.0:
                np.sqrt(v, out=v)
            else:
                np.power(v, 1.0 / p["shape"], out=v)
            v *= p["scale"]
        elif self.family in ("gumbel", "gumbel_min"):  # loc -+ scale ln(-ln u)
            np.log(v, out=v)
            np.negative(v, out=v)
            np.log(v, out=v)
            v *= p["scale"]
            if self.family == "gumbel":
                np.subtract(p["loc"], v, out=v)
            else:
                v += p["loc"]
        elif self.family == "lognormal":  # scale exp(sigma ndtri(u))
            special.ndtri(v, out=v)
            v *= p["sigma"]
            np.exp(v, out=v)
            v *= p["scale"]
        else:
            raise ValueError(f"unknown family {self.family!r}")
        return v

    def draw(self, seed: int | np.integer, start: int, count: int, n_fibers: int) -> np.ndarray:
        """Thresholds of bundles ``start .. start+count-1``, shape ``(count, n_fibers)``."""
        u = bundle_uniforms(seed, start, count, n_fibers, STREAM_THRESHOLDS)
        return np.asarray(self.frozen.ppf(u), dtype=float) if self.family == "scipy" else self._transform(u)


def _frozen(family, p):
    if family == "uniform":
        return stats.uniform(loc=p["low"], scale=p["high"] - p["low"])
    if family == "exponential":
        return stats.expon(loc=p["loc"], scale=p["scale"])
    if family == "weibull":
        return stats.weibull_min(p["shape"], scale=p["scale"])
    if family == "gumbel":
        return stats.gumbel_r(loc=p["loc"], scale=p["scale"])
    if family == "gumbel_min":
        return stats.gumbel_l(loc=p["loc"], scale=p["scale"])
    return stats.lognorm(p["sigma"], scale=p["scale"])


def parse_thresholds(spec: str) -> Thresholds:
    """Parse a SPEC string (``family`` or ``family:key=value,...``) into :class:`Thresholds`.

    Raises
    ------
    ConfigError
        Unknown family or parameter, a value that is not a finite number, a non-positive
        scale / shape / sigma, or ``high <= low``.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError("thresholds", spec, f"a SPEC 'family[:key=value,...]', family one of {sorted(FAMILIES)}")
    family, _, rest = spec.strip().partition(":")
    family = family.strip().lower().replace("-", "_")
    if family not in FAMILIES:
        close = difflib.get_close_matches(family, list(FAMILIES), n=1)
        hint = f"unknown family {family!r}" + (f"; did you mean '{close[0]}'?" if close else "")
        raise ConfigError("thresholds", spec, f"family one of {sorted(FAMILIES)}", hint)
    defaults = dict(FAMILIES[family])
    params = dict(defaults)
    for token in filter(None, (t.strip() for t in rest.split(","))):
        key, eq, text = token.partition("=")
        key = key.strip()
        if not eq:
            raise ConfigError("thresholds", spec, "parameters written key=value, separated by commas", f"in {token!r}")
        if key not in defaults:
            raise ConfigError(f"thresholds {family} parameter", key, f"one of {list(defaults)}")
        try:
            value = float(text)
        except ValueError:
            raise ConfigError(f"thresholds {family}.{key}", text.strip(), "a finite number") from None
        if not math.isfinite(value):
            raise ConfigError(f"thresholds {family}.{key}", text.strip(), "a finite number")
        if key in _POSITIVE and value <= 0:
            raise ConfigError(f"thresholds {family}.{key}", value, "a number > 0")
        params[key] = value
    if family == "uniform" and params["high"] <= params["low"]:
        raise ConfigError("thresholds uniform.high", params["high"], f"a number > low = {params['low']:g}")
    return Thresholds(family, params, _frozen(family, params))


def as_thresholds(thresholds: str | Thresholds | object) -> Thresholds:
    """Accept a SPEC string, a :class:`Thresholds` or a frozen scipy.stats distribution."""
    if isinstance(thresholds, Thresholds):
        return thresholds
    if isinstance(thresholds, str):
        return parse_thresholds(thresholds)
    if hasattr(thresholds, "ppf") and hasattr(thresholds, "dist"):
        return Thresholds("scipy", {}, thresholds)
    raise ConfigError("thresholds", thresholds, "a SPEC string or a frozen scipy.stats distribution")
