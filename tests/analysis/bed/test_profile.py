"""Bed profiles against analytic references: synthetic beds with a prescribed velocity profile,
a uniform random bed of known packing fraction, an fcc bed of known order; the profile command
on hand-made dumps."""

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate
from scipy import signal as scipy_signal

from couette_dem.analysis.bed import profile as pf
from couette_dem.analysis.bed.measures import azimuthal_velocity, rigid_angular_velocity
from couette_dem.common.errors import InputDataError, ReadError
from couette_dem.geometry.constants import effective_radius
from couette_dem.presentation.text import fmt
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.provenance import Provenance

from .test_bed_order import stacked

RI, RO, D = 0.03, 0.05, 0.002  # m: the tiny test cell and 2 mm grains
R = D / 2
OMEGA = 1.0  # rad/s, plate
AREA = math.pi * (RO**2 - RI**2)
R_M = 2.0 / 3.0 * (RO**3 - RI**3) / (RO**2 - RI**2)


def annulus_xy(n, rng, r_lo=RI + R, r_hi=RO - R):
    """n points uniform in area in the annulus r_lo < r < r_hi."""
    r = np.sqrt(rng.uniform(r_lo**2, r_hi**2, n))
    t = rng.uniform(0.0, 2.0 * math.pi, n)
    return r * np.cos(t), r * np.sin(t)


def plate_ring(z, omega, vz=0.0):
    """Plate beads on three rings at height z, turning rigidly at omega and moving at vz."""
    r = np.repeat([0.035, 0.04, 0.045], 60)
    t = np.tile(np.linspace(0.0, 2.0 * math.pi, 60, endpoint=False), 3)
    x, y = r * np.cos(t), r * np.sin(t)
    return x, y, np.full_like(x, z), -omega * y, omega * x, np.full_like(x, vz)


def snapshot(z, omega_grains, rng, *, omega_plate=OMEGA, sigma=0.0, plate_z=None, xy=None, floor=None):
    """A dict snapshot: grains at heights z turning at omega_grains(z) (rad/s) with Gaussian
    velocity noise sigma (m/s) per component, a plate at plate_z, optional glued floor grains
    (x, y, z) at rest."""
    n = len(z)
    x, y = annulus_xy(n, rng) if xy is None else xy
    om = omega_grains(z) if callable(omega_grains) else np.full(n, float(omega_grains))
    noise = rng.normal(0.0, sigma, (n, 3)) if sigma else np.zeros((n, 3))
    cols = {
        "x": x,
        "y": y,
        "z": np.asarray(z, float),
        "vx": -om * y + noise[:, 0],
        "vy": om * x + noise[:, 1],
        "vz": noise[:, 2],
    }
    kind = [np.full(n, 2.0)]
    if plate_z is not None:
        px, py, pz, pvx, pvy, pvz = plate_ring(plate_z, omega_plate)
        for key, val in zip(("x", "y", "z", "vx", "vy", "vz"), (px, py, pz, pvx, pvy, pvz)):
            cols[key] = np.r_[cols[key], val]
        kind.append(np.full(px.size, 1.0))
    if floor is not None:
        fx, fy, fz = floor
        for key, val in zip(("x", "y", "z", "vx", "vy", "vz"), (fx, fy, fz, 0 * fx, 0 * fx, 0 * fx)):
            cols[key] = np.r_[cols[key], val]
        kind.append(np.full(fx.size, 3.0))
    cols["type"] = np.concatenate(kind)
    cols["radius"] = np.full(cols["type"].size, R)
    cols["id"] = np.arange(1, cols["type"].size + 1, dtype=float)
    return cols


def bed(omega_grains, *, height=12 * D, n=8000, snaps=5, sigma=0.0, seed=0, **kw):
    """Snapshots of a bed of centres uniform in [R, height], plate beads one d above the top."""
    rng = np.random.default_rng(seed)
    return [
        snapshot(rng.uniform(R, height, n), omega_grains, rng, sigma=sigma, plate_z=height + D, **kw)
        for _ in range(snaps)
    ]


def profile_of(snaps, **kw):
    kw.setdefault("density", 2500.0)
    kw.setdefault("plate_mass", 0.3)
    return pf.bed_profile(snaps, inner_radius=RI, outer_radius=RO, diameter=D, **kw)


