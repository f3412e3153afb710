"""Contact forces of one snapshot: the rows of the engine's dumps, Newton's third law, the
plate's torque, the walls' support, the fabric and the stress tensors. The statistics over a
run's snapshots (distributions, tails, strong network, the fiber bundle comparison) are in
:mod:`couette_dem.analysis.contacts.statistics`.

Input: the snapshots of the contact dumps written by ``liggghts_inputs/contacts.in`` and
``wall_contacts.in`` (read with :func:`couette_dem.engine.dumps.iter_snapshots`), turned into
:class:`PairContacts` / :class:`WallContacts`. Every function here is pure (arrays in, arrays
or dicts out); SI units throughout: m, N, N m, m3, Pa.

What the engine writes (LIGGGHTS 3.8 ``compute pair/gran/local pos id force torque delta``,
verified against per-atom dumps): one row per touching pair, each pair once; the centres of
both atoms; their ids; the force on atom 1 (atom 2 receives its opposite: the per-atom forces
are rebuilt from the rows to round-off); the torque on atom 1 about its centre,
``T = (c - x1) x F_t`` with the contact point ``c = x1 - (r1 - delta/2) n`` (``n`` the unit
vector from atom 2 to atom 1); atom 2 receives ``(r2 - delta/2) / (r1 - delta/2) T``. The
engine evaluates the rows again when it dumps them, from the positions and the velocities at
the end of the step: the damping part of each force differs from the one integrated in that
step (whose velocities were half a step older). A snapshot taken at the setup of a run (before
its first step) has no such difference.

Conventions
-----------
* ``normal_force`` ``f = F . n`` (N), positive when the contact pushes the atoms apart; the few
  negative values are contacts where velocity damping exceeds the elastic repulsion. The force
  statistics use ``f > 0``.
* Force distributions are of ``x = f / <f>``, ``<f>`` the mean of the snapshot the contact
  belongs to (then pooled over snapshots).
* Cylindrical components (r, theta, z) are taken at each contact's own azimuth (the midpoint of
  the two centres), so that tensors averaged around the annulus keep their meaning.
* Stress: Love-Weber, compression positive: ``sigma_ij = (1/V) sum_c l_i f_j``, ``l = x1 - x2``
  the branch vector and ``f`` the force on atom 1; for a wall contact ``l`` is the particle
  centre minus the contact point. The first index is the direction of the plane's normal:
  ``sigma_z,theta`` is the shear traction on horizontal planes, the one that carries the
  plate's torque. Gravity and velocity fluctuations (the kinetic stress) are not included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.common.errors import InputDataError, ReadError

if TYPE_CHECKING:  # annotations only: the compiled dump reader is loaded when a run is read
    from couette_dem.engine.dumps import Snapshot

#: columns of a pair-contact snapshot (dump of ``pos id force torque delta``), in order
PAIR_COLUMNS = (
    "x1",
    "y1",
    "z1",
    "x2",
    "y2",
    "z2",
    "id1",
    "id2",
    "periodic",
    "fx",
    "fy",
    "fz",
    "tx",
    "ty",
    "tz",
    "overlap",
)
#: columns of a wall-contact snapshot (same keywords, ``compute wall/gran/local``)
WALL_COLUMNS = (
    "cx",
    "cy",
    "cz",
    "x",
    "y",
    "z",
    "mesh",
    "triangle",
    "id",
    "fx",
    "fy",
    "fz",
    "tx",
    "ty",
    "tz",
    "overlap",
)
#: units of the arrays of :class:`PairContacts` and :class:`WallContacts`
UNITS = {
    "x1": "m",
    "x2": "m",
    "point": "m",
    "centre": "m",
    "id1": "-",
    "id2": "-",
    "id": "-",
    "mesh": "-",
    "triangle": "-",
    "force": "N",
    "torque": "N m",
    "overlap": "m",
}


def _check_layout(snapshot, expected, what):
    cols = tuple(snapshot.columns)
    if snapshot.kind != "entries":
        raise ReadError(
            f"step {snapshot.step}: a {what} snapshot is a dump local (ITEM: ENTRIES), "
            f"this one is of kind {snapshot.kind!r}"
        )
    if cols == expected:
        return
    # dump local of a compute names its columns c_ID[1] ... c_ID[k]
    if len(cols) == len(expected) and cols[0].startswith("c_") and cols[0].endswith("[1]"):
        ident = cols[0][2:-3]
        if cols == tuple(f"c_{ident}[{k}]" for k in range(1, len(expected) + 1)):
            return
    raise ReadError(
        f"step {snapshot.step}: a {what} snapshot must have the {len(expected)} columns of "
        f"'pos id force torque delta' ({' '.join(expected)}), found {len(cols)}: "
        f"{' '.join(cols[:20])}"
    )


@dataclass(frozen=True, eq=False)
class PairContacts:
    """The particle-particle contacts of one snapshot.

    Attributes
    ----------
    step : int
    x1, x2 : ndarray (n, 3)
        Centres of atom 1 and atom 2 (m).
    id1, id2 : ndarray of int64 (n,)
        Their atom ids.
    force : ndarray (n, 3)
        Contact force on atom 1 (N); atom 2 receives ``-force``.
    torque : ndarray (n, 3)
        Torque of the contact on atom 1 about its centre (N m).
    overlap : ndarray (n,)
        ``r1 + r2 - |x1 - x2|`` (m).
    """

    step: int
    x1: np.ndarray
    x2: np.ndarray
    id1: np.ndarray
    id2: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    overlap: np.ndarray

    def __len__(self) -> int:
        return int(self.id1.size)

    @property
    def branch(self) -> np.ndarray:
        """``x1 - x2`` (m)."""
        return self.x1 - self.x2

    @property
    def distance(self) -> np.ndarray:
        """Centre distance (m)."""
        return np.linalg.norm(self.branch, axis=1)

    @property
    def normal(self) -> np.ndarray:
        """Unit vector from atom 2 to atom 1."""
        b = self.branch
        return b / np.linalg.norm(b, axis=1)[:, None]

    @property
    def normal_force(self) -> np.ndarray:
        """``F . n`` (N), > 0 for a repulsive contact."""
        return np.einsum("ij,ij->i", self.force, self.normal)

    @property
    def tangential_force(self) -> np.ndarray:
        """``F - (F . n) n`` (N)."""
        n = self.normal
        return self.force - np.einsum("ij,ij->i", self.force, n)[:, None] * n

    @property
    def midpoint(self) -> np.ndarray:
        """Midpoint of the two centres (m)."""
        return 0.5 * (self.x1 + self.x2)

    def select(self, mask: ArrayLike) -> PairContacts:
        """The contacts where ``mask`` is true."""
        return PairContacts(self.step, *(getattr(self, f.name)[mask] for f in fields(self)[1:]))


@dataclass(frozen=True, eq=False)
class WallContacts:
    """The particle-wall contacts of one snapshot (mesh walls).

    Attributes
    ----------
    step : int
    point : ndarray (n, 3)
        Contact point on the wall (m).
    centre : ndarray (n, 3)
        Centre of the particle (m).
    mesh, triangle, id : ndarray of int64 (n,)
        Mesh index in the wall fix (from 0), triangle index in its file, particle id.
    force : ndarray (n, 3)
        Force of the wall on the particle (N).
    torque : ndarray (n, 3)
        Torque of the wall on the particle about its centre (N m).
    overlap : ndarray (n,)
        Overlap with the wall (m).
    """

    step: int
    point: np.ndarray
    centre: np.ndarray
    mesh: np.ndarray
    triangle: np.ndarray
    id: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    overlap: np.ndarray

    def __len__(self) -> int:
        return int(self.id.size)

    @property
    def normal(self) -> np.ndarray:
        """Unit vector from the contact point to the particle centre."""
        b = self.centre - self.point
        return b / np.linalg.norm(b, axis=1)[:, None]

    @property
    def normal_force(self) -> np.ndarray:
        """``F . n`` (N), > 0 when the wall pushes the particle away."""
        return np.einsum("ij,ij->i", self.force, self.normal)

    def select(self, mask: ArrayLike) -> WallContacts:
        """The contacts where ``mask`` is true."""
        return WallContacts(self.step, *(getattr(self, f.name)[mask] for f in fields(self)[1:]))


def _ids(column, where):
    ids = np.rint(column)
    if column.size and (np.any(ids != column) or np.any(ids < 0) or np.any(ids > 2**53)):
        raise ReadError(
            f"{where}: ids that are not integers (the dump must write them with a float "
            "format such as %.17g, never %d or a 6-digit %g)"
        )
    return ids.astype(np.int64)


def pair_contacts(snapshot: Snapshot) -> PairContacts:
    """:class:`PairContacts` of a snapshot of ``contacts.dump``.

    Raises
    ------
    ReadError
        If the snapshot does not have the 16 columns of :data:`PAIR_COLUMNS`, or its ids are
        not integers.
    """
    _check_layout(snapshot, PAIR_COLUMNS, "pair-contact")
    d = snapshot.data
    where = f"pair contacts of step {snapshot.step}"
    return PairContacts(
        step=int(snapshot.step),
        x1=d[:, 0:3],
        x2=d[:, 3:6],
        id1=_ids(d[:, 6], where),
        id2=_ids(d[:, 7], where),
        force=d[:, 9:12],
        torque=d[:, 12:15],
        overlap=d[:, 15],
    )


def wall_contacts(snapshot: Snapshot) -> WallContacts:
    """:class:`WallContacts` of a snapshot of ``wall_contacts.dump``.

    Raises
    ------
    ReadError
        As :func:`pair_contacts`, for :data:`WALL_COLUMNS`.
    """
    _check_layout(snapshot, WALL_COLUMNS, "wall-contact")
    d = snapshot.data
    where = f"wall contacts of step {snapshot.step}"
    return WallContacts(
        step=int(snapshot.step),
        point=d[:, 0:3],
        centre=d[:, 3:6],
        mesh=_ids(d[:, 6], where),
        triangle=_ids(d[:, 7], where),
        id=_ids(d[:, 8], where),
        force=d[:, 9:12],
        torque=d[:, 12:15],
        overlap=d[:, 15],
    )


# ------------------------------------------------------------------------ conservation checks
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


# ---------------------------------------------------------------------------- tensors
def cylindrical_basis(points: np.ndarray) -> np.ndarray:
    """Rows e_r, e_theta, e_z at each point's azimuth: ndarray (n, 3, 3)."""
    phi = np.arctan2(points[:, 1], points[:, 0])
    c, s = np.cos(phi), np.sin(phi)
    q = np.zeros((points.shape[0], 3, 3))
    q[:, 0, 0], q[:, 0, 1] = c, s
    q[:, 1, 0], q[:, 1, 1] = -s, c
    q[:, 2, 2] = 1.0
    return q


