"""Newton's third law on one snapshot's contact rows: the radius of every atom id, the lever
arms and contact points, the force and torque on every atom rebuilt from the rows, rows that
repeat a pair, the plate's torque about the cell axis (three ways) and the walls' vertical
support of the bed. The rows are :class:`~couette_dem.analysis.contacts.pairs.PairContacts` /
:class:`~couette_dem.analysis.contacts.pairs.WallContacts` (whose module states the engine's
conventions: atom 1 receives the row's force and torque, atom 2 their reaction). SI units:
m, N, N m.
"""

from __future__ import annotations

import numpy as np

from couette_dem.analysis.contacts.pairs import PairContacts, WallContacts
from couette_dem.common.errors import InputDataError


def radii_by_id(n_plate: int, n_floor: int, n_grains: int, plate_radius: float, grain_radius: float) -> np.ndarray:
    """Radius of every atom id (index = id; index 0 unused), from the deck's id layout.

    Atom ids: plate beads 1..n_plate, then floor grains, then free grains (m).
    """
    r = np.empty(n_plate + n_floor + n_grains + 1)
    r[0] = np.nan
    r[1 : n_plate + 1] = plate_radius
    r[n_plate + 1 :] = grain_radius
    return r


def lever_arms(pairs: PairContacts, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances from each centre to the contact point, ``r - overlap/2`` (m), as the engine.

    Parameters
    ----------
    pairs : PairContacts
    radius : ndarray
        Radius by atom id (:func:`radii_by_id`), m.

    Returns
    -------
    (c1, c2) : ndarrays (n,)
    """
    c1 = radius[pairs.id1] - 0.5 * pairs.overlap
    c2 = radius[pairs.id2] - 0.5 * pairs.overlap
    return c1, c2


def contact_points(pairs: PairContacts, radius: np.ndarray) -> np.ndarray:
    """Contact points ``x1 - c1 n`` (m), where the engine applies the tangential force."""
    c1, _ = lever_arms(pairs, radius)
    return pairs.x1 - c1[:, None] * pairs.normal


def atom_loads(
    pairs: PairContacts, n_atoms: int, radius: np.ndarray, walls: WallContacts | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Force and torque on every atom summed from the contact rows (Newton's third law).

    Atom 1 of a row receives ``force`` and ``torque``; atom 2 receives ``-force`` and
    ``(c2 / c1) torque`` (the same tangential force, opposite, at the same contact point).

    Parameters
    ----------
    pairs : PairContacts
    n_atoms : int
        Largest atom id.
    radius : ndarray
        Radius by atom id (m).
    walls : WallContacts, optional
        Their forces and torques are added to the particles.

    Returns
    -------
    (force, torque) : ndarrays (n_atoms + 1, 3), indexed by atom id (N, N m)
    """
    f = np.zeros((n_atoms + 1, 3))
    t = np.zeros((n_atoms + 1, 3))
    c1, c2 = lever_arms(pairs, radius)
    np.add.at(f, pairs.id1, pairs.force)
    np.add.at(f, pairs.id2, -pairs.force)
    np.add.at(t, pairs.id1, pairs.torque)
    np.add.at(t, pairs.id2, pairs.torque * (c2 / c1)[:, None])
    if walls is not None:
        np.add.at(f, walls.id, walls.force)
        np.add.at(t, walls.id, walls.torque)
    return f, t


def duplicate_pairs(pairs: PairContacts) -> int:
    """Number of unordered pairs that appear in more than one row (0: one row per pair)."""
    if len(pairs) == 0:
        return 0
    key = np.sort(np.column_stack([pairs.id1, pairs.id2]), axis=1)
    unique = np.unique(key, axis=0)
    return int(key.shape[0] - unique.shape[0])


def plate_torque(pairs: PairContacts, n_plate: int, radius: np.ndarray) -> dict:
    """Torque about the cell axis of the grains on the plate (N m), three ways.

    The plate beads are the atoms with ids 1..``n_plate``. For each plate-grain contact the
    bead receives ``s F`` with ``s = +1`` if it is atom 1 and ``-1`` if it is atom 2.

    Returns
    -------
    dict
        ``centre_torque``: sum of ``(x_bead x F_bead)_z + tau_z`` with the engine's torque on
        the bead (what the trace sums per atom); ``contact_point``: sum of
        ``(c x F_bead)_z``, the whole force at the contact point ``c``; ``centres_only``:
        ``(x_bead x F_bead)_z`` without the contact torque (the error of leaving it out);
        ``absolute_sum``: sum of ``|(c x F_bead)_z|``, the scale of the terms; ``n_contacts``.
    """
    p1 = pairs.id1 <= n_plate
    p2 = pairs.id2 <= n_plate
    both = p1 & p2
    if np.any(both):
        raise InputDataError(
            f"step {pairs.step}: {int(both.sum())} plate-plate contacts in the dump "
            "(the deck excludes them with neigh_modify; is n_plate right?)"
        )
    sel = p1 | p2
    sub = pairs.select(sel)
    s = np.where(p1[sel], 1.0, -1.0)
    c1, c2 = lever_arms(sub, radius)
    x_bead = np.where(p1[sel][:, None], sub.x1, sub.x2)
    f_bead = s[:, None] * sub.force
    tz_bead = np.where(p1[sel], sub.torque[:, 2], sub.torque[:, 2] * c2 / c1)
    cross_centre = x_bead[:, 0] * f_bead[:, 1] - x_bead[:, 1] * f_bead[:, 0]
    c = sub.x1 - c1[:, None] * sub.normal
    cross_point = c[:, 0] * f_bead[:, 1] - c[:, 1] * f_bead[:, 0]
    return {
        "centre_torque": float(np.sum(cross_centre + tz_bead)),
        "contact_point": float(np.sum(cross_point)),
        "centres_only": float(np.sum(cross_centre)),
        "absolute_sum": float(np.sum(np.abs(cross_point))),
        "n_contacts": int(sel.sum()),
    }


def vertical_support(
    walls: WallContacts, pairs: PairContacts | None = None, floor_ids: tuple[int, int] | None = None
) -> float:
    """Upward force of the walls (and of a glued floor) on the free particles (N).

    Parameters
    ----------
    walls : WallContacts
    pairs : PairContacts, optional
        With ``floor_ids``: the contacts with glued floor grains count as support too.
    floor_ids : (int, int), optional
        First and last id of the floor grains.

    Returns
    -------
    float
        Sum of the vertical force components on the particles.
    """
    total = float(np.sum(walls.force[:, 2]))
    if pairs is not None and floor_ids is not None and floor_ids[1] >= floor_ids[0]:
        lo, hi = floor_ids
        f1 = (pairs.id1 >= lo) & (pairs.id1 <= hi)
        f2 = (pairs.id2 >= lo) & (pairs.id2 <= hi)
        # the free grain of a floor contact gets -F if the floor grain is atom 1, +F if atom 2
        total += float(np.sum(-pairs.force[f1 & ~f2, 2]) + np.sum(pairs.force[f2 & ~f1, 2]))
    return total