# ----------------------------------------------------------------- geometry
def test_effective_radius_and_rigid_rotation():
    torque = integrate.quad(lambda r: r * r, RI, RO)[0]  # uniform stress: int r dA / int dA
    force = integrate.quad(lambda r: r, RI, RO)[0]
    assert effective_radius(RI, RO) == pytest.approx(torque / force, rel=1e-12)
    x, y, _, vx, vy, _ = plate_ring(0.01, 0.37, vz=0.2)
    assert rigid_angular_velocity(x, y, vx, vy) == pytest.approx(0.37, rel=1e-12)
    assert azimuthal_velocity(x, y, vx, vy) == pytest.approx(0.37 * np.hypot(x, y), rel=1e-12)


# ----------------------------------------------------------------- velocity profiles and band
def test_exponential_band_under_the_plate():
    """u = exp(-(H - z) / lambda): width lambda ln 9 whatever u_top, centre where
    u = u_top / 2, floor at rest, and the top layer's mean the analytic mean over the top
    0.6 d (the bins of d / 4 whose mean heights lie within d / 2 of the top bin's, which holds
    the centres in [12 d, 12.1 d])."""
    height, lam = 12.1 * D, 1.5 * D
    res = profile_of(bed(lambda z: OMEGA * np.exp(-(height - z) / lam), height=height, sigma=1e-4))
    band = res["shear_band"]
    assert band["width"] == pytest.approx(lam * math.log(9.0) / D, abs=0.02)
    assert band["center"] * D == pytest.approx(height + lam * math.log(0.5 * band["u_top"]), abs=0.02 * D)

    def top_mean(thick):
        return lam / thick * (1.0 - math.exp(-thick / lam))

    assert band["u_top"] == pytest.approx(top_mean(0.6 * D), abs=0.006)
    assert res["plate_slip"] == pytest.approx(1.0 - band["u_top"])
    assert res["floor_slip"] < 0.01
    assert res["n_snapshots"] == 5 and res["plate_omega"] == pytest.approx(OMEGA)
    # the profile itself, bin by bin where grains are
    z = np.array([np.nan if v is None else v for v in res["z_mean"]])
    u = np.array([np.nan if v is None else v for v in res["v_theta"]])
    ok = np.isfinite(u)
    assert ok.sum() >= 45
    assert np.max(np.abs(u[ok] - np.exp(-(height - z[ok]) / lam))) < 0.01


def test_linear_profile():
    """u = z / H: a band over the whole bed, width 0.8 u_top H / d, centre 0.5 u_top H / d,
    shear rate Omega r_m / H, and the pressure of the plate and the grains above z50; the top
    layer is the top 0.6 d as in the exponential case."""
    height = 12.1 * D
    snaps = bed(lambda z: OMEGA * z / height, height=height, sigma=1e-4)
    res = profile_of(snaps)
    band = res["shear_band"]
    assert band["u_top"] == pytest.approx((height - 0.3 * D) / height, abs=0.003)
    assert band["width"] == pytest.approx(0.8 * band["u_top"] * height / D, abs=0.02)
    assert band["center"] == pytest.approx(0.5 * band["u_top"] * height / D, abs=0.02)
    assert res["shear_rate"] == pytest.approx(OMEGA * R_M / height, rel=0.005)
    above = np.mean([np.sum(s["z"][s["type"] == 2] > band["z50"]) for s in snaps])
    pressure = 0.3 * 9.81 / AREA + 2500.0 * 9.81 * above * 4.0 / 3.0 * math.pi * R**3 / AREA
    assert res["pressure"] == pytest.approx(pressure, rel=0.02)
    assert res["inertial_number"] == pytest.approx(res["shear_rate"] * D / math.sqrt(pressure / 2500.0), rel=0.02)


