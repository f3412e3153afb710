"""Which clearances between the plate's rim beads and a wall can wedge a free grain.

The glued beads nearest each wall (the rim row of the random layer, the innermost and outermost
ring of the ring layer) have their centres at a distance ``c + a`` from the wall, ``c`` the
clearance (``plate.radial_clearance``, bead surface to wall) and ``a`` the bead radius. The
paper keeps its glued layer off the walls so that single grains do not jam there; this module
says for which ``c`` a grain can jam.

Derivation (a radial section through the wall, the grain and the bead; the walls' curvature,
~d / r, is neglected). A grain of radius R touches the wall with an overlap dw and the bead, a
height h above it, with an overlap db. Its centre is then X = c + a - R + dw from the bead's
centre horizontally and L = a + R - db from it along the line of centres, X^2 + h^2 = L^2. The
wall pushes the grain horizontally away from it; the bead pushes it along the line of centres,
towards the wall and down. The two contact planes (the wall, and the bead's tangent plane at the
contact) open downwards at the wedge angle alpha, with

    cos(alpha) = X / L.

The grain is wedged (it stays squeezed between the two, its overlaps growing under the plate's
load and drag, instead of being pushed down and out of the gap) when either

- friction holds it: two contact forces on a sphere can balance only along the chord joining
  the contacts, which makes the angle alpha / 2 with each contact normal; both must lie within
  their friction cones, alpha / 2 <= atan(mu) with mu = min(grains.friction,
  grains.wall_friction) (the two-force self-locking condition of a wedge); or
- its centre rises to the bead's lowest point or above, h <= a, i.e. sin(alpha) <= a / L: the
  bead then pushes it into the wall more than down, and the plate's descent levers it against
  the wall.

So alpha <= alpha_lock = max(2 atan(mu), asin(a / L)). X / L grows with c, with dw and db and
as R shrinks; the deepest configuration a run reaches before its stability monitor stops it has
dw = db = s, the monitor's largest accepted overlap ``numerics.max_overlap`` x the smallest
grain (a soft grain is squeezed that far without the run counting as unstable: the issue's
wedged grain reached 0.31 mm at the wall and 0.40 mm at the bead). A grain of radius R is then
wedged for

    c_wedge(R) = L cos(alpha_lock) - a + R - s <= c < 2 R,        L = a + R - s,

the upper end being where the grain passes between the bead and the wall without touching both
(at c >= 2R no grain of radius R can be squeezed). c_wedge grows with R. With the grains'
diameters uniform in [d (1 - p), d (1 + p)] (``grains.polydispersity``), the unsafe clearances
are c_wedge(R_min) <= c < 2 R_max, and the safe ones

- 0 <= c < c_wedge(R_min): every grain touching the wall is pushed down and away by the bead;
- c >= 2 R_max: the largest grain passes freely beside the bead (the plate then no longer holds
  grains back at its rims: the random layer refuses such clearances, and a grain can climb on
  top of the plate's beads).

The failing scene of the issue (d = 2 mm grains and beads, mono-disperse, mu = 0.3, monitor
limit 0.2 d, c = 1 mm): L = 1.6 mm, alpha_lock = max(33.4, 38.7) = 38.7 degrees, c_wedge =
1.249 - 1 + 1 - 0.4 = 0.849 mm: 1 mm is inside the wedging range [0.849, 2.0) mm. The wedged
grain's measured position (centre 0.7 mm from the wall, 1.3 mm from the bead's axis, 1.6 mm from
its centre) gives alpha = 35.7 degrees, below 38.7: wedged, as the run showed.
Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ClearanceRange:
    """Clearances ``low <= c < high`` (m; ``high`` may be ``math.inf``) and why they are (un)safe."""

    low: float
    high: float
    reason: str

    def __contains__(self, clearance: float) -> bool:
        return self.low <= clearance < self.high


@dataclass(frozen=True)
class RimWedge:
    """The rim clearances of :func:`rim_wedge`: ``safe`` and ``unsafe`` ranges (m), the lock
    angle ``lock_angle`` (rad) of the smallest grain and the ``squeeze`` (m) it was judged at."""

    safe: tuple[ClearanceRange, ...]
    unsafe: tuple[ClearanceRange, ...]
    lock_angle: float
    squeeze: float

    def wedges(self, clearance: float) -> bool:
        """Whether a grain can be wedged at ``clearance`` (m)."""
        return any(clearance in r for r in self.unsafe)

    def allowed(self) -> str:
        """The safe ranges as text, in mm."""
        return " or ".join(
            f"{r.low * 1e3:.3g} <= clearance < {r.high * 1e3:.4g} mm"
            if math.isfinite(r.high)
            else f"clearance >= {r.low * 1e3:.4g} mm"
            for r in self.safe
        )


def lock_angle(bead_radius: float, grain_radius: float, friction: float, squeeze: float = 0.0) -> float:
    """Largest wedge angle alpha_lock (rad) at which a grain of ``grain_radius`` stays wedged
    against a bead of ``bead_radius`` squeezed by ``squeeze`` (m): max(2 atan(mu), asin(a / L))."""
    length = bead_radius + grain_radius - squeeze
    return max(2 * math.atan(friction), math.asin(min(1.0, bead_radius / length)))


def wedge_angle(clearance: float, bead_radius: float, grain_radius: float, wall_overlap: float, bead_overlap: float):
    """Wedge angle alpha (rad) of a grain touching the wall and a rim bead with these overlaps
    (m), or None where it cannot touch both (cos(alpha) = X / L > 1)."""
    x = clearance + bead_radius - grain_radius + wall_overlap
    length = bead_radius + grain_radius - bead_overlap
    if x > length:
        return None
    return math.acos(max(-1.0, x / length))


def _wedge_onset(a: float, r: float, mu: float, s: float) -> float:
    """c_wedge(R): the smallest clearance (m) at which a grain of radius ``r`` squeezed by ``s``
    is wedged against a bead of radius ``a``."""
    length = a + r - s
    return max(0.0, length * math.cos(lock_angle(a, r, mu, s)) - a + r - s)


def rim_wedge(
    bead_diameter: float,
    grain_diameter: float,
    polydispersity: float = 0.0,
    friction: float = 0.3,
    wall_friction: float = 0.3,
    squeeze: float = 0.0,
) -> RimWedge:
    """The clearances (bead surface to wall, m) at which a free grain can be wedged between a
    rim bead and a wall (see the module's derivation), and the safe ones.

    Parameters
    ----------
    bead_diameter : float
        Diameter 2a of the plate's beads (m).
    grain_diameter, polydispersity : float
        Mean diameter d (m) and relative half-width p of the grains' uniform diameters.
    friction, wall_friction : float
        Friction coefficients grain-bead and grain-wall.
    squeeze : float
        Overlap s (m) a grain may reach at each of the two contacts (the stability monitor's
        limit); 0 judges rigid grains.

    Returns
    -------
    RimWedge
    """
    a = bead_diameter / 2
    r_min = grain_diameter * (1 - polydispersity) / 2
    r_max = grain_diameter * (1 + polydispersity) / 2
    mu = min(friction, wall_friction)
    s = min(squeeze, 0.99 * r_min)
    onset = _wedge_onset(a, r_min, mu, s)
    passage = 2 * r_max
    lock = lock_angle(a, r_min, mu, s)
    sizes = f"{2e3 * r_min:.3g}" if r_max == r_min else f"{2e3 * r_min:.3g}-{2e3 * r_max:.3g}"
    unsafe = (
        ClearanceRange(
            onset,
            passage,
            f"a grain of d = {sizes} mm squeezed by {s * 1e3:.3g} mm can be wedged between the "
            f"rim bead and the wall (wedge angle <= {math.degrees(lock):.1f} degrees: friction {mu:g} or its "
            "centre above the bead's lowest point holds it)",
        ),
    )
    safe: tuple[ClearanceRange, ...] = (
        ClearanceRange(0.0, onset, "a grain touching the wall is pushed down and away by the rim bead"),
        ClearanceRange(passage, math.inf, "the largest grain passes freely between the rim bead and the wall"),
    )
    if onset <= 0.0:
        safe = safe[1:]
    return RimWedge(safe=safe, unsafe=unsafe, lock_angle=lock, squeeze=s)
