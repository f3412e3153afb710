"""VTK files of a run's particle snapshots for ParaView: one point cloud per snapshot (``.vtu``)
and the collection that orders them in time (``.pvd``)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from couette_dem.analysis.bed import accumulator

if TYPE_CHECKING:  # annotations only: the compiled dump reader is loaded when a run is read
    from couette_dem.engine.dumps import Snapshot


def write_vtk_snapshot(snapshot: Snapshot, path: str | Path) -> Path:
    """Write one snapshot as a VTK point cloud (``.vtu``, one vertex cell per atom) with point
    data ``radius`` (m), ``type``, ``id`` (when present) and ``velocity`` (m/s, 3 components),
    for ParaView; returns the path."""
    import meshio

    cols = accumulator.snapshot_columns(snapshot)
    pts = np.column_stack([cols["x"], cols["y"], cols["z"]])
    data = {
        "radius": cols["radius"],
        "type": np.rint(cols["type"]).astype(np.int32),
        "velocity": np.column_stack([cols["vx"], cols["vy"], cols["vz"]]),
    }
    try:
        data["id"] = np.rint(np.asarray(snapshot["id"], float)).astype(np.int64)
    except (KeyError, IndexError, ValueError):
        pass
    cells = [("vertex", np.arange(len(pts)).reshape(-1, 1))]
    meshio.write(str(path), meshio.Mesh(pts, cells, point_data=data), binary=True)
    return Path(path)


def write_pvd(entries: Iterable[tuple[int, str | Path]], path: str | Path) -> Path:
    """Write a ParaView collection ``.pvd`` of (step, file) pairs (files relative to it)."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "<Collection>",
    ]
    lines += [f'  <DataSet timestep="{step}" part="0" file="{Path(f).name}"/>' for step, f in entries]
    lines += ["</Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))
    return Path(path)


class SnapshotSeries:
    """Writes each snapshot it is given to ``folder/particles_<step>.vtu`` and, when closed, the
    collection ``folder/particles.pvd``: a hook for a pass over a run's snapshots.

    Parameters
    ----------
    folder : str or Path
        Created if missing.
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.written: list[tuple[int, Path]] = []

    def __call__(self, snapshot: Snapshot) -> None:
        path = self.folder / f"particles_{snapshot.step:010d}.vtu"
        write_vtk_snapshot(snapshot, path)
        self.written.append((snapshot.step, path))

    def close(self) -> Path:
        """Write the collection of the snapshots written; returns its path."""
        return write_pvd(self.written, self.folder / "particles.pvd")