def test_bed_sliding_on_the_floor():
    """Every grain turns with the plate: the band is the gap between the floor (u = 0 at
    z = 0) and the lowest bin (centres uniform in [d/2, 3d/4), mean height 0.625 d): centre
    0.3125 d, width 0.8 x 0.625 d."""
    res = profile_of(bed(OMEGA, sigma=1e-4))
    assert res["floor_slip"] == pytest.approx(1.0, abs=0.01)
    assert res["plate_slip"] == pytest.approx(0.0, abs=0.01)
    assert res["shear_band"]["width"] == pytest.approx(0.5, abs=0.01)
    assert res["shear_band"]["center"] == pytest.approx(0.3125, abs=0.01)


def test_rough_floor_is_the_rest_point():
    """Glued floor grains at z = R: the band of a sliding bed lies between them and the lowest
    free grains (centres at >= 1.5 d here)."""
    rng = np.random.default_rng(5)
    floor = (*annulus_xy(500, rng), np.full(500, R))
    snaps = [snapshot(rng.uniform(3 * R, 12 * D, 6000), OMEGA, rng, plate_z=13 * D, floor=floor) for _ in range(3)]
    res = profile_of(snaps)
    assert res["floor_height"] == pytest.approx(R)
    band = res["shear_band"]
    assert R < band["z10"] < band["z50"] < band["z90"] < 3.5 * R
    assert res["floor_slip"] == pytest.approx(1.0, abs=1e-9)


def test_ratio_of_time_averages():
    """A plate at rest in one snapshot and at 2 rad/s in the next, grains at 0 and 1 rad/s:
    the profile is 0.5 (the mean of per-snapshot ratios would be undefined)."""
    rng = np.random.default_rng(1)
    z = rng.uniform(R, 6 * D, 3000)
    snaps = [
        snapshot(z, 0.0, rng, omega_plate=0.0, plate_z=7 * D),
        snapshot(z, 1.0, rng, omega_plate=2.0, plate_z=7 * D),
    ]
    res = profile_of(snaps)
    u = [v for v in res["v_theta"] if v is not None]
    assert np.allclose(u, 0.5, atol=1e-12)
    assert res["plate_omega"] == pytest.approx(1.0)


# ----------------------------------------------------------------- intervals over snapshots
BAND_H, BAND_LAM, P0, Q0 = 8 * D, 1.5 * D, 0.75, 0.03
MEASURES = ("plate_slip", "floor_slip", "band_centre", "band_width")


def fluctuating_run(n_snapshots, seed, *, a=0.5, n=1200):
    """Snapshots of a bed of fixed grains whose profile u = p exp(-(H - z) / lambda) + q
    fluctuates: p = 0.75 and q = 0.03 (the floor slip) plus AR(1) noise across snapshots
    (coefficient a, standard deviations 0.1 and 0.02: correlated consecutive snapshots), the
    plate at OMEGA; and the truth. The grains and the plate do not move, so the run's bin sums
    are linear in the snapshots' p and q, and the run's estimator tends to the band of the mean
    profile P0 f + Q0: the truth is that profile's band, from one noise-free snapshot."""
    rng = np.random.default_rng(seed)
    z, xy = rng.uniform(R, BAND_H, n), annulus_xy(n, rng)

    def ar1(sd):
        e = rng.normal(0.0, sd * math.sqrt(1.0 - a * a), n_snapshots)
        e[0] = rng.normal(0.0, sd)
        return scipy_signal.lfilter([1.0], [1.0, -a], e)

    def shape(p, q):
        return lambda zz: OMEGA * (p * np.exp(-(BAND_H - zz) / BAND_LAM) + q)

    snaps = [
        snapshot(z, shape(p, q), rng, sigma=1e-4, plate_z=BAND_H + D, xy=xy)
        for p, q in zip(P0 + ar1(0.1), Q0 + ar1(0.02))
    ]
    truth = profile_of([snapshot(z, shape(P0, Q0), rng, plate_z=BAND_H + D, xy=xy)], bulk_margin=10)
    return snaps, measures(truth)


def measures(res):
    """The slips and the band's centre and width of a profile result."""
    return {
        "plate_slip": res["plate_slip"],
        "floor_slip": res["floor_slip"],
        "band_centre": res["shear_band"]["center"],
        "band_width": res["shear_band"]["width"],
    }


