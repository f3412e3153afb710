"""One record per slip: where it started and stopped, how far it went, and the stick before it.

The sign of the skew of ``|f_r|`` is set by which end of the sawtooth varies more: the top
(the onset torque ``f_s``) or the floor (the arrest torque, where the plate sticks again). A
variable top over a tight floor skews it right, a tight ceiling over variable drops left.
These records measure both ends slip by slip, with the stick phase between them.

Every torque is a magnitude ``|f_r|`` in N m, measured on the raw angle and deflection where
the plate is stuck (there ``theta'' = 0``, so ``|f_r| = kappa * deflection`` needs no
derivative):

* onset: ``f_s`` and its sub-sample time from :func:`~couette_dem.analysis.torque.slips.static_torques`;
* arrest: the plate's stick line is the straight line fitted to the raw angle (and one to the
  deflection) over a window of ``2 half + 1`` samples that starts two half-windows after the
  slip's smoothed end. Going back from there, the arrest is where the angle leaves that line
  by more than ``3 angle_noise`` for good, at the hinge of the parabola of the approach (the
  plate decelerates into the stick at a finite ``theta''``;
  :func:`~couette_dem.analysis.torque.slips.departure`), the same rule as the onset's; the
  arrest torque is ``kappa`` times the deflection line there;
* creep: the angle the stick line advanced from the previous arrest to this onset (the stick
  line before the onset is fitted over the ``2 half + 1`` samples that end at it);
* micro-slips: the runs of the smoothed velocity above ``v_stick`` inside the stick phase
  (they stay below ``v_slip``, or they would be slips), and the angle they advance (the
  integral of the smoothed velocity over them).

Their statistics are :mod:`couette_dem.analysis.torque.slip_statistics`'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from couette_dem.analysis.torque.slips import departure, static_torques


@dataclass(frozen=True)
class SlipRecords:
    """The slips of a trace, one array entry per slip in time order (SI units)."""

    onset_time: np.ndarray
    """s: when the plate leaves its stick line (sub-sample)."""
    onset_torque: np.ndarray
    """N m: ``f_s``, ``kappa`` times the deflection at the onset."""
    arrest_time: np.ndarray
    """s: when the plate joins its next stick line (sub-sample)."""
    arrest_torque: np.ndarray
    """N m: ``kappa`` times the deflection at the arrest."""
    drop: np.ndarray
    """N m: ``onset_torque - arrest_torque``."""
    slip_angle: np.ndarray
    """rad: the angle from onset to arrest (stick lines at both)."""
    duration: np.ndarray
    """s: ``arrest_time - onset_time``."""
    peak_velocity: np.ndarray
    """rad/s: the largest smoothed ``theta'`` of the slip."""
    creep_angle: np.ndarray
    """rad: the angle the plate advanced while stuck since the previous arrest (NaN for the
    first slip of the trace, whose stick phase has no arrest before it)."""
    micro_slips: np.ndarray
    """count (int): runs of the smoothed velocity above ``v_stick`` in the stick phase before
    the slip."""
    micro_slip_angle: np.ndarray
    """rad: the angle those runs advanced, in all."""

    def __len__(self) -> int:
        return int(self.onset_time.size)


#: column name -> unit of a slip record (the fields of :class:`SlipRecords`, in order)
SLIP_COLUMNS = {
    "onset_time": "s",
    "onset_torque": "N m",
    "arrest_time": "s",
    "arrest_torque": "N m",
    "drop": "N m",
    "slip_angle": "rad",
    "duration": "s",
    "peak_velocity": "rad/s",
    "creep_angle": "rad",
    "micro_slips": "count",
    "micro_slip_angle": "rad",
}
assert tuple(SLIP_COLUMNS) == tuple(f.name for f in fields(SlipRecords))


def records_from_columns(columns: dict[str, np.ndarray]) -> SlipRecords:
    """:class:`SlipRecords` from its columns (``micro_slips`` as int, the others float)."""
    return SlipRecords(**{k: np.asarray(columns[k], dtype=int if k == "micro_slips" else float) for k in SLIP_COLUMNS})


def measure_slips(
    time: np.ndarray,
    theta: np.ndarray,
    deflection: np.ndarray,
    velocity: np.ndarray,
    slips: np.ndarray,
    *,
    spring_constant: float,
    drive_omega: float,
    dt: float,
    v_stick: float,
    v_slip: float,
    angle_noise: float,
    half: int,
) -> SlipRecords:
    """:func:`~couette_dem.analysis.torque.slips.static_torques` (searching from sample
    ``half``, past the filter's edge) and :func:`slip_records` of a trace's slips; ``dt`` the
    sampling interval (s), the other arguments as there."""
    f_s, onsets = static_torques(
        theta,
        deflection,
        velocity,
        slips,
        v_slip=v_slip,
        spring_constant=spring_constant,
        drive_omega=drive_omega,
        dt=dt,
        angle_noise=angle_noise,
        half=half,
        begin=half,
    )
    return slip_records(
        time,
        theta,
        deflection,
        velocity,
        slips,
        f_s,
        onsets,
        spring_constant=spring_constant,
        v_stick=v_stick,
        angle_noise=angle_noise,
        half=half,
        begin=half,
    )