def to_cylindrical(vectors: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Components (r, theta, z) of Cartesian ``vectors`` at the azimuths of ``points``."""
    return np.einsum("nij,nj->ni", cylindrical_basis(points), vectors)


#: how :func:`fabric` turns the eigenvalues into one anisotropy
FABRIC_CONVENTION = "3D: a = (5/2) (l1 - l3), P(n) = [1 + a (3 cos^2 chi - 1)] / (4 pi)"


def fabric(normals: ArrayLike, points: ArrayLike | None = None) -> dict:
    """Fabric tensor ``<n_i n_j>`` of unit contact normals, its anisotropy and major direction.

    The anisotropy is the 3D one (:data:`FABRIC_CONVENTION`): for normals distributed as
    ``P(n) = [1 + a (3 cos^2 chi - 1)] / (4 pi)`` about an axis (``chi`` the angle from it;
    ``-1/2 <= a <= 1``), ``<cos^2 chi> = 1/3 + 4a/15`` and the other two eigenvalues are
    ``1/3 - 2a/15``: ``a = (5/2) (l1 - l3)`` exactly. With ``1 + a' P2(cos chi)`` (Legendre)
    instead, ``a' = 5 (l1 - l3)``; the 2D ``2 (l1 - l2)`` (of ``1 + a cos 2 theta``) is not a 3D
    measure. For ``a < 0`` it gives ``|a|``, the major direction then normal to the axis.
    Isotropic normals give 0, parallel ones 5/2.

    Parameters
    ----------
    normals : ndarray (n, 3)
        Unit normals (their sign does not matter).
    points : ndarray (n, 3), optional
        Contact positions (m): if given, the tensor is in cylindrical components (r, theta, z)
        at each contact's azimuth; otherwise Cartesian.

    Returns
    -------
    dict
        ``tensor`` (3x3, trace 1), ``eigenvalues`` (descending), ``anisotropy``
        ``(5/2) (l1 - l3) / (l1 + l2 + l3)`` (dimensionless), ``anisotropy_convention``,
        ``direction`` (unit eigenvector of l1, sign chosen with a non-negative z component),
        ``angle_from_vertical_deg``, ``components`` ("r theta z" or "x y z"), ``n``.
    """
    n = np.asarray(normals, dtype=float)
    if n.shape[0] == 0:
        raise InputDataError("fabric: no contacts")
    if points is not None:
        n = to_cylindrical(n, np.asarray(points, dtype=float))
    tensor = n.T @ n / n.shape[0]
    vals, vecs = np.linalg.eigh(tensor)
    order = np.argsort(vals)[::-1]
    vals, vecs = vals[order], vecs[:, order]
    major = vecs[:, 0]
    if major[2] < 0 or (major[2] == 0 and major[np.argmax(np.abs(major))] < 0):
        major = -major
    return {
        "tensor": tensor.tolist(),
        "eigenvalues": vals.tolist(),
        "anisotropy": float(2.5 * (vals[0] - vals[2]) / vals.sum()),
        "anisotropy_convention": FABRIC_CONVENTION,
        "direction": major.tolist(),
        "angle_from_vertical_deg": float(np.degrees(np.arccos(min(1.0, abs(major[2]))))),
        "components": "r theta z" if points is not None else "x y z",
        "n": int(n.shape[0]),
    }


def annulus_volume(inner_radius: float, outer_radius: float, z_low: float, z_high: float) -> float:
    """Volume of the annular slab between two heights (m3)."""
    return math.pi * (outer_radius**2 - inner_radius**2) * (z_high - z_low)


def contact_stress(branches: ArrayLike, forces: ArrayLike, points: np.ndarray, volume: float) -> dict:
    """Love-Weber stress ``(1/V) sum_c l_i f_j`` in cylindrical components (Pa).

    Parameters
    ----------
    branches : ndarray (n, 3)
        Branch vectors (m): ``x1 - x2`` of a pair; particle centre minus contact point for a
        wall contact.
    forces : ndarray (n, 3)
        Force on the body at the tip of the branch vector (atom 1; the particle) (N).
    points : ndarray (n, 3)
        Where each contact is (its azimuth sets the cylindrical basis) (m).
    volume : float
        Control volume (m3).

    Returns
    -------
    dict
        ``tensor`` (3x3 in r, theta, z; compression positive; first index the plane's
        normal), ``shear_to_normal`` ``sigma_z,theta / sigma_zz`` (negative under a plate
        turning towards +theta, which drags the grains below it that way),
        ``symmetric_shear_to_normal`` (with the mean of sigma_z,theta and
        sigma_theta,z), ``pressure`` (trace / 3), ``volume``, ``n``.
    """
    if volume <= 0:
        raise InputDataError(f"contact stress: control volume {volume!r} m3 must be > 0")
    l_c = to_cylindrical(np.asarray(branches, dtype=float), points)
    f_c = to_cylindrical(np.asarray(forces, dtype=float), points)
    s = l_c.T @ f_c / volume
    szz = s[2, 2]
    return {
        "tensor": s.tolist(),
        "shear_to_normal": float(s[2, 1] / szz) if szz != 0 else math.nan,
        "symmetric_shear_to_normal": float(0.5 * (s[2, 1] + s[1, 2]) / szz) if szz != 0 else math.nan,
        "pressure": float(np.trace(s) / 3),
        "volume": float(volume),
        "n": int(l_c.shape[0]),
    }