def test_slip_and_band_intervals_cover_the_truth_and_shrink():
    """Over 20 seeds of a run whose slips and band fluctuate between correlated snapshots
    (correlation time 3 snapshots), the 95 % intervals cover the truth (at least 17 of 20 for
    each measure, 40 and 160 snapshots; measured on 100 seeds: 96-99 % and 91-96 %), and are
    about half as wide with four times the snapshots (median width ratio < 0.7; measured
    0.46-0.48)."""
    cover = {ns: dict.fromkeys(MEASURES, 0) for ns in (40, 160)}
    width = {ns: {k: [] for k in MEASURES} for ns in (40, 160)}
    for seed in range(20):
        for ns in (40, 160):
            snaps, truth = fluctuating_run(ns, seed)
            res = profile_of(snaps, bulk_margin=10)
            for key in MEASURES:
                lo, hi = res[f"{key}_ci"]
                assert lo <= measures(res)[key] <= hi  # the run's own estimate inside
                cover[ns][key] += lo <= truth[key] <= hi
                width[ns][key].append(hi - lo)
    assert res["resampling"]["method"] == "t-interval of batch estimates"
    assert res["resampling"]["batches"] == 10 and not res["resampling"]["short_batches"]
    for ns in (40, 160):
        assert min(cover[ns].values()) >= 17, cover
    for key in MEASURES:
        assert np.median(width[160][key]) < 0.7 * np.median(width[40][key]), (key, width)


def test_no_interval_where_a_batch_has_the_plate_at_rest():
    """A stick phase: the plate and the grains at rest in the last 4 of 20 snapshots. The run
    has a band, but the last batch has none, so no measure gets an interval, and the result
    says why."""
    rng = np.random.default_rng(4)
    z = rng.uniform(R, 6 * D, 1500)
    snaps = [snapshot(z, OMEGA * 0.8, rng, sigma=1e-4, plate_z=7 * D) for _ in range(16)]
    snaps += [snapshot(z, 0.0, rng, omega_plate=0.0, plate_z=7 * D) for _ in range(4)]
    res = profile_of(snaps, bulk_margin=10)
    assert res["shear_band"]["center"] is not None
    info = res["resampling"]
    assert info["batches"] == 5 and info["undefined_batches"]["plate_slip"] == 1
    assert all(res[f"{key}_ci"] is None for key in MEASURES)
    assert "no interval for the plate slip (undefined in 1 of 5 batches)" in info["scheme"]


def test_no_interval_from_a_few_snapshots():
    """Under 10 snapshots there are no intervals, and the result says why."""
    res = profile_of(bed(OMEGA, n=2000, snaps=5, sigma=1e-4), bulk_margin=10)
    assert all(res[f"{key}_ci"] is None for key in MEASURES)
    assert res["resampling"]["method"] is None and "at least 10" in res["resampling"]["scheme"]


def test_granular_temperature():
    """Gaussian velocity noise sigma per component about a rigid rotation: T = sigma^2."""
    sigma = 0.01
    res = profile_of(bed(OMEGA, sigma=sigma))
    temp = np.array([v for v, c in zip(res["granular_temperature_profile"], res["counts"]) if c > 50])
    assert temp.size > 40
    assert np.mean(temp) == pytest.approx(sigma**2, rel=0.02)
    assert np.max(np.abs(temp / sigma**2 - 1.0)) < 0.15
    assert res["granular_temperature"] == pytest.approx(sigma**2, rel=0.1)


def test_effective_friction_from_the_torque():
    rng = np.random.default_rng(2)
    torque = -0.05 + 0.004 * rng.normal(size=2000)
    res = profile_of(bed(OMEGA, n=2000, snaps=1), contact_torque=torque, drive_omega=0.2)
    assert res["mu_eff"] == pytest.approx(abs(torque.mean()) / (0.3 * 9.81 * R_M), rel=1e-12)
    assert 0.3 * res["mu_eff"] * 0.004 / 0.05 / math.sqrt(2000) < res["mu_eff_se"]
    assert res["mu_eff_se"] < 3.0 * res["mu_eff"] * 0.004 / 0.05 / math.sqrt(2000)
    assert res["plate_edge_velocity"] == pytest.approx(0.2 * RO)
    assert res["plate_edge_velocity_measured"] == pytest.approx(OMEGA * RO)


