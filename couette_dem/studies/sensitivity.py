"""The sensitivity table of a one-at-a-time study: which knob moves the skew of |f_r|, and how far.

From a sweep folder of ``mode = "one_at_a_time"`` (:mod:`couette_dem.studies.knobs`), its
``sweep_spec.json`` (the knobs and their keys) and ``sweep.json`` (one pooled row per point),
:func:`read_sensitivity` gives

* one :class:`KnobPoint` per point, the base first and then each knob's values in the sweep
  file's order: the skewness with its interval, the shape verdict, the sign of the skew and its
  p-value, the spread ratio std(f_s) / std(arrest) that sets the sign, the creep angle, mu_eff,
  the slips, the core-hours spent and, for an undecided point, still needed
  (:func:`couette_dem.studies.pooling.decision_cost`), its status and stop reason;
* one :class:`KnobEffect` per knob: each value's change of the skewness from the base, and the
  change between the knob's extreme values, per unit of the knob where the knob is a number,
  and per decade of it where its values are positive (the slope a knob over decades, as the
  grains' stiffness or the spring, reads by: :attr:`KnobEffect.log_scale`).

A change's interval joins the two points' 95 % intervals in quadrature, each side from the
side of each interval it moves toward (points measured apart: their errors are independent).
Points that share prepared beds (a knob of the drive only, as the spring) are positively
correlated, so for them the interval is wider than the truth: a change it calls resolved is.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from couette_dem.common import files, jsonio
from couette_dem.common.errors import ConfigError
from couette_dem.studies import knobs as knob_mode
from couette_dem.studies.pooling import decision_cost
from couette_dem.studies.sensitivity_answer import answer

#: a knob whose values are positive and span at least this ratio is drawn on a logarithmic axis,
#: and its slope reads per decade
LOG_SPAN = 5.0
#: the statistics of a point that the table carries from its pooled row, as they are named there
CARRIED = (
    *("skewness", "skewness_low", "skewness_high", "preferred", "skew_sign", "skew_sign_p"),
    *("spread_ratio", "spread_ratio_low", "spread_ratio_high", "creep_angle_mean"),
    *("mu_eff", "mu_eff_low", "mu_eff_high", "n_slips", "replicas", "status", "stop_reason", "beds"),
)


@dataclass(frozen=True)
class KnobPoint:
    """One point of the sensitivity table.

    Attributes
    ----------
    knob : str
        The knob this point moves (:data:`couette_dem.studies.knobs.BASE_POINT` for the base).
    point : str
        The point's name in the sweep folder.
    values : dict
        The knob's dotted keys -> their values at this point (each in its scene unit); for the
        base, every knob's keys.
    x : float or None
        The knob's plotted value, :attr:`KnobEffect.x_key`'s (its unit :attr:`KnobEffect.x_unit`);
        None for a knob that is no number (the base row: None).
    statistics : dict
        From the pooled row (:data:`CARRIED`; None where undefined): ``skewness`` of |f_r| with
        ``_low``/``_high`` (-), ``preferred`` (the verdict), ``skew_sign`` with ``skew_sign_p``
        (-), ``spread_ratio`` with its interval (-), ``creep_angle_mean`` (rad), ``mu_eff`` with
        its interval (-), ``n_slips``, ``replicas``, ``status``, ``stop_reason``, ``beds`` (the
        prepared-bed keys of its replicas, space-separated; None for rows pooled before they were
        kept); and
        :func:`~couette_dem.studies.pooling.decision_cost`'s ``core_hours`` (measuring and the
        beds the point used, core-h), ``decided`` and ``core_hours_needed`` (core-h, None when
        decided or unknown); ``core_s_per_s``, the measuring core-seconds per second analysed
        (core-s/s; spin-up included, beds not; runs recorded before CPU time was kept count wall
        time x ranks, which other work on the machine inflates); ``atom_steps_per_s``, the
        scene's atoms over its time step (atom-steps per simulated second, 1/s), and
        ``work_ratio``, that over the base's (-): what a simulated second costs at this value
        against the base, an atom-step costing about the same at every value (None for rows
        pooled before it was kept).
    """

    knob: str
    point: str
    values: dict[str, Any]
    x: float | None
    statistics: dict[str, Any]


def toward(low: float | None, high: float | None) -> str:
    """Where a change with the interval [low, high] moves the skew: "positive" or "negative" (the
    interval excludes 0), "not resolved" (it holds 0) or "no interval" (a bound is None)."""
    if low is None or high is None:
        return "no interval"
    return "positive" if low > 0 else "negative" if high < 0 else "not resolved"


@dataclass(frozen=True)
class Change:
    """The change of the skewness of |f_r| from one point to another, with its 95 % interval.

    Attributes
    ----------
    start, end : str
        The points compared (from ``start`` to ``end``).
    difference, low, high : float or None
        skewness(end) - skewness(start) and its interval (-); None where a skewness, or for
        the bounds an interval, is missing.
    per_unit, per_unit_low, per_unit_high : float or None
        The difference divided by the knob's change, x(end) - x(start), with its interval
        (1 / the knob's unit); None for a knob that is no number.
    per_decade, per_decade_low, per_decade_high : float or None
        The difference divided by the knob's change in decades, log10(x(end) / x(start)), with
        its interval (1 / decade); None for a knob that is no number or not positive.
    """

    start: str
    end: str
    difference: float | None
    low: float | None
    high: float | None
    per_unit: float | None = None
    per_unit_low: float | None = None
    per_unit_high: float | None = None
    per_decade: float | None = None
    per_decade_low: float | None = None
    per_decade_high: float | None = None

    @property
    def toward(self) -> str:
        """Where the knob moves the skew: "positive" or "negative" (the interval excludes 0),
        "not resolved" (it holds 0) or "no interval" (:func:`toward`)."""
        return toward(self.low, self.high)


@dataclass(frozen=True)
class KnobEffect:
    """What one knob does to the skewness of |f_r|.

    Attributes
    ----------
    knob : str
        Its name (its table's under ``[sweep]``, or its one dotted key).
    keys : list of str
        Its dotted keys, moved together.
    x_key : str or None
        The key its points are plotted against and its slope is per unit of: the first key
        that is a number at the base and at every value; None when none is.
    x_unit : str
        ``x_key``'s unit (``sweep.json``'s units), "-" when it has none.
    points : list of str
        Its points, the base first, then its values in the sweep file's order.
    x : list of float or None
        ``x_key``'s value at each of ``points`` (its unit ``x_unit``); None for a knob that is no number.
    changes : list of Change
        Each value's change from the base, in that order.
    overall : Change or None
        From the smallest to the largest x measured (for a knob that is no number: from the
        base to its last value measured); None with fewer than two points measured.
    log_scale : bool
        Its x values are all positive and span a factor of :data:`LOG_SPAN` or more: it is
        drawn on a logarithmic axis, and its slope reads per decade.
    """

    knob: str
    keys: list[str]
    x_key: str | None
    x_unit: str
    points: list[str]
    x: list[float | None]
    changes: list[Change] = field(default_factory=list)
    overall: Change | None = None
    log_scale: bool = False


@dataclass(frozen=True)
class Sensitivity:
    """The sensitivity table of a one-at-a-time study: ``rows`` (:class:`KnobPoint`, the base
    first) and ``knobs`` (:class:`KnobEffect`, in the sweep file's order)."""

    rows: list[KnobPoint]
    knobs: list[KnobEffect]

    def as_dict(self) -> dict:
        """JSON-ready tables (what ``sensitivity.json`` holds): each change with its ``toward``,
        and the :func:`~couette_dem.studies.sensitivity_answer.answer`."""
        knobs = []
        for k in self.knobs:
            entry = asdict(k)
            entry["changes"] = [asdict(c) | {"toward": c.toward} for c in k.changes]
            entry["overall"] = None if k.overall is None else asdict(k.overall) | {"toward": k.overall.toward}
            knobs.append(entry)
        rows = [asdict(r) for r in self.rows]
        return {"rows": rows, "knobs": knobs, "answer": asdict(answer(rows, knobs))}


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _knob_of(row: dict, base: dict, knobs: dict[str, list[str]]) -> str:
    """The knob a row moves from the base row: the one knob whose keys differ (none: the base)."""
    moved = [name for name, keys in knobs.items() if any(not knob_mode.same(row.get(k), base.get(k)) for k in keys)]
    if len(moved) > 1:
        raise ConfigError(f"{files.SWEEP_JSON}: point {row.get('point')!r}", moved, "a point that moves one knob")
    return moved[0] if moved else knob_mode.BASE_POINT


def change(start: dict, end: dict, dx: float | None = None, decades: float | None = None) -> Change:
    """The change of ``skewness`` from the row ``start`` to the row ``end`` (each with
    ``skewness``, ``skewness_low``, ``skewness_high``, -, and ``point``), its interval by
    quadrature of the sides it moves toward, and divided by ``dx`` (the knob's change, its
    unit) and by ``decades`` (its change in decades) where given and non-zero."""
    s0, s1 = start.get("skewness"), end.get("skewness")
    names = (str(start.get("point")), str(end.get("point")))
    if s0 is None or s1 is None:
        return Change(*names, None, None, None)
    s0, s1 = float(s0), float(s1)
    d = s1 - s0
    bounds = [start.get("skewness_low"), start.get("skewness_high"), end.get("skewness_low"), end.get("skewness_high")]
    low = high = None
    if not any(b is None for b in bounds):
        lo0, hi0, lo1, hi1 = (float(b) for b in bounds if b is not None)
        low = d - math.hypot(s1 - lo1, hi0 - s0)
        high = d + math.hypot(hi1 - s1, s0 - lo0)
    return Change(*names, d, low, high, *_per(d, low, high, dx), *_per(d, low, high, decades))


def _per(d: float, low: float | None, high: float | None, by: float | None) -> tuple:
    """The change ``d`` and its interval divided by ``by``: (slope, low, high), the bounds None
    without an interval, all None where ``by`` is None or zero."""
    if by is None or by == 0:
        return None, None, None
    if low is None or high is None:
        return d / by, None, None
    a, b = sorted((low / by, high / by))  # a knob moved down turns the interval around
    return d / by, a, b


def _effect(name: str, keys: list[str], base: dict, rows: list[dict], units: dict[str, str]) -> KnobEffect:
    """A knob's :class:`KnobEffect` from the base row and its own rows (sweep order)."""
    every = [base, *rows]
    x_key = next((k for k in keys if all(_number(r.get(k)) for r in every)), None)

    def x(r: dict) -> float | None:
        return None if x_key is None else float(r[x_key])

    unit = units.get(x_key or "", "-") or "-"
    xs = [x(r) for r in every]
    positive = [v for v in xs if v is not None and v > 0]
    log_scale = len(positive) == len(xs) > 1 and max(positive) >= LOG_SPAN * min(positive)
    effect = KnobEffect(name, keys, x_key, unit, [str(r["point"]) for r in every], xs, log_scale=log_scale)

    def dx(a: dict, b: dict) -> float | None:
        xa, xb = x(a), x(b)
        return None if xa is None or xb is None else xb - xa

    def decades(a: dict, b: dict) -> float | None:
        xa, xb = x(a), x(b)
        return None if xa is None or xb is None or xa <= 0 or xb <= 0 else math.log10(xb / xa)

    effect.changes.extend(change(base, r, dx(base, r), decades(base, r)) for r in rows)
    measured = [r for r in every if r.get("skewness") is not None]
    if len(measured) < 2:
        return effect
    if x_key is None:
        ends = (measured[0], measured[-1])  # the base first where it was measured
    else:
        ends = (min(measured, key=lambda r: float(r[x_key])), max(measured, key=lambda r: float(r[x_key])))
    return replace(effect, overall=change(ends[0], ends[1], dx(*ends), decades(*ends)))


def sensitivity(spec: dict, sweep: dict) -> Sensitivity:
    """The sensitivity table of a one-at-a-time sweep.

    Parameters
    ----------
    spec : dict
        ``sweep_spec.json``'s tables (:meth:`couette_dem.studies.spec.SweepSpec.as_dict`):
        ``mode`` and ``knobs`` (knob name -> its dotted keys).
    sweep : dict
        ``sweep.json``'s tables: ``points`` (one pooled row per point, each with every knob key;
        the base's row named :data:`couette_dem.studies.knobs.BASE_POINT`) and ``units``.

    Returns
    -------
    Sensitivity

    Raises
    ------
    ConfigError
        A sweep of another mode, without knobs or a base row, or a row that moves two knobs.
    """
    if spec.get("mode") != knob_mode.MODE or not spec.get("knobs"):
        raise ConfigError(f"{files.SWEEP_SPEC}: mode", spec.get("mode"), f"{knob_mode.MODE!r}, with its knobs")
    knobs: dict[str, list[str]] = spec["knobs"]
    points = sweep.get("points") or []
    base = next((r for r in points if r.get("point") == knob_mode.BASE_POINT), None)
    if base is None:
        names = [r.get("point") for r in points]
        raise ConfigError(f"{files.SWEEP_JSON}: points", names, f"a row of the point {knob_mode.BASE_POINT!r}")
    own: dict[str, list[dict]] = {name: [] for name in knobs}
    for r in points:
        if r is not base:
            own[_knob_of(r, base, knobs)].append(r)
    units = sweep.get("units") or {}
    effects = [_effect(knob_mode.knob_name(n, keys), keys, base, own[n], units) for n, keys in knobs.items()]
    work = base.get("atom_steps_per_simulated_s")
    rows = [_row(knob_mode.BASE_POINT, base, [k for keys in knobs.values() for k in keys], None, work)]
    for name, effect in zip(knobs, effects):
        rows += [_row(effect.knob, r, effect.keys, effect.x_key, work) for r in own[name]]
    return Sensitivity(rows, effects)


def _per_s(r: dict, key: str) -> float | None:
    """A pooled row's ``key`` per second analysed; None where either is missing."""
    value, analysed = r.get(key), r.get("analysed_s")
    return float(value) / float(analysed) if value and analysed else None


def _row(knob: str, r: dict, keys: list[str], x_key: str | None, base_work: float | None) -> KnobPoint:
    work = r.get("atom_steps_per_simulated_s")
    ratio = work / base_work if work is not None and base_work else None
    costs = {"core_s_per_s": _per_s(r, "core_seconds"), "atom_steps_per_s": work, "work_ratio": ratio}
    stats = {k: r.get(k) for k in CARRIED} | decision_cost(r) | costs
    x = None if x_key is None else float(r[x_key])
    return KnobPoint(knob, str(r["point"]), {k: r.get(k) for k in keys}, x, stats)


def read_sensitivity(folder: str | Path) -> Sensitivity:
    """The :func:`sensitivity` table of the sweep folder ``folder`` (its ``sweep_spec.json``
    and ``sweep.json``); a pure reader."""
    folder = Path(folder)
    for name in (files.SWEEP_SPEC, files.SWEEP_JSON):
        if not (folder / name).is_file():
            raise ConfigError("sweep folder", str(folder), f"a folder holding {name} (from couette-dem sweep)")
    return sensitivity(jsonio.read_json(folder / files.SWEEP_SPEC), jsonio.read_json(folder / files.SWEEP_JSON))


def write_sensitivity(folder: str | Path) -> list[str]:
    """Write ``sensitivity.json`` (:meth:`Sensitivity.as_dict` of :func:`read_sensitivity`)
    and ``sensitivity.png`` (:func:`couette_dem.presentation.sensitivity.plot_sensitivity`)
    into the one-at-a-time sweep folder ``folder``; returns the names written."""
    from couette_dem.presentation.sensitivity import plot_sensitivity

    folder = Path(folder)
    data = jsonio.jsonable(read_sensitivity(folder).as_dict())
    jsonio.write_json(folder / files.SENSITIVITY_JSON, data)
    plot_sensitivity(data, folder / files.SENSITIVITY_PLOT)
    return [files.SENSITIVITY_JSON, files.SENSITIVITY_PLOT]
