"""3D pictures of a run for its report (pyvista, off screen): the bed coloured by the grains'
azimuthal velocity and the strong force network.

Both look at the annulus from the same oblique camera (32 degrees above the floor plane). The
bed is drawn as spheres of the grains' radii (points with a colour bar when there are very many),
the quarter of the annulus facing the camera cut away so that its two radial faces show the
velocity against height; plate beads are light grey and floor grains dark grey. The strong
network is every pair contact whose normal force exceeds the mean of the positive ones
(:func:`couette_dem.analysis.contacts.network.strong_mask`), a tube between the two centres whose
colour and thickness grow with the force (N); the weak contacts are thin grey lines.

Rendering needs OpenGL without a display: VTK's EGL or OSMesa back end (on Debian the packages
``libegl1 libegl-mesa0 libgl1-mesa-dri``). :func:`offscreen_problem` tries it once in a child
process (a VTK that cannot open any context may abort the process) and says why it fails.
VTK's rendering is not thread-safe: it is drawn under the package's one drawing lock
(:data:`couette_dem.presentation.plotting.LOCK`), as the contact network of ``contacts --network`` is.
"""

from __future__ import annotations

import functools
import importlib.util
import subprocess
import sys
import time
from collections.abc import Iterable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from couette_dem.analysis.contacts.network import strong_mask
from couette_dem.presentation.plotting import LOCK

if TYPE_CHECKING:  # annotations only: pyvista is loaded when a picture is drawn
    import pyvista as pv

    from couette_dem.analysis.contacts.pairs import PairContacts

__all__ = [
    "SYSTEM_PACKAGES",
    "WINDOW",
    "azimuthal_velocity",
    "mean_azimuthal_velocity",
    "offscreen_problem",
    "render_bed",
    "render_strong_network",
    "start_probe",
]

#: pixels of each picture (width, height)
WINDOW = (900, 600)
#: the Debian packages VTK's off-screen (EGL) rendering needs
SYSTEM_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
#: above this many atoms the bed is drawn as points rather than spheres
MAX_SPHERES = 150_000
#: camera elevation above the floor plane and azimuth of its direction, degrees
ELEVATION, AZIMUTH = 32.0, -60.0

_PROBE = """
import numpy as np, pyvista as pv
pv.OFF_SCREEN = True
p = pv.Plotter(off_screen=True, window_size=[64, 48])
p.add_mesh(pv.Sphere(), color="red")
img = p.screenshot(return_img=True)
p.close()
assert img.shape[:2] == (48, 64), img.shape
assert len(np.unique(img.reshape(-1, img.shape[-1]), axis=0)) > 2, "the picture came out blank"
"""


_probe: subprocess.Popen[str] | None = None


def start_probe() -> None:
    """Start :func:`offscreen_problem`'s test render in a child process, so that it runs while
    the caller does other work (once per process; the answer is read by :func:`offscreen_problem`)."""
    global _probe
    if _probe is None and importlib.util.find_spec("pyvista") is not None:
        try:
            _probe = subprocess.Popen(
                [sys.executable, "-c", _PROBE], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
            )
        except OSError:
            _probe = None


@functools.lru_cache(maxsize=1)
def offscreen_problem() -> str | None:
    """None when pyvista can render off screen here, else why not (a sentence); tried once per
    process, in a child process (started by :func:`start_probe` if it was not yet)."""
    if importlib.util.find_spec("pyvista") is None:
        return "pyvista is not installed"
    start_probe()
    if _probe is None:
        return f"the rendering test could not be started ({sys.executable})"
    try:
        _, err = _probe.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        _probe.kill()
        _probe.communicate()
        return "the rendering test did not finish in 120 s"
    if _probe.returncode == 0:
        return None
    lines = [line.strip() for line in err.splitlines() if line.strip()]
    why = lines[-1] if lines else f"exit code {_probe.returncode}"
    return f"a test render failed ({why[:300]})"


def _pyvista() -> Any:
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv


def _camera(plotter: pv.Plotter, centre: np.ndarray, size: float, zoom: float) -> None:
    el, az = np.radians(ELEVATION), np.radians(AZIMUTH)
    direction = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    plotter.camera_position = [tuple(centre + 4.0 * size * direction), tuple(centre), (0.0, 0.0, 1.0)]
    plotter.renderer.reset_camera()
    plotter.camera.zoom(zoom)


def _screenshot(plotter: pv.Plotter, png: str | Path) -> None:
    plotter.screenshot(str(png))
    plotter.close()


def _bar(title: str) -> dict:
    return {
        "title": title,
        "color": "black",
        "vertical": True,
        "fmt": "%.3g",
        "position_x": 0.87,
        "position_y": 0.15,
        "height": 0.65,
        "width": 0.06,
        "title_font_size": 14,
        "label_font_size": 12,
    }


