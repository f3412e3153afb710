"""The live stability watch: the engine's monitor lines, read as they come, against the limits.

A run prints a monitor line every ``numerics.monitor_interval`` seconds of simulated time
(``liggghts_inputs/monitor.in``): the step, the number of free grains, their rms speed and the
largest overlap of any touching pair. :class:`Watch` parses each (:func:`parse_monitor`) and
compares it with the run's :class:`~couette_dem.scene.stability.Limits` (:func:`check_sample`);
the launcher stops the engine at the first sample that fails, and the watch's reason and hint
name the pair of the largest overlap and the kind of failure (:mod:`couette_dem.engine.diagnose`:
a jammed grain, or a step instability), from the samples it kept.
"""

from __future__ import annotations

import math
import re
from collections import deque

from couette_dem.engine import diagnose
from couette_dem.engine.diagnose import Sample
from couette_dem.scene.stability import Limits

#: A monitor line of the deck: step, free grains, their rms speed (m/s), largest overlap (m), and
#: (decks since the pair is named) that pair's atom ids and centres x1 y1 z1 x2 y2 z2 (m).
_MONITOR = re.compile(r"^COUETTE_MONITOR (\d+) (\S+) (\S+) (\S+)((?: \S+){8})?\s*$")

#: Monitor samples a watch keeps for the diagnosis of a failure.
KEPT_SAMPLES = 200


def _pair(fields: str | None, overlap: float):
    """(ids, centres) of a monitor line's pair fields, or (None, None) (no pair touches)."""
    if not fields or overlap <= 0:
        return None, None
    try:
        v = [float(x) for x in fields.split()]
    except ValueError:
        return None, None
    if not all(math.isfinite(x) for x in v) or min(v[0], v[1]) < 1:
        return None, None
    return (int(round(v[0])), int(round(v[1]))), ((v[2], v[3], v[4]), (v[5], v[6], v[7]))


def parse_monitor(line: str) -> Sample | None:
    """The :class:`Sample` of a monitor line, or None for any other line."""
    m = _MONITOR.match(line.strip())
    if not m:
        return None
    try:
        n = float(m.group(2))
        rms = float(m.group(3))
        overlap = float(m.group(4))
    except ValueError:
        return None
    # the engine's 'reduce max' of no contacts is -1e20; nan speeds stay nan (and fail)
    pair, centres = _pair(m.group(5), overlap)
    return Sample(int(m.group(1)), int(round(n)), rms, max(0.0, overlap), pair, centres)


def check_sample(limits: Limits, sample: Sample) -> str | None:
    """Why ``sample`` shows a blow-up (one sentence), or None if it is within ``limits``."""
    t = sample.step * limits.timestep
    at = f"at step {sample.step} (t = {t:.4g} s)"
    if sample.n_grains < limits.n_grains:
        return f"{limits.n_grains - sample.n_grains} of {limits.n_grains} free grains were lost {at}"
    if not math.isfinite(sample.rms_speed) or not math.isfinite(sample.max_overlap):
        return (
            f"the grains' state is no longer finite {at} (rms speed {sample.rms_speed}, overlap {sample.max_overlap})"
        )
    if sample.max_overlap > limits.max_overlap:
        return (
            f"the largest overlap reached {sample.max_overlap:.4g} m {at}, beyond the "
            f"{limits.max_overlap:.4g} m allowed (numerics.max_overlap)"
        )
    if sample.rms_speed > limits.max_rms_speed:
        return (
            f"the grains' rms speed reached {sample.rms_speed:.4g} m/s {at}, beyond the "
            f"{limits.max_rms_speed:.4g} m/s the cell can give them (kinetic energy from nowhere)"
        )
    return None


class Watch:
    """Callable the launcher feeds every output line; remembers the worst sample seen.

    ``watch(line)`` returns the reason of a blow-up (see :func:`check_sample`) or None;
    ``hint`` says what to change, for the error message: once a sample fails, the advice of
    its :func:`~couette_dem.engine.diagnose.diagnose` (``diagnosis``), whose named pair (with
    ``atoms``, the run's :class:`~couette_dem.engine.diagnose.Atoms`) is added to the reason.
    ``worst_overlap`` and ``worst_speed`` are the largest values seen (m, m/s); ``samples``
    counts the monitor lines read; ``history`` keeps the last :data:`KEPT_SAMPLES`.
    """

    def __init__(self, limits: Limits, hint: str | None = None, atoms: diagnose.Atoms | None = None) -> None:
        self.limits = limits
        self.hint = limits.hint if hint is None else hint
        self.atoms = atoms
        self.samples = 0
        self.worst_overlap = 0.0
        self.worst_speed = 0.0
        self.history: deque[Sample] = deque(maxlen=KEPT_SAMPLES)
        self.diagnosis: diagnose.Diagnosis | None = None

    def __call__(self, line: str) -> str | None:
        sample = parse_monitor(line)
        if sample is None:
            return None
        self.samples += 1
        if math.isfinite(sample.max_overlap):
            self.worst_overlap = max(self.worst_overlap, sample.max_overlap)
        if math.isfinite(sample.rms_speed):
            self.worst_speed = max(self.worst_speed, sample.rms_speed)
        self.history.append(sample)
        reason = check_sample(self.limits, sample)
        if reason:
            self.diagnosis = diagnose.diagnose(list(self.history), self.limits, self.atoms)
            self.hint = self.diagnosis.hint
            if self.diagnosis.where:
                reason = f"{reason}; {self.diagnosis.where}"
        return reason

    def summary(self) -> dict:
        """``samples`` (monitor lines read), the largest ``max_overlap`` (m) and
        ``max_rms_speed`` (m/s) seen, and the limits ``overlap_limit`` (m), ``speed_limit`` (m/s)."""
        return {
            "samples": self.samples,
            "max_overlap": self.worst_overlap,
            "max_rms_speed": self.worst_speed,
            "overlap_limit": self.limits.max_overlap,
            "speed_limit": self.limits.max_rms_speed,
        }
