"""Defaults and limits of the generated geometry: spacings, coverages, margins and packings
(dimensionless: in diameters, or area and volume fractions), each with its source."""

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
