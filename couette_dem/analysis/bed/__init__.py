"""Analysis of the bed: the shear profile from particle snapshots, its intervals, packing and order."""
