"""The HDF5 trace schema: one file ``trace.h5`` per run (and the contacts' HDF5 and the slip
records' CSV, :func:`write_slips_csv`).

Layout: one dataset ``/trace/NAME`` per column of the trace, 1-D float64 of equal length,
sampled at the scene's ``run.sample_rate``, its unit in its ``unit`` attribute; the columns,
their units and meanings are declared once, by the trace's reader
(:data:`couette_dem.engine.trace.COLUMNS`, the names and units of :data:`TRACE_DATASETS`)::

    attributes of /trace:
    moment_of_inertia  kg m2   plate moment of inertia about the cell axis
    spring_constant    N m/rad torsion spring constant kappa
    drive_omega        rad/s   motor angular velocity omega0
    sample_rate        Hz      sampling rate of the datasets
    plate_mass, inner_radius, outer_radius (kg, m, m), scene_sha256: written by runs

With eq. 1 of Dalton et al., the reaction torque is f_r = I theta'' + kappa (theta - omega0 t)
= I theta'' - spring_torque; it equals ``contact_torque`` (both <= 0 while the drive is positive).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from couette_dem.common.errors import ReadError
from couette_dem.common.files import TRACE
from couette_dem.engine import trace as trace_columns

if TYPE_CHECKING:  # annotations only: contacts and slips are imported when they are written or read
    from couette_dem.analysis.contacts.pairs import PairContacts, WallContacts
    from couette_dem.analysis.torque.slip_records import SlipRecords

TRACE_GROUP = "trace"

#: dataset name -> unit, in the order they are written: the columns the engine's trace reader
#: declares (:data:`couette_dem.engine.trace.COLUMNS`)
TRACE_DATASETS = dict(trace_columns.UNITS)

#: attribute name -> unit
TRACE_ATTRS = {
    "moment_of_inertia": "kg m2",
    "spring_constant": "N m/rad",
    "drive_omega": "rad/s",
    "sample_rate": "Hz",
}


@dataclass
class Trace:
    """A torque trace in memory.

    Attributes
    ----------
    data : dict of str -> numpy.ndarray
        The datasets of :data:`TRACE_DATASETS` (SI units, see there).
    attrs : dict of str -> float
        The attributes of :data:`TRACE_ATTRS` (SI units), plus any extra provenance.
    """

    data: dict[str, np.ndarray]
    attrs: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    def __len__(self) -> int:
        return len(self.data[trace_columns.TIME.name])


def write_trace(path: str | Path, data: Mapping[str, np.ndarray | Sequence[float]], attrs: Mapping[str, Any]) -> Path:
    """Write a trace to ``path`` (HDF5), atomically: a temporary file is renamed into place.

    Parameters
    ----------
    path : str or Path
        Destination, normally ``RUN_DIR/trace.h5``.
    data : dict of str -> array_like
        Every key of :data:`TRACE_DATASETS`, equal lengths.
    attrs : dict of str -> float
        Every key of :data:`TRACE_ATTRS`; extra keys are stored as well.
    """
    path = Path(path)
    missing = [k for k in TRACE_DATASETS if k not in data]
    if missing:
        raise ValueError(f"trace data lacks datasets {missing}")
    lengths = {k: len(data[k]) for k in TRACE_DATASETS}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"trace datasets differ in length: {lengths}")
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:  # a full disk leaves ``path`` as it was, the temporary removed
        with h5py.File(tmp, "w") as h5:
            grp = h5.create_group(TRACE_GROUP)
            for name, unit in TRACE_DATASETS.items():
                ds = grp.create_dataset(name, data=np.asarray(data[name], dtype=np.float64))
                ds.attrs["unit"] = unit
            for name, value in attrs.items():
                grp.attrs[name] = value
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_trace(path: str | Path) -> Trace:
    """Read a trace written by :func:`write_trace`.

    Parameters
    ----------
    path : str or Path
        ``trace.h5`` itself, or a run folder that holds it.

    Returns
    -------
    Trace

    Raises
    ------
    ReadError
        If the file is missing, not HDF5, or lacks a dataset or attribute of the schema.
    """
    path = Path(path)
    if path.is_dir():
        path = path / TRACE
    if not path.is_file():
        raise ReadError(f"no trace file at {path}")
    try:
        with h5py.File(path, "r") as h5:
            if TRACE_GROUP not in h5:
                raise ReadError(f"{path}: no group /{TRACE_GROUP}")
            grp = h5[TRACE_GROUP]
            missing = [k for k in TRACE_DATASETS if k not in grp]
            if missing:
                raise ReadError(f"{path}: /{TRACE_GROUP} lacks datasets {missing}")
            data = {k: np.asarray(grp[k][()], dtype=np.float64) for k in TRACE_DATASETS}
            attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in grp.attrs.items()}
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as err:  # h5py's errors of a damaged file
        raise ReadError(f"{path}: not a readable HDF5 file, cut short or damaged ({err})") from err
    missing = [k for k in TRACE_ATTRS if k not in attrs]
    if missing:
        raise ReadError(f"{path}: /{TRACE_GROUP} lacks attributes {missing}")
    lengths = {len(v) if v.ndim == 1 else -1 for v in data.values()}
    if len(lengths) != 1 or -1 in lengths:
        raise ReadError(f"{path}: the datasets of /{TRACE_GROUP} are not 1-D columns of one length (damaged)")
    return Trace(data=data, attrs=attrs)


# ----------------------------------------------------------------------------- contact forces
#: HDF5 group names of the contact file ``contacts.h5``
CONTACT_GROUPS = ("pairs", "walls")


def write_contacts(
    path: str | Path,
    pairs: Sequence[PairContacts],
    walls: Sequence[WallContacts] | None = None,
    attrs: Mapping[str, Any] | None = None,
) -> Path:
    """Write the contacts of a run, one HDF5 group per snapshot, atomically.

    Layout::

        /pairs/step_<step>   attrs: step; datasets (each with a 'unit' attribute):
                             x1, x2 (n,3) m; id1, id2 (n,) int64; force (n,3) N (on atom 1);
                             torque (n,3) N m (on atom 1); overlap (n,) m
        /walls/step_<step>   point, centre (n,3) m; mesh, triangle, id (n,) int64;
                             force (n,3) N (on the particle); torque (n,3) N m; overlap (n,) m

    Parameters
    ----------
    path : str or Path
        Destination, normally ``RUN_DIR/contacts.h5``.
    pairs : list of couette_dem.analysis.contacts.pairs.PairContacts
    walls : list of couette_dem.analysis.contacts.pairs.WallContacts, optional
    attrs : dict, optional
        Stored as attributes of the root (provenance: source files, timestep, ...).
    """
    from couette_dem.analysis.contacts.pairs import UNITS

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with h5py.File(tmp, "w") as h5:
        for name, items in (("pairs", pairs), ("walls", walls or [])):
            grp = h5.create_group(name)
            for item in items:
                g = grp.create_group(f"step_{item.step:012d}")
                g.attrs["step"] = int(item.step)
                for fld in item.__dataclass_fields__:
                    if fld == "step":
                        continue
                    ds = g.create_dataset(fld, data=getattr(item, fld))
                    ds.attrs["unit"] = UNITS[fld]
        for key, value in (attrs or {}).items():
            h5.attrs[key] = value
    tmp.replace(path)
    return path


def read_contacts(path: str | Path) -> dict:
    """Read a file written by :func:`write_contacts`.

    Returns
    -------
    dict
        ``pairs`` and ``walls``: lists of :class:`couette_dem.analysis.contacts.pairs.PairContacts` /
        :class:`~couette_dem.analysis.contacts.pairs.WallContacts` in step order; ``attrs``.

    Raises
    ------
    ReadError
        If the file is missing, not HDF5 or not of this layout.
    """
    from couette_dem.analysis.contacts.pairs import PairContacts, WallContacts

    path = Path(path)
    if not path.is_file():
        raise ReadError(f"no contacts file at {path}")
    out: dict[str, Any] = {"pairs": [], "walls": [], "attrs": {}}
    try:
        with h5py.File(path, "r") as h5:
            for name, cls in (("pairs", PairContacts), ("walls", WallContacts)):
                if name not in h5:
                    raise ReadError(f"{path}: no group /{name}")
                for key in sorted(h5[name]):
                    g = h5[name][key]
                    fields_ = [f for f in cls.__dataclass_fields__ if f != "step"]
                    missing = [f for f in fields_ if f not in g]
                    if missing:
                        raise ReadError(f"{path}: /{name}/{key} lacks datasets {missing}")
                    out[name].append(cls(int(g.attrs["step"]), *(g[f][()] for f in fields_)))
            out["attrs"] = {k: (v.item() if hasattr(v, "item") else v) for k, v in h5.attrs.items()}
    except OSError as err:
        raise ReadError(f"{path}: not a readable HDF5 file ({err})") from err
    return out


# ----------------------------------------------------------------------------- slip records
def write_slips_csv(path: str | Path, records: SlipRecords) -> Path:
    """Write one line per slip (:class:`couette_dem.analysis.torque.slip_records.SlipRecords`) as CSV.

    A comment line, then the header of the columns of
    :data:`~couette_dem.analysis.torque.slip_records.SLIP_COLUMNS` with their units in brackets
    (``onset_torque [N m]``), then the values at ``repr`` precision (``nan`` where undefined), so
    that :func:`read_slips_csv` gives back the same numbers.
    """
    from couette_dem.analysis.torque.slip_records import SLIP_COLUMNS

    path = Path(path)
    columns = [getattr(records, name) for name in SLIP_COLUMNS]
    lines = [
        "# one slip a line, in time order; torques are magnitudes |f_r|; nan: undefined",
        ",".join(f"{name} [{unit}]" for name, unit in SLIP_COLUMNS.items()),
    ]
    lines += [",".join(repr(col[i].item()) for col in columns) for i in range(len(records))]
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    tmp.replace(path)
    return path


def read_slips_csv(path: str | Path) -> SlipRecords:
    """Read a file written by :func:`write_slips_csv`.

    Raises
    ------
    ReadError
        If the file is missing, its header lacks a column, or a cell is not a number (naming
        the line, 1-based).
    """
    from couette_dem.analysis.torque.slip_records import SLIP_COLUMNS, records_from_columns

    path = Path(path)
    if not path.is_file():
        raise ReadError(f"no slips file at {path}")
    rows = [(n, line.strip()) for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)]
    rows = [(n, line) for n, line in rows if line and not line.startswith("#")]
    if not rows:
        raise ReadError(f"{path}: no header line")
    names = [cell.split("[")[0].strip() for cell in rows[0][1].split(",")]
    missing = [name for name in SLIP_COLUMNS if name not in names]
    if missing:
        raise ReadError(f"{path}, line {rows[0][0]}: the header lacks columns {missing}")
    values: dict[str, list[float]] = {name: [] for name in names}
    for number, line in rows[1:]:
        cells = line.split(",")
        if len(cells) != len(names):
            raise ReadError(f"{path}, line {number}: {len(cells)} fields, the header has {len(names)}")
        for name, cell in zip(names, cells):
            try:
                values[name].append(float(cell))
            except ValueError:
                raise ReadError(f"{path}, line {number}, column {name!r}: {cell!r} is not a number") from None
    return records_from_columns({name: np.asarray(values[name], dtype=float) for name in SLIP_COLUMNS})
