"""The force network of a run's snapshots: the strong network (``f > <f>``) and its shares of
the normal force, of the shear stress and of the pressure; its chains (clusters of strong
contacts, :func:`count_strong_chains`); the fabric of all, strong and weak
contacts; the contact stress tensor averaged over snapshots; the band (a height range per
snapshot) whose contacts are analysed apart.

Radjai et al. (PRL 80, 61, 1998) split the contacts at the mean normal force: the strong
contacts (~0.4 of them) carry ~0.7 of the force sum and nearly all the deviatoric (shear)
stress. The stress is the Love-Weber tensor of :func:`couette_dem.analysis.contacts.tensors.contact_stress`
(``sigma_ij = (1/V) sum_c l_i f_j``, cylindrical components r, theta, z, compression positive,
first index the plane's normal); a subset's share of ``sigma_z,theta`` (the shear traction on
horizontal planes, the one that carries the plate's torque) or of the pressure (trace / 3) is
its own sum over the sum of all pair contacts in the same volume. Wall contacts, not split
into strong and weak, are left out of both. SI units: m, N, m3, Pa.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.analysis.contacts.pairs import PairContacts, WallContacts
from couette_dem.analysis.contacts.tensors import contact_stress, fabric

#: thickness of the band under the plate when no measured shear band is given, grain diameters
BAND_DIAMETERS = 2.0


def strong_network(f: ArrayLike) -> dict:
    """Strong contacts (``f > <f>``): their fraction and their share of the normal-force sum.

    Reference (Radjai et al. 1998): ~0.4 of the contacts carry ~0.7 of the force. Their share
    of the stress is :func:`strong_stress_shares`.

    Parameters
    ----------
    f : array_like
        Normal forces (N) of one snapshot (values <= 0 are left out).

    Returns
    -------
    dict
        ``fraction`` (of the contacts with ``f > 0``), ``force_share`` (of the sum of the
        positive normal forces), ``mean_force`` (N), ``n``.
    """
    f = np.asarray(f, dtype=float)
    f = f[f > 0]
    if f.size == 0:
        return {"fraction": math.nan, "force_share": math.nan, "mean_force": math.nan, "n": 0}
    strong = f > f.mean()
    return {
        "fraction": float(strong.mean()),
        "force_share": float(f[strong].sum() / f.sum()),
        "mean_force": float(f.mean()),
        "n": int(f.size),
    }


def strong_mask(pairs: PairContacts) -> np.ndarray:
    """The strong contacts of a snapshot: normal force above the mean of the positive ones."""
    f = pairs.normal_force
    positive = f > 0
    return positive & (f > f[positive].mean()) if positive.any() else np.zeros(f.size, bool)


def count_strong_chains(id1: ArrayLike, id2: ArrayLike, f: ArrayLike, *, min_contacts: int = 2) -> dict:
    """The strong force chains of one snapshot: connected clusters of strong contacts.

    A contact is strong when its normal force exceeds the mean of the positive ones
    (:func:`strong_network`); grains joined by strong contacts form a cluster (connected
    components of the graph whose vertices are atom ids and whose edges are the strong
    contacts, :func:`scipy.sparse.csgraph.connected_components`). A cluster of at least
    ``min_contacts`` strong contacts counts as a chain: the number to set beside the fibers of a
    bundle (:func:`couette_dem.analysis.yield_fbm.compare_yield_with_rfbm`).

    Parameters
    ----------
    id1, id2 : array_like of int
        Atom ids of each contact (``PairContacts.id1``, ``.id2``).
    f : array_like
        Normal forces (N; ``PairContacts.normal_force``), values <= 0 are never strong.
    min_contacts : int
        Strong contacts a cluster needs to count as a chain (2: at least three grains in a row).

    Returns
    -------
    dict
        ``chains`` (clusters of >= ``min_contacts`` strong contacts), ``clusters`` (all of them,
        single strong contacts included), ``strong_contacts``, ``largest`` (strong contacts in
        the largest cluster), ``chain_contacts`` (strong contacts in chains), ``min_contacts``.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    f = np.asarray(f, dtype=float).ravel()
    a, b = np.asarray(id1).ravel(), np.asarray(id2).ravel()
    positive = f > 0
    strong = positive & (f > f[positive].mean()) if positive.any() else np.zeros(f.size, bool)
    empty = {"chains": 0, "clusters": 0, "strong_contacts": 0, "largest": 0, "chain_contacts": 0}
    if not strong.any():
        return {**empty, "min_contacts": int(min_contacts)}
    ids, inverse = np.unique(np.concatenate([a[strong], b[strong]]), return_inverse=True)
    k = int(strong.sum())
    u, v = inverse[:k], inverse[k:]
    graph = coo_matrix((np.ones(k), (u, v)), shape=(ids.size, ids.size))
    _, label = connected_components(graph, directed=False)
    per_cluster = np.bincount(label[u])  # strong contacts of each cluster (every one has one)
    chains = per_cluster >= min_contacts
    return {
        "chains": int(chains.sum()),
        "clusters": int(per_cluster.size),
        "strong_contacts": k,
        "largest": int(per_cluster.max()),
        "chain_contacts": int(per_cluster[chains].sum()),
        "min_contacts": int(min_contacts),
    }


