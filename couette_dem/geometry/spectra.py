"""Periodicity in theta of a layer: the angular spectrum of its bead density
(:func:`angular_density_spectrum`) and of the surface a grain slides on
(:func:`angular_roughness_spectrum`)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree


def angular_density_spectrum(xy: np.ndarray, n_bins: int, weights: ArrayLike | None = None) -> np.ndarray:
    """Power of the Fourier modes in theta of the bead density, normalised to 1 for random angles.

    The beads' angles are binned into ``n_bins`` equal bins; P_k = |sum_j (h_j - mean h)
    exp(-2 pi i j k / n_bins)|^2 / sum_i w_i^2 for k = 0 .. n_bins // 2, with h_j the (weighted)
    count of bin j. For independent uniform angles P_k averages 1 (an exponential variable) for
    every k >= 1; a layer periodic in theta with n beads per turn shows P_n of order n^2 / N. The
    bins average the modes near n_bins / 2 down (a sinc).

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Bead centres (m).
    n_bins : int
        Number of angular bins (even).
    weights : ndarray, shape (n,), optional
        Weight of each bead (default 1).

    Returns
    -------
    ndarray, shape (n_bins // 2 + 1,)
        P_k; P_0 = 0.
    """
    w = np.ones(len(xy)) if weights is None else np.asarray(weights, dtype=float)
    theta = np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * math.pi)
    h, _ = np.histogram(theta, bins=n_bins, range=(0.0, 2 * math.pi), weights=w)
    power = np.abs(np.fft.rfft(h - h.mean())) ** 2 / np.sum(w**2)
    power[0] = 0.0
    return power


def angular_roughness_spectrum(
    xy: np.ndarray,
    inner_radius: float,
    outer_radius: float,
    bead_diameter: float,
    grain_diameter: float | None = None,
    n_bins: int = 128,
    spacing: float | None = None,
) -> np.ndarray:
    """Power of the Fourier modes in theta of the surface a grain slides on, relative to its
    median mode (the noise floor).

    A grain of radius R in contact with the layer at plane position p has its centre at height
    z(p) = sqrt((a + R)^2 - f(p)^2) from the plane of bead centres (f(p): distance to the nearest
    bead; z = 0 where the grain would pass). z is sampled on circles every ``spacing`` between
    ``inner_radius`` and ``outer_radius``, averaged into ``n_bins`` angular bins per circle; the
    power of each circle's profile is summed over the circles and divided by its median over
    k >= 1. Rings of different bead counts n_k drifting in and out of registry make the surface
    repeat n_{k+1} - n_k times a turn: a peak at that k, which a random layer does not have (ring
    layers also show their combs n_k aliased by the binning, at |n_k - m n_bins|).

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Bead centres (m).
    inner_radius, outer_radius : float
        Radii sampled (m), e.g. the band of bead centres.
    bead_diameter : float
        Bead diameter 2 a (m).
    grain_diameter : float, optional
        Grain diameter 2 R (m); default ``bead_diameter``.
    n_bins : int
        Angular bins per circle (even).
    spacing : float, optional
        Sampling step along and across the circles (m); default a quarter bead diameter.

    Returns
    -------
    ndarray, shape (n_bins // 2 + 1,)
        Power of mode k over the median power of modes 1 .. n_bins // 2; entry 0 is 0.
    """
    a = bead_diameter / 2
    R = a if grain_diameter is None else grain_diameter / 2
    step = 0.25 * bead_diameter if spacing is None else spacing
    tree = cKDTree(xy)
    n_circles = max(2, int(round((outer_radius - inner_radius) / step)) + 1)
    radii = np.linspace(inner_radius, outer_radius, n_circles)
    power = np.zeros(n_bins // 2 + 1)
    for radius in radii:
        per_bin = max(1, int(math.ceil(2 * math.pi * radius / step / n_bins)))
        phi = (np.arange(per_bin * n_bins) + 0.5) * 2 * math.pi / (per_bin * n_bins)
        f, _ = tree.query(np.column_stack([radius * np.cos(phi), radius * np.sin(phi)]))
        z = np.sqrt(np.clip((a + R) ** 2 - f**2, 0.0, None)).reshape(n_bins, per_bin).mean(axis=1)
        power += np.abs(np.fft.rfft(z - z.mean())) ** 2
    power[0] = 0.0
    return power / np.median(power[1:])
