"""The deck's optional neighbour-list and atom-sorting settings (``physics.in``).

Each is written only when its scene field is set (``numerics.neighbor_every``,
``neighbor_check``, ``sort_every``, ``sort_binsize``); by default the deck keeps the engine's
own (``neigh_modify every 1 check yes``, ``atom_modify sort 1000 0.0``) and its text is unchanged.
LIGGGHTS 3.8's manual (atom_modify): only ``map`` must come before the simulation box, so
``sort`` may follow ``read_data``/``read_restart`` (it is written in every stage: the restart
does not keep it); sorting reorders each processor's atoms at the first rebuild after every
Nfreq steps (0: never) and cannot be combined with ``first``. The manual says nothing of
``map array`` with sorting; in the LAMMPS code the engine is built on, the ``borders`` exchange
that follows a rebuild resets the ID map, so ``x[ID]`` reads stay right (not measured here).
"""

from __future__ import annotations

from couette_dem.scene.procedure import Numerics


def neighbour_values(n: Numerics) -> dict:
    """Placeholders ``neigh_options`` (keywords appended to ``neigh_modify``, each with a leading
    space) and ``sort_line`` (an ``atom_modify sort`` line with its leading newline); both empty
    when the fields are unset."""
    every = "" if n.neighbor_every is None else f" every {n.neighbor_every}"
    check = "" if n.neighbor_check is None else f" check {'yes' if n.neighbor_check else 'no'}"
    sort = ""
    if n.sort_every is not None:
        binsize = repr(float(n.sort_binsize)) if n.sort_binsize is not None else "0.0"
        sort = f"\natom_modify     sort {n.sort_every} {binsize}"
    return {"neigh_options": every + check, "sort_line": sort}