# ----------------------------------------------------------------- packing and order
def test_uniform_random_bed_packing_fraction():
    """Centres uniform in the annulus RI + R < r < RO - R and in R < z < H: away from the
    floor and the top phi = N V / (A (H - R)) (whole annulus area), and the bulk's
    (centre count) N V / (A' (H - R)) with A' the centres' annulus."""
    height, n = 20 * D, 7000
    rng = np.random.default_rng(3)
    snaps = [snapshot(rng.uniform(R, height, n), OMEGA, rng, plate_z=height + D) for _ in range(6)]
    res = profile_of(snaps)
    vol = n * 4.0 / 3.0 * math.pi * R**3
    z = np.array(res["z"])
    phi = np.array(res["phi"])
    inner = (z > 1.5 * D) & (z < height - 1.5 * D)
    assert np.mean(phi[inner]) == pytest.approx(vol / (AREA * (height - R)), rel=0.01)
    area_c = math.pi * ((RO - R) ** 2 - (RI + R) ** 2)
    assert res["packing_fraction"] == pytest.approx(vol / (area_c * (height - R)), rel=0.02)
    assert res["bed_top"] == pytest.approx(height + D - R)
    assert res["bed_packing_fraction"] == pytest.approx(vol / (AREA * (height + R)), rel=1e-9)
    assert res["layering_amplitude"] < 0.03
    assert res["q6"] < 0.05
    assert res["bulk"]["margin_d"] == 2.0 and res["q6_snapshots"] == 6


def test_crystalline_bed_is_flagged():
    """An fcc bed poured as (111) layers: Q6 = 0.5745 in the bulk, packing fraction
    pi / sqrt(18) = 0.7405 to within the centre count's edge error (one layer), and layering at the (111)
    spacing lambda = 0.816 d of the analytic amplitude: the first Fourier coefficient of
    stacked sphere cross-sections, 6 (sin x - x cos x) / x^3 with x = 2 pi R / lambda, times
    the bin average sin(pi h / lambda) / (pi h / lambda)."""
    pts = stacked(12, "ABC", D, RO)
    r = np.hypot(pts[:, 0], pts[:, 1])
    pts = pts[(r > RI + R) & (r < RO - R)]
    rng = np.random.default_rng(6)
    top = pts[:, 2].max()
    res = profile_of([snapshot(pts[:, 2], OMEGA, rng, xy=(pts[:, 0], pts[:, 1]), plate_z=top + D)])
    assert res["q6"] == pytest.approx(0.5745, abs=2e-3)
    assert res["q6_local"] == pytest.approx(0.5745, abs=2e-3)
    lam = D * math.sqrt(2.0 / 3.0)
    x, b = 2 * math.pi * R / lam, math.pi * res["bin_width"] / lam
    amplitude = 6.0 * (math.sin(x) - x * math.cos(x)) / x**3 * math.sin(b) / b
    assert res["layering_amplitude"] == pytest.approx(amplitude, rel=0.03)
    assert res["layering_period"] == pytest.approx(lam / D, abs=0.015)
    # counting centres of a layered bulk is off by up to one layer of the bulk's height
    layer_share = lam / (res["bulk"]["z_max"] - res["bulk"]["z_min"])
    assert res["packing_fraction"] == pytest.approx(math.pi / math.sqrt(18.0), rel=layer_share)


def test_thin_bed_has_no_bulk():
    res = profile_of(bed(OMEGA, height=3 * D, n=2000, snaps=1))
    assert res["packing_fraction"] is None and res["q6"] is None and res["layering_amplitude"] is None
    assert res["shear_band"]["center"] is not None


def test_plot_of_a_bulk_too_thin_for_layering(tmp_path):
    """A bulk of under two diameters has a packing fraction and Q6 but no layering (seen in the
    demo's bed); the plot says so instead of failing."""
    from couette_dem.presentation.profile_figures import plot_profile

    res = profile_of(bed(OMEGA, height=20 * D, n=7000, snaps=2))
    res = {**res, "layering_amplitude": None, "layering_period": None}
    assert res["packing_fraction"] is not None
    path = plot_profile(res, tmp_path / "p.png", diameter=D)
    assert path.stat().st_size > 10_000


