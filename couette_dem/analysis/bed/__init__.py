"""Analysis of the bed: the shear profile from particle snapshots, its intervals, packing and order.

Modules
-------
profile
    The definitions and ``bed_profile``.
accumulator
    The sums over particle snapshots, and the columns a snapshot must have.
measures
    The formulas of a profile: annulus area, velocities, inertial number, effective friction.
profile_stats
    The shear band and the slips of a velocity profile, their intervals over snapshots.
order
    Packing of spherical slices, layering, the Steinhardt Q6 bond order.
"""
