"""Does the bed move the skew? Points of one scene on beds of their own, and what that does to a knob.

Every point of a one-at-a-time study (:mod:`couette_dem.studies.sensitivity`) is measured on
one prepared bed: its first replica is a trunk on that bed and the rest branch from it. The
interval of its skewness comes from its replicas' moving-block bootstrap
(:mod:`couette_dem.studies.pooling`), which resamples time within the bed, so whatever the bed
itself does to the skewness (its grains' arrangement) is in no interval. A knob that changes the
grains changes the bed too, and so its change from the base carries two beds' offsets.

A sweep over ``prepare.seed_offset`` alone (``scripts/studies/bed_effect.toml``: the base
scene, the same trunk-and-branches per point) measures that: :func:`bed_effect` gives each bed's
skewness of |f_r| with its standard error (its 95 % interval's width over 2 x 1.96) and the
between-bed variance tau^2 of :func:`couette_dem.stats.heterogeneity.heterogeneity`, the
sensitivity study's base joining as the bed of offset 0. The bootstrap's intervals of a
skewness are themselves somewhat narrow (:mod:`couette_dem.studies.replica_scatter` measures
by how much: the inflation of their variance), so the beds' errors are widened by it first,
and tau^2 is what the beds add beyond it. :func:`rejudge` then widens each change of the
sensitivity table: each side's half-width by sqrt(inflation), and, where its point lies on
another bed than the base's, the two beds' offsets, ``2 tau^2``, in quadrature; at their
estimates and at their upper bounds; and says where the knob moves the skew then. A point on
the base's own bed (a knob of the drive, as the spring) gets no offset: it is common to both.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from scipy import stats

from couette_dem.common import files, jsonio
from couette_dem.common.errors import CouetteError
from couette_dem.stats.heterogeneity import Heterogeneity, heterogeneity
from couette_dem.studies.sensitivity import toward

#: the swept key that gives a point a prepared bed of its own
BED_KEY = "prepare.seed_offset"
#: the statistic compared across beds, a pooled row's column
STATISTIC = "skewness"


@dataclass(frozen=True)
class BedPoint:
    """One bed's measurement of the skewness of |f_r|.

    Attributes
    ----------
    point : str
        The point's name (the sensitivity study's base: ``base``).
    seed_offset : int or None
        Its ``prepare.seed_offset`` (-), None where the row does not carry it.
    skewness, low, high : float
        The skewness of |f_r| and its 95 % interval (-).
    standard_error : float
        (high - low) / (2 x 1.96) (-).
    replicas, n_slips : int or None
        The point's replicas and slips.
    """

    point: str
    seed_offset: int | None
    skewness: float
    low: float
    high: float
    standard_error: float
    replicas: int | None
    n_slips: int | None


@dataclass(frozen=True)
class BedEffect:
    """The beds' skewness of |f_r| and their scatter beyond their intervals.

    Attributes
    ----------
    beds : list of BedPoint
        Each bed measured, the base first where given.
    heterogeneity : Heterogeneity
        Over the beds' skewness (tau^2 in skewness^2, its interval at 95 %).
    left_out : list of str
        Points without a skewness interval (not compared).
    inflation : float
        The factor the points' bootstrap variances were multiplied by before they were compared
        (:mod:`couette_dem.studies.replica_scatter`'s inflation; 1: as published).
    """

    beds: list[BedPoint]
    heterogeneity: Heterogeneity
    left_out: list[str]
    inflation: float = 1.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready, with tau and its upper bound."""
        h = self.heterogeneity
        return {
            "beds": [asdict(b) for b in self.beds],
            "heterogeneity": asdict(h) | {"tau": h.tau, "tau_high": h.tau_high},
            "left_out": self.left_out,
            "inflation": self.inflation,
        }


def _z(level: float = 0.95) -> float:
    return float(stats.norm.ppf(0.5 + level / 2.0))


def _bed_point(row: dict) -> BedPoint | None:
    values = [row.get(k) for k in (STATISTIC, f"{STATISTIC}_low", f"{STATISTIC}_high")]
    numbers = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    if len(numbers) < 3:
        return None
    y, low, high = numbers
    if high <= low:
        return None
    offset = row.get(BED_KEY)
    return BedPoint(
        point=str(row.get("point")),
        seed_offset=int(offset) if isinstance(offset, int | float) else None,
        skewness=y,
        low=low,
        high=high,
        standard_error=(high - low) / (2.0 * _z()),
        replicas=row.get("replicas"),
        n_slips=row.get("n_slips"),
    )


def bed_effect(rows: list[dict], base: dict | None = None, *, inflation: float = 1.0) -> BedEffect:
    """The beds' skewness and its between-bed variance.

    Parameters
    ----------
    rows : list of dict
        Pooled rows (``sweep.json``'s points) of one scene on beds of their own: each with
        ``point``, ``skewness`` and its ``_low``/``_high``, and ``prepare.seed_offset``.
    base : dict, optional
        The same scene's row on its own bed (the sensitivity study's base; offset 0), as a
        pooled row or a sensitivity row's ``statistics`` with ``point``.
    inflation : float
        Each bed's variance is its bootstrap's times this (>= 1: the replicas scatter by more than
        their bootstrap says, :func:`couette_dem.studies.replica_scatter.calibration`), so that
        tau^2 is what the beds add beyond it.

    Returns
    -------
    BedEffect
    """
    every = ([{"point": "base", BED_KEY: 0} | base] if base is not None else []) + list(rows)
    beds, left_out = [], []
    for row in every:
        bed = _bed_point(row)
        if bed is None:
            left_out.append(str(row.get("point")))
        else:
            beds.append(bed)
    if len(beds) < 2:
        raise CouetteError(f"the bed effect needs two or more beds with a skewness interval (have {len(beds)})")
    if not (math.isfinite(inflation) and inflation > 0):
        raise CouetteError(f"the bed effect's inflation must be a number > 0, not {inflation}")
    scale = math.sqrt(inflation)
    h = heterogeneity([b.skewness for b in beds], [b.standard_error * scale for b in beds])
    return BedEffect(beds=beds, heterogeneity=h, left_out=left_out, inflation=inflation)


def _widened(change: dict, scale: float, extra_variance: float, z: float) -> tuple[float | None, float | None]:
    """The change's interval, each side's half-width times ``scale`` and ``z^2 extra_variance``
    added to its square."""
    d, low, high = change.get("difference"), change.get("low"), change.get("high")
    if d is None or low is None or high is None:
        return None, None
    add = z * z * extra_variance
    return d - math.sqrt((scale * (d - low)) ** 2 + add), d + math.sqrt((scale * (high - d)) ** 2 + add)


def _beds_of(rows: list[dict]) -> dict[str, str | None]:
    return {r["point"]: (r.get("statistics") or {}).get("beds") for r in rows}


def rejudge(sensitivity: dict, effect: BedEffect, *, inflation_high: float | None = None) -> list[dict]:
    """Each change of a sensitivity table (``sensitivity.json``) with the bootstrap's shortfall and
    the beds' offsets added.

    Parameters
    ----------
    sensitivity : dict
        :meth:`couette_dem.studies.sensitivity.Sensitivity.as_dict` (its rows' statistics with
        ``beds``, the prepared-bed keys of the point's replicas, where the rows carry them).
    effect : BedEffect
        From :func:`bed_effect` (its ``inflation`` the shortfall's estimate).
    inflation_high : float, optional
        The shortfall's upper bound (default: ``effect.inflation``).

    Returns
    -------
    list of dict
        Per change, in the table's order: ``knob``, ``point``, ``label`` (its knob's values, as
        "0.02, 5"; the point's name where the rows carry none), ``difference``, ``low``, ``high``
        and ``toward`` as measured; ``same_bed`` (True: on the base's bed; False: another bed;
        None: unknown, taken as another); ``low_tau``/``high_tau``/``toward_tau``, each side's
        half-width times sqrt(inflation) and, on another bed, 2 tau^2 added in quadrature, at
        their estimates; ``low_tau_high``/``high_tau_high``/``toward_tau_high``, the same at
        ``inflation_high`` and tau^2's upper bound (skewness, -).
    """
    beds = _beds_of(sensitivity["rows"])
    values = {r["point"]: r.get("values") or {} for r in sensitivity["rows"]}
    base_bed = beds.get("base")
    h, z = effect.heterogeneity, _z()
    out = []
    high_inflation = effect.inflation if inflation_high is None else inflation_high
    for knob in sensitivity["knobs"]:
        for change in knob["changes"]:
            point = change["end"]
            same = None if base_bed is None or beds.get(point) is None else beds[point] == base_bed
            entry = {k: change.get(k) for k in ("difference", "low", "high", "toward")}
            label = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values.get(point, {}).values())
            entry.update(knob=knob["knob"], point=point, label=label or point, same_bed=same)
            for suffix, inflation, tau2 in (
                ("tau", effect.inflation, h.tau2),
                ("tau_high", high_inflation, h.tau2_high),
            ):
                extra = 0.0 if same else 2.0 * tau2
                low, high = _widened(change, math.sqrt(inflation), extra, z)
                entry.update({f"low_{suffix}": low, f"high_{suffix}": high, f"toward_{suffix}": toward(low, high)})
            out.append(entry)
    return out