def azimuthal_velocity(columns: dict[str, np.ndarray]) -> np.ndarray:
    """u_theta = (x v_y - y v_x) / r of each atom, m/s (0 on the axis)."""
    x, y = columns["x"], columns["y"]
    r = np.hypot(x, y)
    return (x * columns["vy"] - y * columns["vx"]) / np.where(r > 0, r, 1.0)


def mean_azimuthal_velocity(snapshots: Iterable[Any]) -> tuple[dict[str, np.ndarray], np.ndarray, int, int]:
    """The last of ``snapshots`` (their :func:`couette_dem.analysis.bed.accumulator.snapshot_columns`)
    and each of its atoms' azimuthal velocity averaged over all the snapshots, matched by atom
    ``id`` (m/s); returns (columns, mean u_theta, snapshots averaged, the last one's step).
    Without ids: the last snapshot's own velocities (1 snapshot averaged)."""
    from couette_dem.analysis.bed.accumulator import snapshot_columns

    sums: dict[int, float] = {}
    counts: dict[int, int] = {}
    last, n, step, with_ids = None, 0, -1, True
    for snap in snapshots:
        last, n, step = snapshot_columns(snap), n + 1, int(snap.step)
        try:
            ids = np.rint(np.asarray(snap["id"], float)).astype(np.int64)
        except (KeyError, IndexError, ValueError):
            with_ids = False
            continue
        for i, u in zip(ids.tolist(), azimuthal_velocity(last).tolist()):
            sums[i] = sums.get(i, 0.0) + u
            counts[i] = counts.get(i, 0) + 1
        last["id"] = ids.astype(float)
    if last is None:
        raise ValueError("no particle snapshot to draw")
    if not with_ids or "id" not in last:
        return last, azimuthal_velocity(last), 1, step
    ids = last["id"].astype(np.int64).tolist()
    return last, np.array([sums[i] / counts[i] for i in ids]), n, step


def render_bed(
    columns: dict[str, np.ndarray],
    png: str | Path,
    *,
    title: str = "",
    window_size: tuple[int, int] = WINDOW,
    cutaway: bool = True,
    u_theta: np.ndarray | None = None,
    label: str = "azimuthal velocity (m/s)",
) -> dict:
    """The bed of one particle snapshot, grains coloured by their azimuthal velocity (m/s).

    Parameters
    ----------
    columns : dict of ndarray
        ``type``, ``x``, ``y``, ``z``, ``vx``, ``vy``, ``vz``, ``radius`` (SI), as
        :func:`couette_dem.analysis.bed.accumulator.snapshot_columns` gives them; atom types 1
        plate bead, 2 free grain, 3 floor grain.
    png : str or Path
    cutaway : bool
        Leave out the quarter of the annulus facing the camera, and the plate beads over the
        near half (the top of the bed shows there).
    u_theta : ndarray, optional
        The colour of each atom, m/s (default: its azimuthal velocity in this snapshot;
        e.g. :func:`mean_azimuthal_velocity`'s mean over snapshots), labelled ``label``.

    Returns
    -------
    dict
        ``png``, ``n_atoms``, ``n_drawn``, ``n_grains``, ``glyphs`` ("spheres" or "points"),
        ``velocity_range`` (colour bar limits, m/s), ``elapsed_s``.
    """
    t0 = time.perf_counter()
    pv = _pyvista()
    kind = np.rint(columns["type"]).astype(int)
    pts = np.column_stack([columns["x"], columns["y"], columns["z"]])
    r = np.hypot(pts[:, 0], pts[:, 1])
    u = azimuthal_velocity(columns) if u_theta is None else np.asarray(u_theta, float)
    keep = np.ones(len(pts), bool)
    if cutaway:
        gap = np.abs(np.angle(np.exp(1j * (np.arctan2(pts[:, 1], pts[:, 0]) - np.radians(AZIMUTH)))))
        keep = (gap > np.pi / 4) & ((kind != 1) | (gap > 0.6 * np.pi))
    grains = keep & (kind == 2)
    if not grains.any():
        raise ValueError("the snapshot has no free grains (atom type 2) to draw")
    spheres = keep.sum() <= MAX_SPHERES
    g = u[grains]
    clim = [min(0.0, float(np.percentile(g, 1))), float(np.percentile(g, 99))]
    if clim[1] <= clim[0]:
        clim[1] = clim[0] + 1e-9
    geom = pv.Sphere(radius=1.0, theta_resolution=12, phi_resolution=8)
    quiet = cast("AbstractContextManager[object]", pv.vtk_verbosity("off"))
    with LOCK, quiet:  # no 'bad X server connection' before the EGL fallback
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.background_color = pv.Color("white")
        for mask, style in (
            (grains, None),
            (keep & (kind == 1), "#c9ccd1"),
            (keep & (kind == 3), "#5b6270"),
        ):
            if not mask.any():
                continue
            cloud = pv.PolyData(pts[mask])
            cloud.point_data["radius"] = columns["radius"][mask]
            cloud.point_data["u_theta"] = u[mask]
            mesh = cloud.glyph(geom=geom, scale="radius", orient=False, factor=1.0) if spheres else cloud
            kw: dict[str, Any] = {} if spheres else {"render_points_as_spheres": True, "point_size": 4}
            if style is None:
                plotter.add_mesh(
                    mesh,
                    scalars="u_theta",
                    cmap="viridis",
                    clim=clim,
                    scalar_bar_args=_bar(label),
                    **kw,
                )
            else:
                plotter.add_mesh(mesh, color=style, **kw)
        if title:
            plotter.add_text(title, font_size=9, color="black")
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        _camera(plotter, np.array([0.0, 0.0, 0.5 * (lo[2] + hi[2])]), float(r.max()), 1.35)
        _screenshot(plotter, png)
    return {
        "png": str(png),
        "n_atoms": len(pts),
        "n_drawn": int(keep.sum()),
        "n_grains": int(np.count_nonzero(kind == 2)),
        "glyphs": "spheres" if spheres else "points",
        "velocity_range": clim,
        "elapsed_s": time.perf_counter() - t0,
    }


