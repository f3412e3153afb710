"""A sweep's table: one row per point, a column per swept dotted key, then the pooled statistics.

``sweep.json`` holds the rows, their units, the axes and the mode; ``sweep.csv`` the same rows
(:func:`columns`). Both are rewritten atomically whenever a replica ends, so a reader (or a
resumed sweep) never sees half a table.
"""

from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Any

from couette_dem.common import jsonio
from couette_dem.common.files import SWEEP_CSV, SWEEP_JSON
from couette_dem.scene import config
from couette_dem.studies import pooling
from couette_dem.studies.points import PointState
from couette_dem.studies.spec import SweepSpec

#: columns after the statistics
TRAILING_UNITS = {"failed_replicas": "-"}


def _field_unit(section: str, name: str) -> str:
    for sec, key, _default, unit, _doc, _source in config.field_docs():
        if (sec, key) == (section, name):
            return str(unit or "-")
    return "-"


def columns(spec: SweepSpec) -> dict[str, str]:
    """Columns of sweep.csv (and keys of each row of sweep.json), with units: ``point``, the
    swept dotted keys, :data:`couette_dem.studies.pooling.STATISTICS_UNITS`, then ``failed_replicas``."""
    units = {"point": "-"}
    for key in spec.swept_keys:
        units[key] = _field_unit(*key.split("."))
    units.update(pooling.STATISTICS_UNITS)
    units.update(TRAILING_UNITS)
    return units


def _status(state: PointState, stats: dict) -> str:
    if state.stop_reason is None:
        return "running" if state.running or state.finished else "pending"
    return "done" if state.finished and "error" not in stats else "failed"


def row(state: PointState, spec: SweepSpec) -> dict:
    """The row of a point: its swept values, its statistics (None where undefined), ``status``
    ("pending", "running", "done" or "failed"), ``error``, ``stop_reason`` and ``failed_replicas``."""
    values = next(p.values for p in spec.points if p.name == state.name)
    out: dict[str, Any] = {"point": state.name, **{k: values[k] for k in spec.swept_keys}}
    stats = state.row or {}
    out.update(dict.fromkeys(pooling.STATISTICS_UNITS))
    out.update({k: v for k, v in stats.items() if k not in ("error", "undecorrelated")})
    errors = [f"seed {s}: {e}" for s, e in sorted(state.failed.items())]
    if "error" in stats:
        errors.insert(0, stats["error"])
    out.update(status=_status(state, stats), error="; ".join(errors) or None, stop_reason=state.stop_reason)
    out["failed_replicas"] = len(state.failed)
    return out


def write_table(rows: list[dict], out: str | Path, spec: SweepSpec) -> None:
    """Write sweep.json (rows and units, under :mod:`couette_dem.common.jsonio`'s policy) and
    sweep.csv, each atomically."""
    out = Path(out)
    units = columns(spec)
    jsonio.write_json(out / SWEEP_JSON, {"units": units, "axes": spec.axes, "mode": spec.mode, "points": rows})
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".sweep.", suffix=".csv")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(units), extrasaction="ignore")
            writer.writeheader()
            writer.writerows(jsonio.jsonable(rows))
        os.replace(tmp, out / SWEEP_CSV)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


#: the columns of the sweep's printed table
TABLE_KEYS = (
    "point",
    "replicas",
    "mean_torque",
    "std_torque",
    "skewness",
    "skew_sign",
    "lognormal_f0",
    "ceiling_f_max",
    "preferred",
    "n_slips",
)
#: printed width of each column (the verdict's name is the longest cell)
_WIDTH = {"preferred": 19}


def format_table(rows: list[dict], out: str | Path) -> str:
    """The sweep as ``couette-dem sweep`` prints it: one line per point (:data:`TABLE_KEYS`,
    its status and stop reason; figures by :func:`couette_dem.presentation.text.fmt`), the errors,
    and where the whole table is, with its units."""
    from couette_dem.presentation.text import fmt

    widths = [max(_WIDTH.get(k, 14), len(k)) for k in TABLE_KEYS]
    lines = ["  ".join(f"{k:>{w}}" for k, w in zip(TABLE_KEYS, widths)) + "  status"]
    for r in rows:
        cells = [r.get(k) for k in TABLE_KEYS]
        text = "  ".join(f"{c if isinstance(c, str) else fmt(c):>{w}}" for c, w in zip(cells, widths))
        lines.append(f"{text}  {r.get('status')}: {r.get('stop_reason') or '-'}")
    for r in rows:
        if r.get("error"):
            lines.append(f"{r['point']}: {r['error']}")
    units = ", ".join(f"{k} {u}" for k, u in pooling.STATISTICS_UNITS.items() if u != "-")
    lines.append(f"table: {Path(out) / SWEEP_CSV} (units: {units})")
    return "\n".join(lines)