# ----------------------------------------------------------------- input checks
def test_bad_snapshots():
    rng = np.random.default_rng(0)
    snap = snapshot(rng.uniform(R, 5 * D, 100), OMEGA, rng, plate_z=6 * D)
    del snap["vz"]
    with pytest.raises(InputDataError, match=r"lacks columns \['vz'\]"):
        profile_of([snap])
    snap = snapshot(rng.uniform(R, 5 * D, 100), OMEGA, rng)  # no plate beads
    with pytest.raises(InputDataError, match="no plate beads"):
        profile_of([snap])
    assert profile_of([snap], plate_omega=OMEGA)["plate_omega"] == OMEGA
    with pytest.raises(InputDataError, match="no particle snapshots"):
        profile_of([])


def test_run_folder_without_snapshots(tmp_path):
    with pytest.raises(ReadError, match=r"particles_every = SECONDS"):
        RunFolder(tmp_path).particle_dump()
    (tmp_path / "particles.dump.gz").write_bytes(b"")
    assert RunFolder(tmp_path).particle_dump().name == "particles.dump.gz"


# ----------------------------------------------------------------- run folders and the command
DATA = Path(__file__).parents[2] / "data" / "profile"

SCENE = """\
[cell]
inner_radius = 0.03
outer_radius = 0.05
fill_height = 0.004

[grains]
youngs_modulus = 1e7

[plate]
mass = 0.3
moment_of_inertia = 5e-4

[drive]
omega = 0.2
spring_constant = 0.5
"""


def run_folder(path, dump="ring.dump", torque=-0.04):
    """A run folder with scene.toml, a trace of constant contact torque and a particle dump."""
    from couette_dem.analysis import storage

    path.mkdir()
    (path / "scene.toml").write_text(SCENE)
    n = 2000
    t = (np.arange(n) + 1) * 1e-3
    rng = np.random.default_rng(0)
    data = {k: np.zeros(n) for k in storage.TRACE_DATASETS}
    data["time"] = t
    data["contact_torque"] = torque + 1e-3 * rng.normal(size=n)
    data["plate_height"] = 7e-3 + 1e-6 * rng.normal(size=n)
    storage.write_trace(
        path / "trace.h5",
        data,
        {
            "moment_of_inertia": 5e-4,
            "spring_constant": 0.5,
            "drive_omega": 0.2,
            "sample_rate": 1000.0,
            "plate_mass": 0.3,
        },
    )
    if dump:
        shutil.copy(DATA / dump, path / "particles.dump")
    return path, data