def render_strong_network(
    pairs: PairContacts,
    png: str | Path,
    *,
    radii: tuple[float, float] | None = None,
    title: str = "",
    window_size: tuple[int, int] = WINDOW,
) -> dict:
    """The strong force network of one contact snapshot: tubes between the centres of the
    contacts with a normal force above the mean, colour and radius by the force (N), both
    saturating at the strong forces' 99th percentile (one outlier would darken all the rest);
    the weak contacts as thin grey lines; the floor of the annulus (``radii``: inner and outer,
    m) in light grey.

    Returns
    -------
    dict
        ``png``, ``n_contacts``, ``n_strong``, ``mean_force``, ``top_force`` (where colour and
        radius saturate) and ``max_force`` (N), ``elapsed_s``.
    """
    t0 = time.perf_counter()
    pv = _pyvista()
    f = np.asarray(pairs.normal_force, float)
    strong = strong_mask(pairs)
    if not strong.any():
        raise ValueError(f"no contact of step {pairs.step} carries a positive normal force")
    weak = (f > 0) & ~strong
    mean, fmax = float(f[f > 0].mean()), float(f.max())
    top = float(np.percentile(f[strong], 99))
    top = top if top > mean else mean * (1 + 1e-9)
    d = float(np.median(pairs.distance[f > 0]))

    def lines(mask: np.ndarray) -> Any:
        n = int(mask.sum())
        points = np.empty((2 * n, 3))
        points[0::2], points[1::2] = pairs.x1[mask], pairs.x2[mask]
        cells = np.column_stack([np.full(n, 2), np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)]).ravel()
        mesh = pv.PolyData(points, lines=cells)
        mesh.point_data["normal_force"] = np.repeat(np.clip(f[mask], mean, top), 2)
        return mesh

    tubes = lines(strong).tube(radius=0.05 * d, scalars="normal_force", radius_factor=5.0, n_sides=8, capping=False)
    quiet = cast("AbstractContextManager[object]", pv.vtk_verbosity("off"))
    with LOCK, quiet:
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.background_color = pv.Color("white")
        plotter.add_mesh(
            tubes,
            scalars="normal_force",
            cmap="plasma",
            clim=[mean, top],
            scalar_bar_args=_bar("normal force (N)"),
        )
        if weak.any():
            plotter.add_mesh(lines(weak), color="#c6cad1", line_width=1.0, show_scalar_bar=False)
        allpts = np.vstack([pairs.x1, pairs.x2])
        z0 = float(allpts[:, 2].min()) - 0.5 * d
        outer = radii[1] if radii else float(np.hypot(allpts[:, 0], allpts[:, 1]).max()) + 0.5 * d
        inner = radii[0] if radii else max(float(np.hypot(allpts[:, 0], allpts[:, 1]).min()) - 0.5 * d, 0.0)
        plotter.add_mesh(
            pv.Disc(center=(0, 0, z0), inner=inner, outer=outer, c_res=120), color="#eef0f3", lighting=False
        )
        if title:
            plotter.add_text(title, font_size=9, color="black")
        zc = 0.5 * (z0 + float(allpts[:, 2].max()))
        _camera(plotter, np.array([0.0, 0.0, zc]), outer, 1.35)
        _screenshot(plotter, png)
    return {
        "png": str(png),
        "n_contacts": len(pairs),
        "n_strong": int(strong.sum()),
        "mean_force": mean,
        "top_force": top,
        "max_force": fmax,
        "elapsed_s": time.perf_counter() - t0,
    }
