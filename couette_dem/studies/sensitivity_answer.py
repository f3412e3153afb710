"""The answer of a sensitivity table as it stands (:func:`answer`): which knobs move the skew of
|f_r| toward the paper's sign (positive) and which away, the bounds of each knob's effect, and
what the study spent and still needs. A pure function of the table in its JSON form
(``rows`` and ``knobs`` of :meth:`couette_dem.studies.sensitivity.Sensitivity.as_dict`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from scipy import stats as sps


@dataclass(frozen=True)
class KnobBound:
    """What one knob did to the skewness of |f_r| as far as it was measured: where it moves the
    skew, the bounds of its changes, and its cost.

    Attributes
    ----------
    knob : str
        Its name (:attr:`couette_dem.studies.sensitivity.KnobEffect.knob`).
    toward : str
        "positive" or "negative" where one of its changes (a value's from the base, or between
        its extreme values) excludes 0 on that side, "both" where changes do on both sides,
        "not resolved" where every change's interval holds 0, "no interval" without one.
    low, high : float or None
        The lowest lower bound and the highest upper bound over its values' changes from the
        base (-): at every value measured, the skewness moved by no less than ``low`` and no
        more than ``high`` (each bound one side of a 95 % interval); None without an interval.
    core_hours : float
        Core-hours its own points spent (measuring and beds), core-h.
    undecided : int
        Its points whose shape and sign of the skew are both undecided.
    core_hours_needed : float or None
        The sum of those points' ``core_hours_needed`` (core-h): the decision-cost estimate of
        what deciding them still takes; None where none of them has an estimate.
    work_ratio_low, work_ratio_high : float or None
        The least and the greatest of its points' atom-steps per simulated second over the
        base's (``work_ratio``, -): below 1, a study at that value is cheaper; None without one.
    """

    knob: str
    toward: str
    low: float | None
    high: float | None
    core_hours: float
    undecided: int
    core_hours_needed: float | None
    work_ratio_low: float | None = None
    work_ratio_high: float | None = None


@dataclass(frozen=True)
class Answer:
    """The study's answer as it stands: which knobs move the skew toward the paper's sign
    (positive) and which away, each knob's bounds, the points whose skew is decided positive,
    and what the study spent and still needs.

    Attributes
    ----------
    toward_positive, toward_negative : list of str
        Knobs with a change resolved upward / downward (:attr:`KnobBound.toward`; "both" counts in both).
    bounds : list of KnobBound
        One per knob, in the sweep file's order.
    positive_points : list of str
        Points whose skewness is decided positive (the paper's sign).
    points, decided : int
        Points in the table, and those decided (a shape verdict or the sign of the skew).
    core_hours : float
        Core-hours spent by every point, the base's included, core-h.
    core_hours_needed : float or None
        The decision-cost estimates of the undecided points summed, core-h; None without any.
    unestimated : int
        Undecided points with no estimate (not measured enough to give one).
    spread_link : SpreadLink or None
        How the skewness follows the spread ratio over the points; None below 3 points with both.
    """

    toward_positive: list[str]
    toward_negative: list[str]
    bounds: list[KnobBound]
    positive_points: list[str]
    points: int
    decided: int
    core_hours: float
    core_hours_needed: float | None
    unestimated: int
    spread_link: SpreadLink | None = None


@dataclass(frozen=True)
class SpreadLink:
    """The rank correlation, over the points, of the skewness of |f_r| with the spread ratio
    std(f_s) / std(arrest torque): in a sawtooth, static torques that vary more than the
    arrests give a right skew, arrests that vary more a left one.

    Attributes
    ----------
    points : int
        Points with both figures.
    spearman : float
        Spearman's rank correlation (-).
    p_value : float
        Its two-sided p-value against no correlation (-), the points taken as independent.
    """

    points: int
    spearman: float
    p_value: float


def spread_link(stats: list[dict]) -> SpreadLink | None:
    """:class:`SpreadLink` of the points' ``statistics`` (``spread_ratio`` and ``skewness``, -);
    None below 3 points with both, or where either is constant."""
    pairs = [
        (float(s["spread_ratio"]), float(s["skewness"]))
        for s in stats
        if s.get("spread_ratio") is not None and s.get("skewness") is not None
    ]
    if len(pairs) < 3 or len({x for x, _ in pairs}) < 2 or len({y for _, y in pairs}) < 2:
        return None
    rho, p = sps.spearmanr([x for x, _ in pairs], [y for _, y in pairs])
    if not (math.isfinite(rho) and math.isfinite(p)):
        return None
    return SpreadLink(len(pairs), float(rho), float(p))


def _needed(stats: list[dict]) -> tuple[int, int, float | None]:
    """How many of the points (their ``statistics``) are undecided, how many of those have an
    estimate of the core-hours still needed, and the sum of those estimates (None without any)."""
    open_ = [s for s in stats if not s.get("decided")]
    known = [float(s["core_hours_needed"]) for s in open_ if s.get("core_hours_needed") is not None]
    return len(open_), len(known), (sum(known) if known else None)


def _bound(effect: dict[str, Any], stats: list[dict]) -> KnobBound:
    """A knob's :class:`KnobBound` from its entry (``changes`` and ``overall``, each with
    ``low``, ``high`` and ``toward``) and its own points' ``statistics``."""
    changes = [c for c in (*effect["changes"], effect.get("overall")) if c is not None and c.get("low") is not None]
    sides = {c["toward"] for c in changes} & {"positive", "negative"}
    toward = "both" if len(sides) == 2 else sides.pop() if sides else "not resolved" if changes else "no interval"
    own = [c for c in effect["changes"] if c.get("low") is not None and c.get("high") is not None]
    low = min((float(c["low"]) for c in own), default=None)
    high = max((float(c["high"]) for c in own), default=None)
    undecided, _, needed = _needed(stats)
    spent = sum(float(s.get("core_hours") or 0.0) for s in stats)
    ratios = [float(s["work_ratio"]) for s in stats if s.get("work_ratio") is not None]
    cheap, dear = (min(ratios), max(ratios)) if ratios else (None, None)
    return KnobBound(effect["knob"], toward, low, high, spent, undecided, needed, cheap, dear)


def answer(rows: list[dict[str, Any]], knobs: list[dict[str, Any]]) -> Answer:
    """The :class:`Answer` of a sensitivity table as it stands, from its ``rows`` (each with
    ``point`` and ``statistics``: ``decided``, ``skew_sign``, ``core_hours``,
    ``core_hours_needed``, ``spread_ratio``, ``skewness``) and ``knobs`` (each with ``knob``,
    ``points``, the base first, and its ``changes`` and ``overall`` with their ``toward``)."""
    stats = {str(r["point"]): r["statistics"] for r in rows}
    bounds = [_bound(k, [stats[p] for p in k["points"][1:] if p in stats]) for k in knobs]
    undecided, estimated, needed = _needed(list(stats.values()))
    return Answer(
        toward_positive=[b.knob for b in bounds if b.toward in ("positive", "both")],
        toward_negative=[b.knob for b in bounds if b.toward in ("negative", "both")],
        bounds=bounds,
        positive_points=[str(r["point"]) for r in rows if r["statistics"].get("skew_sign") == "positive"],
        points=len(rows),
        decided=sum(1 for s in stats.values() if s.get("decided")),
        core_hours=sum(float(s.get("core_hours") or 0.0) for s in stats.values()),
        core_hours_needed=needed,
        unestimated=undecided - estimated,
        spread_link=spread_link(list(stats.values())),
    )