def publish(folder: str | Path, sensitivity_folder: str | Path, scatter_file: str | Path | None = None) -> list[str]:
    """Write ``bed_effect.json`` and ``bed_effect.png`` into a published bed study's folder.

    Parameters
    ----------
    folder : str or Path
        The bed study's folder (its ``sweep.json``).
    sensitivity_folder : str or Path
        The sensitivity study's folder (its ``sensitivity.json``: its base joins the beds, and its
        changes are judged again).
    scatter_file : str or Path, optional
        :func:`couette_dem.studies.replica_scatter.calibration`'s JSON: its inflation, estimate
        and upper bound, widens the intervals first (absent: 1).

    Returns
    -------
    list of str
        The names written.
    """
    from couette_dem.presentation.bed_effect import plot_beds

    folder = Path(folder)
    sensitivity = jsonio.read_json(Path(sensitivity_folder) / files.SENSITIVITY_JSON)
    scatter = jsonio.read_json(scatter_file) if scatter_file and Path(scatter_file).is_file() else {}
    inflation = scatter.get("inflation") or 1.0
    base = next(r for r in sensitivity["rows"] if r["point"] == "base")
    rows = jsonio.read_json(folder / files.SWEEP_JSON)["points"]
    effect = bed_effect(rows, base={**base["statistics"], "point": "base"}, inflation=inflation)
    rejudged = rejudge(sensitivity, effect, inflation_high=scatter.get("inflation_high") or inflation)
    jsonio.write_json(folder / files.BED_EFFECT_JSON, {**effect.as_dict(), "rejudged": rejudged, "scatter": scatter})
    plot_beds(effect.as_dict(), folder / files.BED_EFFECT_PLOT)
    return [files.BED_EFFECT_JSON, files.BED_EFFECT_PLOT]
