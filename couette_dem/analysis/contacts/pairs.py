"""Contact forces of one snapshot: the rows of the engine's dumps, read into
:class:`PairContacts` / :class:`WallContacts`, and the conventions of the whole subpackage.
Newton's third law on the rows, the plate's torque and the walls' support are in
:mod:`couette_dem.analysis.contacts.balance`; the fabric and the stress tensors in
:mod:`couette_dem.analysis.contacts.tensors`; the statistics over a run's snapshots in
:mod:`couette_dem.analysis.contacts.distribution` (distributions, tails, the fiber bundle
comparison), :mod:`couette_dem.analysis.contacts.network` (strong network) and
:mod:`couette_dem.analysis.contacts.statistics` (a whole run).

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

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.common.errors import ReadError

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