def strong_chains(pairs: PairContacts, *, min_contacts: int = 2) -> dict:
    """:func:`count_strong_chains` of a snapshot's pair contacts."""
    return count_strong_chains(pairs.id1, pairs.id2, pairs.normal_force, min_contacts=min_contacts)


def _shares(strong: np.ndarray, total: np.ndarray) -> dict:
    """Shares of sigma_z,theta and of the trace of ``strong`` in ``total`` (3x3 tensors)."""
    shear, trace = total[2, 1], np.trace(total)
    return {
        "shear_stress_share": float(strong[2, 1] / shear) if shear != 0 else math.nan,
        "pressure_share": float(np.trace(strong) / trace) if trace != 0 else math.nan,
    }


def strong_stress_shares(pairs: PairContacts, volume: float) -> dict:
    """The strong network's share of the shear stress and of the pressure of one snapshot.

    Parameters
    ----------
    pairs : PairContacts
        The pair contacts of one snapshot (tensile rows, ``f <= 0``, are weak).
    volume : float
        Control volume (m3); the shares do not depend on it.

    Returns
    -------
    dict
        ``fraction`` and ``force_share`` (:func:`strong_network`), ``shear_stress_share``
        (``sigma_z,theta`` of the strong contacts over that of all pair contacts),
        ``pressure_share`` (the same for the trace: ``sum |l| f_n``, so it equals the force
        share when all branch vectors have one length), ``tensor`` and ``strong_tensor`` (Pa,
        r theta z).
    """
    strong = strong_mask(pairs)
    total = np.array(contact_stress(pairs.branch, pairs.force, pairs.midpoint, volume)["tensor"])
    part = np.zeros((3, 3))
    if strong.any():
        s = pairs.select(strong)
        part = np.array(contact_stress(s.branch, s.force, s.midpoint, volume)["tensor"])
    net = strong_network(pairs.normal_force)
    return {
        "fraction": net["fraction"],
        "force_share": net["force_share"],
        **_shares(part, total),
        "tensor": total.tolist(),
        "strong_tensor": part.tolist(),
    }


def _fabrics(pair_sets: Sequence[PairContacts]) -> dict:
    """Fabric of the pooled contacts with ``f > 0``, all, strong and weak, in r theta z."""
    normal_sets, point_sets, strong_sets = [], [], []
    for p in pair_sets:
        keep = p.normal_force > 0
        normal_sets.append(p.normal[keep])
        point_sets.append(p.midpoint[keep])
        strong_sets.append(strong_mask(p)[keep])
    normals = np.concatenate(normal_sets) if normal_sets else np.zeros((0, 3))
    points = np.concatenate(point_sets) if point_sets else np.zeros((0, 3))
    is_strong = np.concatenate(strong_sets) if strong_sets else np.zeros(0, bool)
    fab = {}
    for name, sel in (("all", np.ones(len(normals), bool)), ("strong", is_strong), ("weak", ~is_strong)):
        fab[name] = fabric(normals[sel], points[sel]) if sel.any() else None
    keys = ("anisotropy", "anisotropy_convention", "direction", "angle_from_vertical_deg", "tensor")
    return {
        **{k: fab["all"][k] if fab["all"] else None for k in keys},
        "components": "r theta z",
        "strong": fab["strong"],
        "weak": fab["weak"],
    }


def _snapshot_stress(p: PairContacts, w: WallContacts | None, volume: float) -> np.ndarray:
    """Love-Weber tensor (Pa) of one snapshot's pair and wall contacts."""
    branches, fs, pts = [p.branch], [p.force], [p.midpoint]
    if w is not None and len(w):
        branches.append(w.centre - w.point)
        fs.append(w.force)
        pts.append(0.5 * (w.centre + w.point))
    return np.array(contact_stress(np.concatenate(branches), np.concatenate(fs), np.concatenate(pts), volume)["tensor"])


def _mean_std(values: list[float]) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return (float(a.mean()) if a.size else math.nan, float(a.std(ddof=1)) if a.size > 1 else math.nan)


