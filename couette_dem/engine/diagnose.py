"""What stopped a run: the pair of the largest overlap, named, and the kind of failure.

The monitor line (``liggghts_inputs/monitor.in``) carries, with the largest overlap, the atom ids
and centres of the pair that has it (:class:`Sample`). When the watch
stops a run, :func:`diagnose` reads the samples it kept and says

- **which pair**: its kinds from the atom ids (:class:`Atoms`: plate beads first, then floor
  grains, then free grains), the radius and height of the contact, and whether a free grain of
  the pair also presses into a wall (inner, outer, the floor plane) by its own radius: the
  primitive walls' contacts are not in the pair list, so they are found from the grain's centre;
- **what failed**: a *jam* (the overlap grew steadily over at least :data:`JAM_SAMPLES` samples,
  no sample adding more than :data:`JUMP_FRACTION` of the limit, while the grains' rms speed
  stayed below :data:`SLOW_FRACTION` of the speed bound: a grain squeezed, not a numerical
  blow-up), or a *step* instability (lost grains, non-finite values, the speed bound passed, or
  an overlap that jumped), each with its advice.

It costs nothing while a run goes well: the ids and centres come out of the reduction that
finds the largest overlap (``compute reduce max ... replace``), on the monitor's steps only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from couette_dem.scene import checks
from couette_dem.scene.stability import Limits

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan

#: Fewest samples of steady overlap growth before the failure that make it a jam.
JAM_SAMPLES = 5
#: A jam's overlap grows by at most this fraction of the limit per sample.
JUMP_FRACTION = 0.5
#: A jam's grains move slower than this fraction of the monitor's speed bound.
SLOW_FRACTION = 0.1


@dataclass(frozen=True)
class Sample:
    """One monitor line: ``step``, free grains ``n_grains``, their ``rms_speed`` (m/s) and the
    largest pair overlap ``max_overlap`` (m, 0 when no pair touches); the ``pair`` of atom ids
    that has it and their ``centres`` (m), None where the line carries none."""

    step: int
    n_grains: int
    rms_speed: float
    max_overlap: float
    pair: tuple[int, int] | None = None
    centres: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None


@dataclass(frozen=True)
class Atoms:
    """What the diagnosis needs of a run's atoms and cell (SI units): ``n_plate`` beads
    (ids 1..n_plate) of radius ``bead_radius``, then ``n_floor`` floor grains, then the free
    grains of ``grain_radii`` (by id); the walls' radii; the rim clearance and its advice."""

    n_plate: int
    n_floor: int
    bead_radius: float
    grain_radii: np.ndarray
    inner_radius: float
    outer_radius: float
    clearance_advice: str = ""

    @classmethod
    def of(cls, plan: Plan) -> Atoms:
        s = plan.scene
        rule = checks.rim_wedge(s)
        advice = (
            f"plate.radial_clearance = {s.plate.radial_clearance * 1e3:.3g} mm; grains are pushed away for "
            f"{rule.allowed()}"
        )
        return cls(
            plan.n_plate,
            plan.n_floor,
            s.plate.bead_diameter / 2,
            np.asarray(plan.grain_diameters) / 2,
            s.cell.inner_radius,
            s.cell.outer_radius,
            advice,
        )

    def kind(self, atom: int) -> str:
        if atom <= self.n_plate:
            return "plate bead"
        return "floor grain" if atom <= self.n_plate + self.n_floor else "grain"

    def radius(self, atom: int) -> float:
        free = atom - self.n_plate - self.n_floor - 1
        if atom <= self.n_plate or not 0 <= free < len(self.grain_radii):
            return self.bead_radius  # floor grains are of the beads' size, near enough for a contact point
        return float(self.grain_radii[free])

    def walls(self, atom: int, centre: Sequence[float]) -> list[tuple[str, float]]:
        """(wall, overlap m) of each wall a free grain at ``centre`` presses into."""
        if self.kind(atom) != "grain":
            return []
        a, r = self.radius(atom), math.hypot(centre[0], centre[1])
        gaps = (("inner wall", r - self.inner_radius), ("outer wall", self.outer_radius - r), ("floor", centre[2]))
        return [(name, a - gap) for name, gap in gaps if gap < a]


