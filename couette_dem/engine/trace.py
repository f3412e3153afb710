"""The trace the deck prints: its columns, declared once with their units, and their reader.

The measuring deck (:mod:`couette_dem.engine.deck`) prints one row of :data:`PRINTED` per
sample to ``trace.txt`` with ``fix print``; :func:`read_trace_text` reads them back and adds the
columns derived from them (:data:`DERIVED`), so that every column the package stores or
analyses is one of :data:`COLUMNS` (as ASE's calculators declare their
``implemented_properties``). The HDF5 schema (:mod:`couette_dem.analysis.storage`) stores
:data:`COLUMNS`, in their order, with :data:`UNITS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from couette_dem.common.errors import ReadError


@dataclass(frozen=True)
class Column:
    """One column of the trace.

    Attributes
    ----------
    name : str
        Its name in ``trace.txt``'s reader and in ``trace.h5``.
    unit : str
        Its SI unit ('-' for a count).
    doc : str
        What it is.
    variable : str or None
        The deck variable printed for it (None: derived by the reader).
    """

    name: str
    unit: str
    doc: str
    variable: str | None = None


#: the engine step of a row (turned into :data:`TIME` by the reader, then kept as ``step``)
STEP = Column("step", "-", "engine time step of the sample", "nstep")
#: simulated time since the start of the measuring stage
TIME = Column("time", "s", "simulated time since the start of the measuring stage")
THETA = Column(
    "theta",
    "rad",
    "plate angle, unwrapped, in the laboratory frame; its origin is the motor's angle when measuring "
    "starts, so that deflection = omega0 t - theta",
    "theta",
)
OMEGA = Column("omega", "rad/s", "plate angular velocity", "omega_plate")
DEFLECTION = Column("deflection", "rad", "spring deflection, omega_drive * t - theta", "delta")
SPRING_TORQUE = Column("spring_torque", "N m", "torque of the spring on the plate, kappa * deflection")
CONTACT_TORQUE = Column(
    "contact_torque", "N m", "torque of the grains on the plate, summed from contact forces", "contact_torque"
)
PLATE_HEIGHT = Column("plate_height", "m", "height of the plate's centre of mass", "plate_z")

#: the columns of trace.txt, in the order the deck prints them
PRINTED = (STEP, THETA, OMEGA, DEFLECTION, CONTACT_TORQUE, PLATE_HEIGHT)
#: the columns the reader derives from the printed ones
DERIVED = (TIME, SPRING_TORQUE)
#: the trace's columns, in the order they are stored (``step`` is the reader's extra, not stored)
COLUMNS = (TIME, THETA, OMEGA, DEFLECTION, SPRING_TORQUE, CONTACT_TORQUE, PLATE_HEIGHT)
#: column name -> SI unit, in the order of :data:`COLUMNS`
UNITS = {c.name: c.unit for c in COLUMNS}


def print_line() -> str:
    """The ``fix print`` line of the trace: one ``${variable}`` per printed column, in order."""
    return " ".join(f"${{{c.variable}}}" for c in PRINTED)


def is_whole_row(line: str) -> bool:
    """Whether a line of ``trace.txt`` holds one number per printed column."""
    return len(line.split()) == len(PRINTED)


def row_step(line: str) -> int | None:
    """The engine step of a whole row of ``trace.txt`` (its first column); None for a line that
    is no whole row (one cut short by a kill, or not a number)."""
    if not is_whole_row(line):
        return None
    try:
        return int(float(line.split()[0]))
    except ValueError:
        return None


def read_trace_text(
    path: str | Path, *, timestep: float, start_step: int, spring_constant: float, upto_step: int | None = None
) -> dict[str, np.ndarray]:
    """Read the text trace of a stage, its derived columns computed.

    Parameters
    ----------
    path : str or Path
        ``trace.txt`` (or ``preshear.txt``): one row per sample, whitespace-separated, the
        columns of :data:`PRINTED`.
    timestep : float
        Engine time step (s), to turn step numbers into time.
    start_step : int
        Step at which the measuring stage began (time 0 of the trace).
    spring_constant : float
        The spring constant kappa of the stage, N m/rad (the spring torque is kappa times the
        deflection).
    upto_step : int, optional
        Keep only rows up to this step (a restart's step, when resuming).

    Returns
    -------
    dict of str -> ndarray
        Every column of :data:`COLUMNS` (SI units, see :data:`UNITS`), plus ``step`` (int).

    Raises
    ------
    ReadError
        If the file is missing, or holds a malformed row other than a truncated last one
        (a run killed while writing), or steps that do not increase.
    """
    path = Path(path)
    if not path.is_file():
        raise ReadError(f"no trace at {path}")
    width = len(PRINTED)
    lines = path.read_text().splitlines()
    rows = []
    for i, line in enumerate(lines):
        parts = line.split()
        if not parts or line.startswith("#"):
            continue
        try:
            if len(parts) != width:
                raise ValueError
            rows.append([float(x) for x in parts])
        except ValueError:
            if i == len(lines) - 1:
                break  # a row cut short by a kill: dropped
            raise ReadError(f"{path}:{i + 1}: malformed trace row {line!r} (expected {width} numbers)") from None
    data = np.array(rows, dtype=float).reshape(-1, width)
    printed = {c.name: data[:, k] for k, c in enumerate(PRINTED)}
    step = printed.pop(STEP.name).astype(np.int64)
    if upto_step is not None:
        keep = step <= upto_step
        step = step[keep]
        printed = {k: v[keep] for k, v in printed.items()}
    if len(step) > 1 and np.any(np.diff(step) <= 0):
        bad = int(np.argmax(np.diff(step) <= 0))
        raise ReadError(f"{path}: steps do not increase at row {bad + 2} ({step[bad]} then {step[bad + 1]})")
    derived = {
        TIME.name: (step - start_step) * timestep,
        SPRING_TORQUE.name: spring_constant * printed[DEFLECTION.name],
    }
    out = {c.name: derived[c.name] if c in DERIVED else printed[c.name] for c in COLUMNS}
    out[STEP.name] = step
    return out
