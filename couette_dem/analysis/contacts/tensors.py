"""Tensors of contact sets: the cylindrical basis (r, theta, z) at each contact's azimuth, the
fabric tensor of the contact normals and its anisotropy, the annular control volume and the
Love-Weber stress tensor. The conventions (components at each contact's own azimuth; stress
compression positive, first index the plane's normal) are stated in
:mod:`couette_dem.analysis.contacts.pairs`. SI units: m, N, m3, Pa.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.common.errors import InputDataError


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