@dataclass(frozen=True)
class Diagnosis:
    """``kind`` 'jam', 'step' or 'unclear'; ``where`` names the pair (empty if unknown);
    ``hint`` says what to change."""

    kind: str
    where: str
    hint: str


def classify(samples: Sequence[Sample], limits: Limits) -> str:
    """'jam', 'step' or 'unclear' for a run whose last sample failed (see the module)."""
    last = samples[-1]
    if last.n_grains < limits.n_grains or not (math.isfinite(last.rms_speed) and math.isfinite(last.max_overlap)):
        return "step"
    if last.rms_speed > limits.max_rms_speed:
        return "step"
    overlaps = [s.max_overlap for s in samples]
    jump = limits.max_overlap * JUMP_FRACTION
    if len(overlaps) >= 2 and overlaps[-1] - overlaps[-2] > jump:
        return "step"
    grew = 0  # samples of steady growth before the failure
    for before, after in zip(overlaps[-2::-1], overlaps[:0:-1]):
        if not 0 <= after - before <= jump:
            break
        grew += 1
    slow = all(s.rms_speed < SLOW_FRACTION * limits.max_rms_speed for s in samples[-grew - 1 :])
    if grew >= JAM_SAMPLES and slow:
        return "jam"
    return "unclear" if slow else "step"


def name_pair(sample: Sample, atoms: Atoms | None) -> tuple[str, str]:
    """(the pair in words, the wall(s) its free grain presses into) for ``sample``; empty if the
    line carried no pair."""
    if sample.pair is None or sample.centres is None:
        return "", ""
    (i, j), (ci, cj) = sample.pair, sample.centres
    if atoms is None:
        return f"atoms {i} and {j}", ""
    ri, rj = atoms.radius(i), atoms.radius(j)
    point = [(a * rj + b * ri) / (ri + rj) for a, b in zip(ci, cj)]
    where = (
        f"{atoms.kind(i)} {i} and {atoms.kind(j)} {j} (overlap {sample.max_overlap * 1e3:.3g} mm) at "
        f"r = {math.hypot(point[0], point[1]) * 100:.4g} cm, z = {point[2] * 100:.3g} cm"
    )
    walls = [(w, o) for atom, c in ((i, ci), (j, cj)) for w, o in atoms.walls(atom, c)]
    against = ", ".join(f"the {w} (overlap {o * 1e3:.3g} mm)" for w, o in walls)
    return where, against


def diagnose(samples: Sequence[Sample], limits: Limits, atoms: Atoms | None = None) -> Diagnosis:
    """The :class:`Diagnosis` of a run whose last sample of ``samples`` failed."""
    kind = classify(samples, limits)
    where, against = name_pair(samples[-1], atoms)
    if where:
        where = f"the largest overlap is between {where}" + (f", pressed against {against}" if against else "")
    step = limits.hint or "lower numerics.timestep_fraction"
    if kind == "step":
        return Diagnosis(kind, where, f"a step instability (sudden growth or fast grains): {step}")
    grew = "the overlap grew slowly over many samples at low speed: a grain is squeezed, not an unstable step"
    if kind == "jam" and against and atoms is not None and "plate bead" in where:
        hint = (
            f"{grew}; a grain is wedged between a plate bead and {against}: change the plate's rim "
            f"clearance ({atoms.clearance_advice}); lowering the time step will not help"
        )
    elif kind == "jam":
        hint = f"{grew}; find what holds that pair (particle snapshots); lowering the time step will not help"
    else:
        hint = f"slow grains but no steady growth: a squeezed grain, or {step}"
    return Diagnosis(kind, where, hint)