def cli(capsys, *argv):
    from couette_dem.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_profile_command_on_the_ring_dump(tmp_path, capsys):
    """The hand-computed values of tests/data/profile/README."""
    pytest.importorskip("couette_dem.engine.dumps")
    import meshio

    run, data = run_folder(tmp_path / "run")
    png, vtk = tmp_path / "profile.png", tmp_path / "vtk"
    code, out, err = cli(capsys, "profile", str(run), "--json", "--plot", str(png), "--vtk", str(vtk))
    assert code == 0, err
    res = json.loads(out)
    assert res["n_snapshots"] == 2 and res["steps"] == [100, 200] and not res["truncated_tail"]
    assert res["plate_omega"] == pytest.approx(1.0, rel=1e-8)
    u = [v for v in res["v_theta"] if v is not None]
    assert u == pytest.approx([0.2, 0.5, 0.9], rel=1e-7)
    band = res["shear_band"]
    assert band["u_top"] == pytest.approx(0.9) and band["u_bottom"] == pytest.approx(0.2)
    assert band["z90"] == pytest.approx(4.0175e-3, rel=1e-6)
    assert band["z50"] == pytest.approx(2.416667e-3, rel=1e-6)
    assert band["z10"] == pytest.approx(0.45e-3, rel=1e-6)
    assert band["center"] == pytest.approx(1.208333, rel=1e-6)
    assert band["width"] == pytest.approx(1.78375, rel=1e-6)
    assert res["floor_slip"] == pytest.approx(0.2) and res["plate_slip"] == pytest.approx(0.1)
    assert res["mu_eff"] == pytest.approx(abs(data["contact_torque"].mean()) / (0.3 * 9.81 * R_M))
    assert res["plate_edge_velocity"] == pytest.approx(0.2 * RO)
    assert res["bed_top"] == pytest.approx(4.5e-3)
    assert res["grains_above_plate"] == [0, 0]  # every grain under the plate's beads
    for key in (
        "z",
        "v_theta",
        "phi",
        "shear_band",
        "floor_slip",
        "plate_slip",
        "mu_eff",
        "inertial_number",
        "granular_temperature",
        "n_snapshots",
        "packing_fraction",
        "layering_amplitude",
        "q6",
        "plate_edge_velocity",
    ):
        assert key in res
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    files = sorted(vtk.glob("*.vtu"))
    assert len(files) == 2 and (vtk / "particles.pvd").is_file()
    mesh = meshio.read(files[1])
    assert mesh.points.shape == (18, 3)
    vel = mesh.point_data["velocity"]
    kind = mesh.point_data["type"]
    x, y = mesh.points[kind == 1, 0], mesh.points[kind == 1, 1]
    assert rigid_angular_velocity(x, y, vel[kind == 1, 0], vel[kind == 1, 1]) == pytest.approx(1.5)
    assert set(mesh.point_data) >= {"radius", "type", "velocity", "id"}
    assert res["plate_slip_ci"] is None and res["resampling"]["method"] is None  # 2 snapshots: none
    code, out, err = cli(capsys, "profile", str(run))
    assert code == 0 and "shear band centre / width" in out and "1.208 d / 1.784 d" in out
    assert "none: 2 snapshots" in out


