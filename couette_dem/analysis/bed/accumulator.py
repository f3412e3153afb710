"""The sums over a bed's particle snapshots from which
:func:`couette_dem.analysis.bed.profile.bed_profile` makes its profiles (bins in height that grow
upwards as needed; SI units, the method in :mod:`couette_dem.analysis.bed.profile`'s docstring),
and the columns a snapshot must have.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from couette_dem.analysis.bed.measures import annulus_area, inertial_number, rigid_angular_velocity
from couette_dem.analysis.bed.order import Q6_CUTOFF, bond_order_q6, layering, slab_volume
from couette_dem.analysis.bed.profile_stats import (
    band_intervals,
    shear_band,
    used_bins,
)
from couette_dem.common.errors import InputDataError
from couette_dem.geometry.constants import GRAVITY, effective_radius

PLATE_BEAD, GRAIN, FLOOR_GRAIN = 1, 2, 3

#: default bin width, grain diameters
BIN_WIDTH = 0.25

#: columns every snapshot must have
COLUMNS = ("type", "x", "y", "z", "vx", "vy", "vz", "radius")


def snapshot_columns(snapshot: Any) -> dict[str, np.ndarray]:
    """The columns of :data:`COLUMNS` of one snapshot as float arrays (a dict)."""
    kind = getattr(snapshot, "kind", "atoms")
    if kind != "atoms":
        raise InputDataError(
            f"snapshot at step {getattr(snapshot, 'step', '?')} holds {kind!r}, "
            "not atoms: particle snapshots are needed"
        )
    out, missing = {}, []
    for name in COLUMNS:
        try:
            out[name] = np.asarray(snapshot[name], dtype=float)
        except (KeyError, IndexError, ValueError):
            missing.append(name)
    if missing:
        have = getattr(snapshot, "columns", None)
        raise InputDataError(
            f"snapshot at step {getattr(snapshot, 'step', '?')} lacks columns "
            f"{missing}" + (f" (it has {list(have)})" if have is not None else "") + f"; needed: {' '.join(COLUMNS)}"
        )
    return out


class ProfileAccumulator:
    """Sums over snapshots for :func:`bed_profile` (bins grow upwards as needed).

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel radii, m.
    diameter : float
        Grain diameter d, m.
    bin_width : float, optional
        Bin height, m; default d / 4.
    bulk_margin : float
        Distance of the bulk from the floor plane, the plate and the walls, grain diameters.
    plate_omega : float, optional
        Plate angular velocity (rad/s) for snapshots without plate beads.
    """

    def __init__(
        self,
        inner_radius: float,
        outer_radius: float,
        diameter: float,
        *,
        bin_width: float | None = None,
        bulk_margin: float = 2.0,
        plate_omega: float | None = None,
    ) -> None:
        if not 0 < inner_radius < outer_radius:
            raise InputDataError(f"channel radii {inner_radius}, {outer_radius} m: need 0 < Ri < Ro")
        if not diameter > 0:
            raise InputDataError(f"grain diameter {diameter} m: must be > 0")
        self.ri, self.ro, self.d = float(inner_radius), float(outer_radius), float(diameter)
        self.h = float(bin_width) if bin_width else BIN_WIDTH * self.d
        if not self.h > 0:
            raise InputDataError(f"bin width {bin_width} m: must be > 0")
        self.margin = float(bulk_margin) * self.d
        self.fallback_omega = plate_omega
        self.area = annulus_area(self.ri, self.ro)
        self.sums = {k: np.zeros(0) for k in ("n", "z", "omega", "fluct2", "volume")}
        self.per_snapshot: dict[str, list[Any]] = {
            k: []
            for k in ("plate_omega", "bed_top", "step", "floor_z", "grain_volume", "n_grains", "bulk_phi", "q6", "bins")
        }

    def add(self, cols: dict[str, np.ndarray], step: int | None = None) -> None:
        """Add one snapshot given as a dict of the :data:`COLUMNS` arrays (SI units)."""
        kind = np.rint(cols["type"]).astype(int)
        grain, plate, floor = kind == GRAIN, kind == PLATE_BEAD, kind == FLOOR_GRAIN
        if not grain.any():
            raise InputDataError(f"snapshot at step {step}: no free grains (type {GRAIN})")
        g = {k: cols[k][grain] for k in COLUMNS if k != "type"}
        if plate.any():
            om_p = rigid_angular_velocity(*(cols[k][plate] for k in ("x", "y", "vx", "vy")))
            top = float(np.min(cols["z"][plate] - cols["radius"][plate]))
        elif self.fallback_omega is not None:
            om_p, top = float(self.fallback_omega), float(np.max(g["z"] + g["radius"]))
        else:
            raise InputDataError(
                f"snapshot at step {step}: no plate beads (type {PLATE_BEAD}) to "
                "take the plate's angular velocity from, and none given"
            )
        rec = self.per_snapshot
        rec["plate_omega"].append(om_p)
        rec["bed_top"].append(top)
        rec["step"].append(step)
        rec["floor_z"].append(float(np.mean(cols["z"][floor])) if floor.any() else 0.0)
        rec["grain_volume"].append(float(np.sum(4.0 / 3.0 * math.pi * g["radius"] ** 3)))
        rec["n_grains"].append(int(grain.sum()))
        self._add_bins(g)
        self._add_order(g, top)

    def _add_bins(self, g: dict[str, np.ndarray]) -> None:
        x, y, z, vz, rad = g["x"], g["y"], g["z"], g["vz"], g["radius"]
        r = np.hypot(x, y)
        vr = (x * g["vx"] + y * g["vy"]) / r
        vt = (x * g["vy"] - y * g["vx"]) / r
        om = vt / r
        k = np.floor(np.maximum(z, 0.0) / self.h).astype(int)
        k_lo = np.floor(np.maximum(z - rad, 0.0) / self.h).astype(int)
        k_hi = np.floor(np.maximum(z + rad, 0.0) / self.h).astype(int)
        nb = int(max(k.max(), k_hi.max())) + 1
        for key, arr in self.sums.items():
            if arr.size < nb:
                self.sums[key] = np.concatenate([arr, np.zeros(nb - arr.size)])
        cnt = np.bincount(k, minlength=nb).astype(float)
        safe = np.where(cnt > 0, cnt, 1.0)

        def mean(v: np.ndarray) -> np.ndarray:
            return (np.bincount(k, v, nb) / safe)[k]

        # fluctuations about this snapshot's mean flow in the bin
        fl2 = (vr - mean(vr)) ** 2 + (vt - mean(om) * r) ** 2 + (vz - mean(vz)) ** 2
        s = self.sums
        z_sum, om_sum = np.bincount(k, z, nb), np.bincount(k, om, nb)
        self.per_snapshot["bins"].append((cnt, z_sum, om_sum))  # for the intervals over snapshots
        s["n"][:nb] += cnt
        s["z"][:nb] += z_sum
        s["omega"][:nb] += om_sum
        s["fluct2"][:nb] += np.bincount(k, fl2, nb)
        for j in range(int((k_hi - k_lo).max()) + 1):
            kb = k_lo + j
            sel = kb <= k_hi
            vol = slab_volume(z[sel], rad[sel], kb[sel] * self.h, (kb[sel] + 1) * self.h)
            s["volume"][:nb] += np.bincount(kb[sel], vol, nb)

    def _add_order(self, g: dict[str, np.ndarray], top: float) -> None:
        m, r = self.margin, np.hypot(g["x"], g["y"])
        bulk = (g["z"] >= m) & (g["z"] <= top - m) & (r >= self.ri + m) & (r <= self.ro - m)
        volume = math.pi * ((self.ro - m) ** 2 - (self.ri + m) ** 2) * (top - 2.0 * m)
        if volume > 0 and self.ro - self.ri > 2.0 * m:
            grains = float(np.sum(4.0 / 3.0 * math.pi * g["radius"][bulk] ** 3))
            self.per_snapshot["bulk_phi"].append(grains / volume)
        if bulk.any():
            pts = np.column_stack([g["x"], g["y"], g["z"]])
            self.per_snapshot["q6"].append(bond_order_q6(pts, Q6_CUTOFF * self.d, centres=bulk))

    # ------------------------------------------------------------------ results
    def result(
        self,
        *,
        density: float | None = None,
        plate_mass: float | None = None,
        gravity: float = GRAVITY,
        confidence: float = 0.95,
    ) -> dict:
        """The profile and its measures, a JSON-ready dict (see :func:`bed_profile`)."""
        rec = self.per_snapshot
        ns = len(rec["plate_omega"])
        if ns == 0:
            raise InputDataError("no snapshots to average")
        s = self.sums
        nb = int(np.flatnonzero(s["volume"] > 0).max()) + 1
        n = s["n"][:nb]
        safe = np.where(n > 0, n, 1.0)
        om_p = float(np.mean(rec["plate_omega"]))
        prof = {
            "z": (np.arange(nb) + 0.5) * self.h,
            "z_mean": np.where(n > 0, s["z"][:nb] / safe, np.nan),
            "counts": n / ns,
            "omega_grains": np.where(n > 0, s["omega"][:nb] / safe, np.nan),
            "phi": s["volume"][:nb] / (self.area * self.h * ns),
            "granular_temperature_profile": np.where(n > 0, s["fluct2"][:nb] / (3.0 * safe), np.nan),
        }
        prof["v_theta"] = prof["omega_grains"] / om_p if om_p != 0 else np.full(nb, np.nan)
        top = float(np.mean(rec["bed_top"]))
        out = {
            "n_snapshots": ns,
            "steps": [None if v is None else int(v) for v in rec["step"]],
            "bin_width": self.h,
            "bin_width_d": self.h / self.d,
        }
        out.update({key: [float(v) if np.isfinite(v) else None for v in arr] for key, arr in prof.items()})
        out.update(
            {
                "plate_omega": om_p,
                "plate_omega_std": float(np.std(rec["plate_omega"])),
                "plate_edge_velocity_measured": abs(om_p) * self.ro,
                "bed_top": top,
                "floor_height": float(np.mean(rec["floor_z"])),
                "n_grains": int(round(np.mean(rec["n_grains"]))),
                "bed_packing_fraction": float(np.mean(rec["grain_volume"])) / (self.area * top),
            }
        )
        out.update(self._band(prof, n, om_p, out["floor_height"], density, plate_mass, gravity))
        out.update(band_intervals(rec["bins"], rec["plate_omega"], rec["floor_z"], self.d, confidence=confidence))
        out.update(self._order(prof, top))
        return out

    def _band(self, prof, n, om_p, floor_z, density, plate_mass, gravity) -> dict:
        used = used_bins(n)
        zu, nu = prof["z_mean"][used], n[used]
        band = shear_band(zu, prof["v_theta"][used], self.d, weights=nu, floor_height=floor_z)
        out = {
            "shear_band": {k: band[k] for k in ("center", "width", "z10", "z50", "z90", "u_top", "u_bottom")},
            "floor_slip": band["floor_slip"],
            "plate_slip": band["plate_slip"],
            "granular_temperature": None,
            "shear_rate": None,
            "pressure": None,
            "inertial_number": None,
        }
        if band["z50"] is None:
            return out
        inside = (zu >= band["z10"]) & (zu <= band["z90"])
        if not inside.any():
            inside = np.arange(zu.size) == int(np.argmin(np.abs(zu - band["z50"])))
        temp = prof["granular_temperature_profile"][used]
        out["granular_temperature"] = float(np.average(temp[inside], weights=nu[inside]))
        if band["z90"] > band["z10"]:
            r_m = effective_radius(self.ri, self.ro)
            out["shear_rate"] = 0.8 * band["u_top"] * abs(om_p) * r_m / (band["z90"] - band["z10"])
        if density is not None and plate_mass is not None:
            lo = np.clip(prof["z"] - self.h / 2, band["z50"], None)
            hi = np.clip(prof["z"] + self.h / 2, band["z50"], None)
            overburden = density * gravity * float(np.sum(prof["phi"] * (hi - lo)))
            out["pressure"] = plate_mass * gravity / self.area + overburden
            if out["shear_rate"] is not None:
                out["inertial_number"] = inertial_number(out["shear_rate"], self.d, out["pressure"], density)
        return out

    def _order(self, prof: dict, top: float) -> dict:
        rec, m = self.per_snapshot, self.margin
        bulk = (prof["z"] >= m) & (prof["z"] <= top - m)
        span = float(np.ptp(prof["z"][bulk])) if bulk.any() else 0.0
        layer = (
            layering(prof["z"][bulk], prof["phi"][bulk], self.d)
            if span >= 2 * self.d
            else {"amplitude": None, "period": None}
        )
        q6g = [q["global"] for q in rec["q6"] if q["global"] is not None]
        q6l = [q["local"] for q in rec["q6"] if q["local"] is not None]
        return {
            "bulk": {
                "z_min": m,
                "z_max": top - m,
                "r_min": self.ri + m,
                "r_max": self.ro - m,
                "margin_d": m / self.d,
                "n_bins": int(bulk.sum()),
                "n_snapshots": len(rec["bulk_phi"]),
            },
            "packing_fraction": float(np.mean(rec["bulk_phi"])) if rec["bulk_phi"] else None,
            "layering_amplitude": layer["amplitude"],
            "layering_period": layer["period"],
            "q6": float(np.mean(q6g)) if q6g else None,
            "q6_local": float(np.mean(q6l)) if q6l else None,
            "q6_snapshots": len(q6g),
            "q6_bonds": int(np.mean([q["n_bonds"] for q in rec["q6"]])) if rec["q6"] else 0,
        }