def network_measures(
    pair_sets: Sequence[PairContacts], wall_sets: Sequence[WallContacts | None], volumes: Sequence[float]
) -> dict:
    """Strong network, fabric and stress of a list of (selected) snapshots.

    Parameters
    ----------
    pair_sets, wall_sets : sequences
        The pair and wall contacts (or None) of each snapshot.
    volumes : sequence of float
        The control volume of each snapshot (m3).

    Returns
    -------
    dict
        ``n_contacts_mean``; ``strong_fraction`` and ``strong_force_share`` (means over the
        snapshots, with ``_std``); ``strong_shear_stress_share`` and
        ``strong_pressure_share`` (of the snapshot-mean tensors: the strong contacts' over all
        pair contacts'); ``fabric`` {anisotropy, anisotropy_convention, direction, strong,
        weak, ...}; ``stress`` {tensor (Pa, with the wall contacts), shear_to_normal,
        symmetric_shear_to_normal, shear_to_normal_snapshots, pressure (Pa), volume_mean (m3)}.
    """
    nets = [strong_network(p.normal_force) for p in pair_sets if np.any(p.normal_force > 0)]
    frac, frac_std = _mean_std([s["fraction"] for s in nets])
    share, share_std = _mean_std([s["force_share"] for s in nets])
    parts = [strong_stress_shares(p, v) for p, v in zip(pair_sets, volumes) if len(p)]
    pair_mean = np.mean([q["tensor"] for q in parts], axis=0) if parts else np.zeros((3, 3))
    strong_mean = np.mean([q["strong_tensor"] for q in parts], axis=0) if parts else np.zeros((3, 3))
    tensors = [_snapshot_stress(p, w, v) for p, w, v in zip(pair_sets, wall_sets, volumes)]
    s = np.mean(tensors, axis=0) if tensors else np.full((3, 3), np.nan)
    stress = {
        "tensor": s.tolist(),
        "units": "Pa; components r, theta, z; compression positive",
        "shear_to_normal": float(s[2, 1] / s[2, 2]),
        "symmetric_shear_to_normal": float(0.5 * (s[2, 1] + s[1, 2]) / s[2, 2]),
        "shear_to_normal_snapshots": [float(t[2, 1] / t[2, 2]) for t in tensors],
        "pressure": float(np.trace(s) / 3),
        "volume_mean": float(np.mean(volumes)) if len(volumes) else math.nan,
    }
    shares = _shares(strong_mean, pair_mean)
    return {
        "n_contacts_mean": float(np.mean([len(p) for p in pair_sets])) if pair_sets else 0.0,
        "strong_fraction": frac,
        "strong_fraction_std": frac_std,
        "strong_force_share": share,
        "strong_force_share_std": share_std,
        "strong_shear_stress_share": shares["shear_stress_share"],
        "strong_pressure_share": shares["pressure_share"],
        "strong_stress_note": "shares of the pair contacts' sigma_z,theta and trace (wall contacts left out); "
        "strong: f > <f> of the snapshot",
        "fabric": _fabrics(pair_sets),
        "stress": stress,
    }


# ----------------------------------------------------------------- where: the band
def band_ranges(
    tops: Sequence[float], diameter: float, band: float | None = None, shear_band: dict | None = None
) -> tuple[list[tuple[float, float]], str, str]:
    """Height range (m) of the band of each snapshot, and where it comes from.

    Parameters
    ----------
    tops : sequence of float
        The plate's bead centres of each snapshot (m).
    diameter : float
        Grain diameter (m).
    band : float, optional
        A given thickness under the plate (m): first choice.
    shear_band : dict, optional
        ``z10``, ``z90`` (m from the floor plane) of the measured velocity profile, where the
        grains' velocity over the plate's falls to 0.1 and 0.9 of its value at the plate
        (:func:`couette_dem.analysis.bed.profile.shear_band`): [z10, z90] in every snapshot.

    Returns
    -------
    (ranges, source, note)
        ``[(low, high), ...]`` (m), ``source`` "given", "profile" or "fixed", and a sentence.
    """
    if band is not None:
        return ([(top - float(band), top) for top in tops], "given", "a given thickness under the plate's bead centres")
    z10, z90 = (shear_band or {}).get("z10"), (shear_band or {}).get("z90")
    if z10 is not None and z90 is not None and z90 > z10:
        return (
            [(float(z10), float(z90))] * len(tops),
            "profile",
            "z10 to z90 of the grains' velocity profile (particle snapshots)",
        )
    why = "no particle snapshots" if shear_band is None else "the velocity profile has no band"
    thickness = BAND_DIAMETERS * diameter
    return (
        [(top - thickness, top) for top in tops],
        "fixed",
        f"{BAND_DIAMETERS:g} grain diameters under the plate's bead centres ({why})",
    )


def in_band(
    pairs: Sequence[PairContacts], walls: Sequence[WallContacts | None], ranges: Sequence[tuple[float, float]]
) -> tuple[list[PairContacts], list[WallContacts | None]]:
    """The contacts of each snapshot whose midpoint (pairs: of the two centres; walls: of the
    centre and the contact point) lies in the snapshot's (low, high) height range (m)."""
    band_pairs: list[PairContacts] = []
    band_walls: list[WallContacts | None] = []
    for p, w, (lo, hi) in zip(pairs, walls, ranges):
        z = p.midpoint[:, 2]
        band_pairs.append(p.select((z >= lo) & (z <= hi)))
        if w is not None:
            zw = 0.5 * (w.centre[:, 2] + w.point[:, 2])
            band_walls.append(w.select((zw >= lo) & (zw <= hi)))
        else:
            band_walls.append(None)
    return band_pairs, band_walls
