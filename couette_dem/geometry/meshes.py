"""Triangulated walls of the channel (:func:`cylinder_mesh`, :func:`annulus_mesh`) and their STL
files (:func:`write_wall_meshes`). Lengths in m."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def cylinder_mesh(radius: float, z_lo: float, z_hi: float, n_segments: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """Triangulated open cylinder about z: (points (m), triangles) for meshio."""
    phi = 2 * math.pi * np.arange(n_segments) / n_segments
    ring = np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])
    pts = np.vstack(
        [np.column_stack([ring, np.full(n_segments, z_lo)]), np.column_stack([ring, np.full(n_segments, z_hi)])]
    )
    i = np.arange(n_segments)
    j = (i + 1) % n_segments
    tris = np.vstack([np.column_stack([i, j, i + n_segments]), np.column_stack([j, j + n_segments, i + n_segments])])
    return pts, tris


def annulus_mesh(
    inner_radius: float, outer_radius: float, z: float, n_segments: int = 96
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulated flat annulus at height z: (points (m), triangles) for meshio."""
    phi = 2 * math.pi * np.arange(n_segments) / n_segments
    inner = np.column_stack([inner_radius * np.cos(phi), inner_radius * np.sin(phi), np.full(n_segments, z)])
    outer = np.column_stack([outer_radius * np.cos(phi), outer_radius * np.sin(phi), np.full(n_segments, z)])
    pts = np.vstack([inner, outer])
    i = np.arange(n_segments)
    j = (i + 1) % n_segments
    tris = np.vstack([np.column_stack([i, j, i + n_segments]), np.column_stack([j, j + n_segments, i + n_segments])])
    return pts, tris


def write_wall_meshes(
    folder: Path, inner_radius: float, outer_radius: float, height: float, n_segments: int = 96
) -> dict[str, Path]:
    """Write the channel's inner wall, outer wall and floor as STL files (via meshio).

    Returns
    -------
    dict
        name ('inner', 'outer', 'floor') -> path of the STL file written.
    """
    import meshio

    paths = {}
    parts = {
        "inner": cylinder_mesh(inner_radius, 0.0, height, n_segments),
        "outer": cylinder_mesh(outer_radius, 0.0, height, n_segments),
        "floor": annulus_mesh(inner_radius, outer_radius, 0.0, n_segments),
    }
    for name, (pts, tris) in parts.items():
        path = folder / f"wall_{name}.stl"
        meshio.write(path, meshio.Mesh(pts, [("triangle", tris)]), file_format="stl", binary=False)
        paths[name] = path
    return paths