def slip_records(
    time: np.ndarray,
    theta: np.ndarray,
    deflection: np.ndarray,
    velocity: np.ndarray,
    slips: np.ndarray,
    onset_torque: np.ndarray,
    onset_position: np.ndarray,
    *,
    spring_constant: float,
    v_stick: float,
    angle_noise: float,
    half: int,
    begin: int = 0,
) -> SlipRecords:
    """The records of a trace's slips (rules in the module docstring).

    Parameters
    ----------
    time, theta, deflection : numpy.ndarray
        Time (s, uniform), raw plate angle (rad) and spring deflection ``omega0 t - theta`` (rad).
    velocity : numpy.ndarray
        Smoothed ``theta'`` (rad/s).
    slips : numpy.ndarray
        (start, end) sample indices of each slip (:func:`~couette_dem.analysis.torque.slips.detect_slips`).
    onset_torque, onset_position : numpy.ndarray
        ``f_s`` (N m) and the onset in samples (float), as
        :func:`~couette_dem.analysis.torque.slips.static_torques` returns them.
    spring_constant : float
        kappa, N m/rad.
    v_stick : float
        Stick threshold, rad/s: the micro-slips are the runs above it between slips.
    angle_noise : float
        White noise of the angle, rad: the stick lines are left where the angle is more than
        three times it off.
    half : int
        Half the smoothing window, samples.
    begin : int
        First sample that the search may use (past the filter's edge).
    """
    n, slips = theta.size, np.asarray(slips, dtype=int).reshape(-1, 2)
    dt = float(time[-1] - time[0]) / max(n - 1, 1)
    idx = np.arange(n, dtype=float)
    threshold = 3.0 * angle_noise + 1e-9
    cols: dict[str, list[float]] = {k: [] for k in SLIP_COLUMNS}
    prev_end, prev_theta = begin, math.nan
    for i, (start, end) in enumerate(slips):
        stop = int(slips[i + 1, 0]) if i + 1 < len(slips) else n
        on = float(onset_position[i])
        theta_on = _line_before(theta, on, max(prev_end, begin), half)
        arr, theta_arr, d_arr = _arrest(theta, deflection, int(end), stop, half, threshold)
        count, angle = _micro_slips(velocity, prev_end, int(start), v_stick, dt, i == 0)
        t_on, t_arr = np.interp([on, arr], idx, time)
        row = {
            "onset_time": t_on,
            "onset_torque": float(onset_torque[i]),
            "arrest_time": t_arr,
            "arrest_torque": spring_constant * d_arr,
            "drop": float(onset_torque[i]) - spring_constant * d_arr,
            "slip_angle": theta_arr - theta_on,
            "duration": t_arr - t_on,
            "peak_velocity": float(np.max(velocity[start : end + 1])),
            "creep_angle": theta_on - prev_theta,
            "micro_slips": count,
            "micro_slip_angle": angle,
        }
        for k, v in row.items():
            cols[k].append(v)
        prev_end, prev_theta = int(end), theta_arr
    return records_from_columns({k: np.asarray(v) for k, v in cols.items()})


def _fit_line(y: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """Coefficients (slope, intercept; per sample) of the straight line through ``y[lo:hi]``."""
    if hi - lo < 2:
        return np.array([0.0, float(y[lo])])
    return np.polyfit(np.arange(lo, hi, dtype=float), y[lo:hi], 1)


def _line_before(theta: np.ndarray, onset: float, first: int, half: int) -> float:
    """The stick line's angle at the onset (samples), fitted over the window ending there."""
    k = int(math.floor(onset))
    lo = max(first, k - 2 * half)
    return float(np.polyval(_fit_line(theta, min(lo, k), k + 1), onset))


def _arrest(
    theta: np.ndarray, deflection: np.ndarray, end: int, stop: int, half: int, threshold: float
) -> tuple[float, float, float]:
    """Arrest position (samples) and the stick lines' angle and deflection there (rad)."""
    b = min(end + 2 * half, (end + stop) // 2)
    e = min(b + 2 * half + 1, stop)
    if e - b < 3:
        b, e = end, min(end + 3, theta.size)
    line, d_line = _fit_line(theta, b, e), _fit_line(deflection, b, e)
    back = np.arange(b - 1, max(end - 2 * half, 0) - 1, -1)
    excess = np.polyval(line, back.astype(float)) - theta[back]
    j0 = departure(excess, threshold)
    pos = float(back[-1] if back.size else b) if j0 is None else float(back[0] - j0)
    return pos, float(np.polyval(line, pos)), float(np.polyval(d_line, pos))


def _micro_slips(velocity: np.ndarray, lo: int, hi: int, v_stick: float, dt: float, first: bool) -> tuple[int, float]:
    """Runs of ``velocity > v_stick`` strictly between samples ``lo`` and ``hi`` (a run touching
    ``lo`` of the first stick phase, cut by the start of the trace, left out): count and the
    angle they advance (rad)."""
    seg = velocity[lo + 1 : hi] > v_stick
    if not seg.any():
        return 0, 0.0
    edges = np.diff(np.r_[0, seg.astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    if first and starts[0] == 0:
        starts, ends = starts[1:], ends[1:]
    angle = sum(float(np.sum(velocity[lo + 1 + a : lo + 1 + z])) * dt for a, z in zip(starts, ends))
    return int(starts.size), angle