def write_dump(path, snaps):
    """Dict snapshots as a LIGGGHTS text dump (steps 100, 200, ...)."""
    with open(path, "w") as out:
        for i, snap in enumerate(snaps):
            n = snap["type"].size
            out.write(
                f"ITEM: TIMESTEP\n{100 * (i + 1)}\nITEM: NUMBER OF ATOMS\n{n}\n"
                "ITEM: BOX BOUNDS ff ff ff\n-0.054 0.054\n-0.054 0.054\n-0.004 0.05\n"
                "ITEM: ATOMS id type x y z vx vy vz radius \n"
            )
            cols = np.column_stack([snap[k] for k in ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")])
            np.savetxt(out, cols, fmt=["%d", "%d"] + ["%.10g"] * 7)


def test_profile_command_shows_the_intervals(tmp_path, capsys):
    """With enough snapshots the text output gives each slip and the band's centre and width
    with its 95 % interval, and says how it was made; the JSON holds the same."""
    pytest.importorskip("couette_dem.engine.dumps")
    run, _ = run_folder(tmp_path / "run", dump=None)
    snaps, _ = fluctuating_run(20, 3, n=400)
    write_dump(run / "particles.dump", snaps)
    code, out, err = cli(capsys, "profile", str(run), "--json")
    assert code == 0, err
    res = json.loads(out)
    assert res["n_snapshots"] == 20 and res["resampling"]["method"] == "t-interval of batch estimates"
    lo, hi = res["plate_slip_ci"]
    assert lo < res["plate_slip"] < hi
    code, out, err = cli(capsys, "profile", str(run))
    assert code == 0, err
    rows = {re.split(r"\s{2,}", line.strip(), maxsplit=1)[0]: line for line in out.splitlines()}
    f = fmt
    assert f"{f(res['plate_slip'])} [{f(lo)}, {f(hi)}]" in rows["floor slip / plate slip"]
    lo, hi = res["band_width_ci"]
    assert f"{f(res['shear_band']['width'])} d [{f(lo)}, {f(hi)}]" in rows["shear band centre / width"]
    assert "95 % Student t interval from" in rows["intervals"] and "consecutive snapshots" in rows["intervals"]


def test_profile_counts_grains_that_got_over_the_plate(tmp_path, capsys):
    """A grain above the plate beads' mean height (through or round the glued layer) is counted,
    snapshot by snapshot: the sign of a leaking plate."""
    run, _ = run_folder(tmp_path / "run")
    text = (run / "particles.dump").read_text()
    head, second = text.split("ITEM: TIMESTEP\n200\n")
    lines = second.splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith("11 2 "))
    cells = lines[row].split()
    cells[4] = "0.0068"  # grain 11 lifted over the beads (centres at 5.5 mm)
    lines[row] = " ".join(cells)
    (run / "particles.dump").write_text(head + "ITEM: TIMESTEP\n200\n" + "\n".join(lines) + "\n")
    code, out, err = cli(capsys, "profile", str(run), "--json")
    assert code == 0, err
    assert json.loads(out)["grains_above_plate"] == [0, 1]


def test_profile_command_refusals(tmp_path, capsys):
    pytest.importorskip("couette_dem.engine.dumps")
    run, _ = run_folder(tmp_path / "none", dump=None)
    code, _, err = cli(capsys, "profile", str(run))
    assert code == 2
    assert "no particle snapshots" in err and "[output] particles_every = SECONDS" in err
    run, _ = run_folder(tmp_path / "novel", dump="no_velocity.dump")
    code, _, err = cli(capsys, "profile", str(run))
    assert code == 2 and "lacks columns ['vx', 'vy', 'vz']" in err
    run, _ = run_folder(tmp_path / "cut", dump="ring_cut.dump")
    code, out, err = cli(capsys, "profile", str(run), "--json")
    assert code == 0, err
    res = json.loads(out)
    assert res["n_snapshots"] == 1 and res["truncated_tail"]
    code, _, err = cli(capsys, "profile", str(run), "--bin-width", "0")
    assert code == 2 and "--bin-width" in err


def test_stationarity_command(tmp_path, capsys):
    run, _ = run_folder(tmp_path / "run", dump=None)
    code, out, err = cli(capsys, "stationarity", str(run), "--json")
    assert code == 0, err
    res = json.loads(out)
    assert res["transient"]["limited_by"] in ("torque", "plate_height")
    assert res["transient"]["index"] < 100  # a stationary trace: little or nothing cut
    assert res["drift"]["stationary"]
    code, out, _ = cli(capsys, "stationarity", str(run))
    assert code == 0 and "transient end (MSER-5)" in out and "stationary" in out


# ----------------------------------------------------------------- the run folder object
def test_run_folder_names_its_files_and_reads_them(tmp_path):
    from couette_dem.common.errors import ConfigError, OutputExistsError
    from couette_dem.common.files import PARTICLES_FILE, PROVENANCE, SCENE_COPY, TRACE

    folder = RunFolder(tmp_path / "run")
    assert folder.trace_file == tmp_path / "run" / TRACE and folder.particles.name == PARTICLES_FILE
    assert not folder.is_run() and not folder.finished()
    folder.check_output(force=False, resume=False)  # a new folder: nothing to refuse
    with pytest.raises(ConfigError, match=f"holding {PROVENANCE}"):
        folder.check_output(force=False, resume=True)
    with pytest.raises(ReadError, match=f"no provenance file at .*{PROVENANCE}"):
        folder.provenance()
    run_folder(folder.path, dump=None)
    assert folder.is_run() and folder.scene().grains.diameter > 0 and folder.scene_text() == SCENE
    assert folder.plan().scene == folder.scene()
    with pytest.raises(OutputExistsError, match="give --force"):
        folder.check_output(force=False, resume=False)
    folder.check_output(force=True, resume=False)
    folder.write_provenance(Provenance(finished="now", wall_time_s=math.nan, extra={"folder": folder.path}))
    assert json.loads(folder.provenance_file.read_text())["wall_time_s"] is None
    record = folder.record()
    assert folder.finished() and record.bed is None and record.provenance.extra["folder"] == str(folder.path)
    assert len(folder.trace()["time"]) == 2000
    with pytest.raises(ReadError, match="no contact dump at"):
        folder.contact_snapshots()
    with pytest.raises(ReadError, match="particles_every"):
        folder.particle_snapshots()
    (folder.path / SCENE_COPY).unlink()
    with pytest.raises(ReadError, match="no scene file at"):
        folder.scene()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("keep")
    with pytest.raises(OutputExistsError, match="not a couette_dem run folder"):
        RunFolder(other).check_output(force=True, resume=False)
