"""Defaults and limits of the generated geometry: spacings, coverages, margins and packings
(dimensionless: in diameters, or area and volume fractions), each with its source; and the two
physical quantities every layer shares, the gravitational acceleration :data:`GRAVITY` (m/s^2)
and the effective radius of the annulus :func:`effective_radius` (m)."""

import math

#: Radial spacing of the rings of the glued layer, in bead diameters: that of a hexagonal layer,
#: so that no grain fits between two rings.
RING_SPACING = math.sqrt(3.0) / 2.0

#: Lattice spacing of the poured bed, in grain diameters: loose enough that no two grains touch
#: at insertion, dense enough that the pour is short.
POUR_SPACING = 1.08

#: Saturation coverage of random sequential addition of equal discs in the plane (Hinrichsen,
#: Feder & Jossang 1986: 0.5472).
RSA_DISC_SATURATION = 0.5472

#: Largest ``plate.coverage`` (and floor coverage) accepted: RSA slows as it nears saturation.
PLATE_COVERAGE_MAX = 0.54

#: Default coverage of the random plate layer before hole filling (filled: ~0.58, see
#: :func:`layer_coverage`).
PLATE_COVERAGE = 0.5

#: Default coverage of the random rough floor before hole filling.
FLOOR_COVERAGE = 0.5

#: Safety margin of the impassability rule, relative to the contact distance: every point a
#: grain centre can reach lies closer than (1 - margin) x contact distance to a bead centre, so
#: a grain cannot pass a hole even when squeezed by a contact overlap of up to the margin (soft
#: grains under the plate's load overlap by ~1 % of d at E = 10 MPa).
PASSAGE_MARGIN = 0.02

#: Upper bound of the relative half-width of the grain diameter range (grains.polydispersity).
POLYDISPERSITY_MAX = 0.2

#: Default volume fraction of the random loose pour (the column is 0.6 / 0.3 = 2 x the settled bed).
POUR_PACKING = 0.3

#: Largest volume fraction of the random pour accepted (RSA of spheres saturates at 0.38).
POUR_PACKING_MAX = 0.35

#: Relative gap kept between poured grains, and between grains and walls: no contact at t = 0.
POUR_GAP = 0.02

#: Gravitational acceleration, m/s^2 (standard gravity rounded to 9.81; the value of the deck's
#: ``fix gravity`` and of every weight M g in the analysis).
GRAVITY = 9.81


def effective_radius(inner_radius: float, outer_radius: float) -> float:
    """Load-weighted (torque) radius of the annulus, m.

    ``r_eff = (2/3) (Ro^3 - Ri^3) / (Ro^2 - Ri^2)``: the torque of a uniform shear stress tau on
    the annulus Ri < r < Ro is ``tau * pi (Ro^2 - Ri^2) * r_eff`` (integrate ``tau r 2 pi r dr``),
    so that the effective friction is ``mu_eff = |torque| / (M g r_eff)``. 0.1438 m for the
    paper's cell.

    Parameters
    ----------
    inner_radius : float
        Inner radius Ri of the annulus, m.
    outer_radius : float
        Outer radius Ro of the annulus, m (> Ri).

    Returns
    -------
    float
        The effective radius r_eff, m.
    """
    ri, ro = float(inner_radius), float(outer_radius)
    return (2.0 / 3.0) * (ro**3 - ri**3) / (ro**2 - ri**2)
