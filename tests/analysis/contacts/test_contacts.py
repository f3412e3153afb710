"""Contact-force analysis (couette_dem.analysis.contacts: pairs, balance, tensors, distribution,
network, statistics), its HDF5 file, figures and command.

Physics tests compare with independent references: analytic samples (an exponential tail of
known rate, isotropic and aligned normals, a prescribed stress state), and, with the real
engine, conservation (Newton's third law row by row, the plate's torque against the engine's own
per-atom sum, the walls carrying the weight). The small real files in ``tests/data/contacts``
are described in its README.

Regenerate those files (LIGGGHTS needed)::

    python3 tests/analysis/contacts/test_contacts.py --make-data tests/data/contacts
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.analysis.contacts import balance as B
from couette_dem.analysis.contacts import distribution as D
from couette_dem.analysis.contacts import network
from couette_dem.analysis.contacts import pairs as C
from couette_dem.analysis.contacts import statistics as S
from couette_dem.analysis.contacts import tensors as T
from couette_dem.cli import main
from couette_dem.common.errors import InputDataError, ReadError
from couette_dem.engine import deck, dumps
from couette_dem.engine.templates import render
from couette_dem.geometry.constants import effective_radius

DATA = Path(__file__).parents[2] / "data" / "contacts"

#: the engine scene of these tests: a 3.0/3.6 cm annulus, ~2 layers (445 grains), a 50 g plate
#: of 205 beads laid 0.2 mm above the bed, mesh walls; restitution 0.5 so the bed settles fast
ENGINE_SCENE = """\
[cell]
inner_radius = 0.03
outer_radius = 0.036
fill_height = 0.0025
walls = "mesh"
rough_bottom = false

[grains]
youngs_modulus = 10000000.0
restitution = 0.5

[plate]
mass = 0.05
moment_of_inertia = 0.000055
gap = 0.0002

[drive]
omega = 0.2
spring_constant = 0.2

[run]
settle_time = 0.15
lay_time = 0.1
spinup_time = 0.02
measure_time = 0.06

# the contact blocks are added to its deck by hand (contact_deck): no monitor's compute before them
[numerics]
monitor_interval = 0.0
"""

F16 = " ".join(["%.17g"] * 16)
ATOM_COLUMNS = "id type radius mass x y z vx vy vz fx fy fz tqx tqy tqz"


def _cols(compute):
    return " ".join(f"c_{compute}[{k}]" for k in range(1, 17))


def _atoms_dump(name, path, every="1"):
    return [
        f"dump            {name} all custom 1 {path} {ATOM_COLUMNS}",
        f'dump_modify     {name} sort id format "%d %d {" ".join(["%.17g"] * 14)}"'
        + (f" every {every}" if every != "1" else ""),
    ]


def contact_deck(deck_text, values, mesh):
    """The run's deck with the contact blocks (if it has none yet) and the checks of these tests.

    Added: the templates ``contacts.in`` / ``wall_contacts.in`` before the first ``run``;
    a particle dump at the contact steps; after the measuring stage, one snapshot of contacts,
    wall contacts and particles taken at the setup of a ``run 0`` (forces evaluated with the
    velocities they act with) and the engine's own sum of the plate's contact torque at that
    moment; then, drive off, the motion damped out and the damping removed, a static snapshot.
    """

    lines = deck_text.splitlines()
    if not any("pair/gran/local" in ln for ln in lines):
        first_run = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["run"])
        block = render("contacts", values)
        if mesh:
            block += render("wall_contacts", values)
        lines = lines[:first_run] + block.splitlines() + lines[first_run:]
        first_run = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["run"])
    else:
        first_run = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["run"])
    lines = lines[:first_run] + _atoms_dump("atoms", "atoms.dump", "v_contacts_next") + lines[first_run:]
    lines += [
        f"dump            exact_pairs all local 1 exact_contacts.dump {_cols('contacts')}",
        f'dump_modify     exact_pairs format "{F16}"',
    ]
    if mesh:
        lines += [
            f"dump            exact_walls all local 1 exact_wall_contacts.dump {_cols('wall_contacts')}",
            f'dump_modify     exact_walls format "{F16}"',
        ]
    lines += _atoms_dump("exact_atoms", "exact_atoms.dump")
    lines += [
        "thermo_style    custom step atoms v_contact_torque",
        "run             0",
        'print           "COUETTE_EXACT_TORQUE ${nstep} ${contact_torque}"',
    ]
    lines += [
        "undump          exact_pairs",
        "undump          exact_atoms",
        "undump          atoms",
        "undump          contacts",
    ]
    if mesh:
        lines += [
            "undump          exact_walls",
            "undump          wall_contacts",
            "unfix           trace",
            "restart         0",
            "unfix           spring1",
            "unfix           spring2",
            "unfix           spring3",
            "fix             damp all viscous 0.001 scale 1 80",
            "thermo_style    custom step atoms ke",
            "run             3000",
            "unfix           damp",
            f"dump            static_walls all local 1 static_wall_contacts.dump {_cols('wall_contacts')}",
            f'dump_modify     static_walls format "{F16}"',
        ]
        lines += _atoms_dump("static_atoms", "static_atoms.dump")
        lines += ["run             0"]
    return "\n".join(lines) + "\n"


def _engine_env():
    env = dict(os.environ)
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_ess_singleton_isolated="1")
    return env


def make_contact_run(base, every_samples=10):
    """Run ENGINE_SCENE with ``couette-dem run``, then its deck again with the contact blocks.

    Returns the folder of the second run: a run folder (scene, provenance, trace.h5 of the
    first run: the dumps do not change the trajectory, which a test checks) with
    ``contacts.dump``, ``wall_contacts.dump``, ``atoms.dump`` and the ``exact_*`` and
    ``static_*`` snapshots.
    """
    base = Path(base)
    base.mkdir(parents=True, exist_ok=True)
    scene = base / "scene.toml"
    scene.write_text(ENGINE_SCENE)
    run = base / "run"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "couette_dem",
            "run",
            str(scene),
            "--out",
            str(run),
            "--np",
            "1",
            "--no-progress",
            "--force",
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    out = base / "contacts_run"
    if out.exists():
        shutil.rmtree(out)
    out.mkdir()
    for p in run.iterdir():
        if p.is_file() and (p.suffix in (".stl", ".data", ".h5", ".json", ".toml")):
            shutil.copy(p, out / p.name)
    (out / "restart").mkdir()
    prov = json.loads((run / "provenance.json").read_text())
    d = prov["derived"]
    values = {
        "contacts_every": every_samples * d["sample_every_steps"],
        "contacts_after_step": d["measure_start_step"],
        "contacts_file": "contacts.dump",
        "wall_contacts_file": "wall_contacts.dump",
        "contacts_compute_line": deck.CONTACTS_COMPUTE,
    }
    text = (run / "in.couette").read_text()
    mesh = any("wall/gran" in ln and " mesh " in ln for ln in text.splitlines())
    (out / "in.couette").write_text(contact_deck(text, values, mesh))
    res = subprocess.run(
        ["liggghts", "-in", "in.couette", "-echo", "none"],
        cwd=out,
        env=_engine_env(),
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
    )
    (out / "screen.txt").write_text(res.stdout + res.stderr)
    if res.returncode != 0:
        raise RuntimeError(f"engine failed in {out}: {res.stdout[-2000:]}")
    shutil.copy(run / "trace.txt", out / "trace_first_run.txt")
    return out


def _exact_torque(folder):
    """(step, torque N m) printed by the engine after the setup snapshot."""
    folder = Path(folder)
    text = (folder / "screen.txt" if (folder / "screen.txt").is_file() else folder / "exact_torque.txt").read_text()
    m = re.search(r"COUETTE_EXACT_TORQUE (\d+) (\S+)", text)
    return int(m.group(1)), float(m.group(2))


def _geometry(folder):
    prov = json.loads((Path(folder) / "provenance.json").read_text())
    cd = prov["cell_data"]
    return S.CellGeometry(
        inner_radius=0.03,
        outer_radius=0.036,
        grain_diameter=0.002,
        plate_bead_diameter=0.002,
        plate_mass=0.05,
        n_plate=cd["n_plate"],
        n_floor=cd["n_floor"],
        n_grains=cd["n_grains"],
    )


def _atom_arrays(snapshot):
    ids = snapshot["id"].astype(np.int64)
    f = np.column_stack([snapshot["fx"], snapshot["fy"], snapshot["fz"]])
    t = np.column_stack([snapshot["tqx"], snapshot["tqy"], snapshot["tqz"]])
    return ids, f, t


# ============================================================== analytic references (no engine)
def _pairs_from(x1, x2, force, torque=None, ids=None, step=0):
    n = len(x1)
    ids = ids if ids is not None else (np.arange(n) * 2 + 1000, np.arange(n) * 2 + 1001)
    torque = np.zeros((n, 3)) if torque is None else torque
    overlap = np.full(n, 1e-6)
    return C.PairContacts(
        step,
        np.asarray(x1, float),
        np.asarray(x2, float),
        np.asarray(ids[0]),
        np.asarray(ids[1]),
        np.asarray(force, float),
        np.asarray(torque, float),
        overlap,
    )


def test_tail_rate_interval_covers_the_true_rate():
    """95 % intervals of the MLE rate of an exponential excess cover the truth ~95 % of the time."""
    rng = np.random.default_rng(11)
    rate, reps, covered_chi2, covered_boot = 1.6, 300, 0, 0
    estimates = []
    for k in range(reps):
        groups = rng.integers(0, 20, size=400)
        excess = rng.exponential(1 / rate, size=400)
        a = D.tail_rate_interval(excess)  # independent: exact chi2 interval
        b = D.tail_rate_interval(excess, groups, bootstrap=400, seed=k)
        covered_chi2 += a["ci"][0] <= rate <= a["ci"][1]
        covered_boot += b["ci"][0] <= rate <= b["ci"][1]
        estimates.append(a["rate"])
        assert b["method"] == "snapshot bootstrap" and a["method"].startswith("chi2")
    assert 0.92 <= covered_chi2 / reps <= 0.98
    assert 0.89 <= covered_boot / reps <= 0.99
    # the MLE n/S has mean rate n/(n-1): within its standard error over 300 samples
    assert abs(np.mean(estimates) - rate * 400 / 399) < 3 * rate / math.sqrt(400 * reps)


def test_snapshot_bootstrap_covers_snapshot_to_snapshot_scatter():
    """Contacts of one snapshot share its force scale. With each snapshot's rate drawn around the
    run's (log-normal, sigma 0.3, independent snapshots), the chi2 interval, which counts contacts
    as independent, is far too narrow for the run's rate 1/E[1/rate_k]; the bootstrap over
    snapshots is not (measured: 0.43 and 0.92 for 30 snapshots; with 12 the bootstrap's 0.87 of
    blocks of 1 drops to 0.78, as stats.block_length gives white noise blocks of 2)."""
    rng = np.random.default_rng(5)
    rate, sigma, reps, cov_chi2, cov_boot = 1.5, 0.3, 200, 0, 0
    true = rate * math.exp(-(sigma**2) / 2)
    for k in range(reps):
        per = rate * np.exp(rng.normal(0, sigma, size=30))
        groups = np.repeat(np.arange(30), 120)
        excess = rng.exponential(1 / per[groups])
        a = D.tail_rate_interval(excess)
        b = D.tail_rate_interval(excess, groups, bootstrap=400, seed=k)
        cov_chi2 += a["ci"][0] <= true <= a["ci"][1]
        cov_boot += b["ci"][0] <= true <= b["ci"][1]
    assert cov_chi2 / reps < 0.6
    assert cov_boot / reps > 0.86


def _ar1(rng, n, phi):
    """A stationary AR(1) series of unit variance: autocorrelation phi^k, integrated time
    (1 + phi) / (1 - phi) samples."""
    z = np.empty(n)
    z[0] = rng.normal()
    for i in range(1, n):
        z[i] = phi * z[i - 1] + math.sqrt(1 - phi**2) * rng.normal()
    return z


def test_tail_rate_interval_follows_the_snapshots_correlation_in_time():
    """Snapshots of one run are correlated: here each snapshot's rate wanders slowly,
    log rate_k an AR(1) of sigma 0.3 and phi 0.8 (integrated autocorrelation time tau = 9
    snapshots), 400 snapshots of 100 contacts. Resampling snapshots independently gives an
    interval too narrow by ~sqrt(tau) against the true spread of the estimate (measured: 0.35 of
    it, coverage 0.49); the moving-block bootstrap, with its block from the series' own
    autocorrelation (median 14), is ~sqrt(tau) wider (measured: 2.3 times, 0.80 of the true
    spread, coverage 0.89 of a nominal 0.95: a block of 2 tau and a finite series cost a little)."""
    from couette_dem.stats.timeseries import block_indices

    rng = np.random.default_rng(7)
    rate, sigma, phi, n_snap, per, reps = 1.5, 0.3, 0.8, 400, 100, 150
    tau = (1 + phi) / (1 - phi)
    true = rate * math.exp(-(sigma**2) / 2)  # 1 / E[1 / rate_k], what sum(counts) / sum(excess) estimates
    labels = np.repeat(np.arange(n_snap), per)
    estimates, widths, iid_widths, covered, blocks = [], [], [], 0, []
    for k in range(reps):
        rates = rate * np.exp(sigma * _ar1(rng, n_snap, phi))
        excess = rng.exponential(1 / rates[labels])
        b = D.tail_rate_interval(excess, labels, bootstrap=300, seed=k)
        estimates.append(b["rate"])
        widths.append(b["ci"][1] - b["ci"][0])
        covered += b["ci"][0] <= true <= b["ci"][1]
        blocks.append(b.get("block"))
        # the same data resampled snapshot by snapshot, independently (blocks of 1)
        counts, sums = np.bincount(labels).astype(float), np.bincount(labels, weights=excess)
        idx = block_indices(n_snap, 300, 1, np.random.default_rng(k))
        lo, hi = np.quantile(counts[idx].sum(1) / sums[idx].sum(1), [0.025, 0.975])
        iid_widths.append(hi - lo)
    true_width = float(np.diff(np.quantile(estimates, [0.025, 0.975]))[0])
    assert np.median(iid_widths) / true_width < 0.45  # the scheme replaced: far too narrow
    assert 0.6 < np.median(widths) / true_width < 1.2
    assert 0.6 * math.sqrt(tau) < np.median(np.array(widths) / np.array(iid_widths)) < 1.2 * math.sqrt(tau)
    assert covered / reps > 0.78
    assert b["resampling"] == "moving-block over snapshots" and b["method"] == "snapshot bootstrap"
    assert 8 <= np.median(blocks) <= 30  # ~2 tau, from the data


def test_fit_tail_recovers_rate_and_beta_of_an_exponential():
    rng = np.random.default_rng(3)
    x = 1 + rng.exponential(1 / 1.7, size=20000)
    x = np.concatenate([x, rng.uniform(0, 1, size=20000)])
    labels = rng.integers(0, 10, size=x.size)
    fit = D.fit_tail(x, labels, bootstrap=300)
    assert fit["rate_ci"][0] < 1.7 < fit["rate_ci"][1]
    assert abs(fit["rate"] - 1.7) < 0.05
    assert abs(fit["beta"] - 1.0) < 3 * fit["beta_stderr"] + 0.02
    # a stretched tail (beta = 0.6) is told apart
    from scipy import stats as sps

    y = 1 + sps.weibull_min(0.6).rvs(20000, random_state=1)
    assert D.fit_tail(y, None, bootstrap=0)["beta"] < 0.8


def test_strong_network_of_an_exponential_distribution():
    """For p(f) = exp(-f): P(f > 1) = 1/e and the strong share = 2/e (mean of f over f > 1 is 2)."""
    f = np.random.default_rng(0).exponential(1.0, size=400000)
    s = network.strong_network(f * 3e-3)
    assert abs(s["fraction"] - math.exp(-1)) < 0.003
    assert abs(s["force_share"] - 2 * math.exp(-1)) < 0.004
    assert abs(s["mean_force"] - 3e-3) < 3e-5


def test_strong_network_stress_shares_of_a_hand_built_contact_set():
    """Four contacts, d = 2 mm: mean normal force 2 N, only the 5 N one is strong.
    Force share 5/8. Trace of the stress: sum |l| f_n = d + d + d + 1.5 d 5 = 10.5 d, the strong
    one's 7.5 d: pressure share 5/7. sigma_z,theta: sum l_z f_theta = 0.2 d - 0.1 d + 1.5 d 1.0,
    the strong one's 1.5 d: shear share 15/16. The same set turned to another azimuth gives the
    same shares (cylindrical components)."""
    from couette_dem.analysis.contacts import network as N

    g = S.CellGeometry(
        inner_radius=0.03,
        outer_radius=0.036,
        grain_diameter=0.002,
        plate_bead_diameter=0.002,
        plate_mass=0.05,
        n_plate=0,
        n_floor=0,
        n_grains=10,
    )
    d, vol = 0.002, 1e-6
    branch = np.array([[0, 0, d], [d, 0, 0], [0, 0, d], [0, 0, 1.5 * d]])
    force = np.array([[0, 0.2, 1.0], [1.0, 0, 0], [0, -0.1, 1.0], [0, 1.0, 5.0]])
    mid = np.tile([0.033, 0.0, 0.002], (4, 1))
    for angle in (0.0, 2.1):
        c, s_ = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
        x1 = (mid + 0.5 * branch) @ rot.T
        x2 = (mid - 0.5 * branch) @ rot.T
        pairs = _pairs_from(x1, x2, force @ rot.T)
        assert np.allclose(pairs.normal_force, [1, 1, 1, 5])
        res = S.analyze([pairs], g, bootstrap=0)  # what the command prints
        assert abs(res["strong_shear_stress_share"] - 1.5 / 1.6) < 1e-12
        assert abs(res["strong_pressure_share"] - 7.5 / 10.5) < 1e-12
        assert abs(res["strong_force_share"] - 5 / 8) < 1e-12
        sh = N.strong_stress_shares(pairs, vol)
        assert abs(sh["fraction"] - 0.25) < 1e-12
        assert abs(sh["force_share"] - 5 / 8) < 1e-12
        assert abs(sh["pressure_share"] - 7.5 / 10.5) < 1e-12
        assert abs(sh["shear_stress_share"] - 1.5 / 1.6) < 1e-12
        assert abs(sh["tensor"][2][1] - 1.6 * d / vol) < 1e-9 * 1.6 * d / vol
        # two snapshots through the run-level measures: the shares of the mean tensors
        net = N.network_measures([pairs, pairs], [None, None], [vol, 2 * vol])
        assert abs(net["strong_shear_stress_share"] - 1.5 / 1.6) < 1e-12
        assert abs(net["strong_pressure_share"] - 7.5 / 10.5) < 1e-12
        assert abs(net["strong_force_share"] - 5 / 8) < 1e-12


def test_fabric_isotropic_and_aligned_normals():
    rng = np.random.default_rng(2)
    n = rng.normal(size=(30000, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    iso = T.fabric(n)
    assert iso["anisotropy"] < 0.03
    assert abs(np.trace(np.array(iso["tensor"])) - 1) < 1e-12
    # a fraction p along +-z on top of isotropic: tensor p e_z e_z + (1-p) I/3, l1 - l3 = p
    p = 0.3
    k = int(p * len(n))
    m = n.copy()
    m[:k] = [0, 0, 1]
    m[: k // 2] = [0, 0, -1]
    al = T.fabric(m)
    assert abs(al["anisotropy"] - 2.5 * p) < 0.03
    assert abs(al["direction"][2]) > 0.999 and al["angle_from_vertical_deg"] < 3


def _sample_axisymmetric(rng, n, a, axis):
    """Unit vectors from P(n) = [1 + a (3 cos^2 chi - 1)] / (4 pi), chi the angle from ``axis``
    (rejection from the uniform sphere)."""
    top = 1 + 2 * a if a > 0 else 1 - a
    out, have = [], 0
    while have < n:
        v = rng.normal(size=(2 * n, 3))
        v /= np.linalg.norm(v, axis=1)[:, None]
        c = v @ axis
        keep = v[rng.uniform(size=len(v)) * top < 1 + a * (3 * c**2 - 1)]
        out.append(keep)
        have += len(keep)
    return np.concatenate(out)[:n]


@pytest.mark.parametrize("a", [0.4, 0.9])
def test_fabric_anisotropy_recovers_a_of_a_sampled_3d_distribution(a):
    """For P(n) ~ 1 + a (3 cos^2 chi - 1): <cos^2 chi> = 1/3 + 4a/15, the other eigenvalues
    1/3 - 2a/15, so (5/2)(l1 - l3) = a (the 2D 2 (l1 - l3) gives 0.8 a); about a tilted axis,
    200000 normals (measured scatter ~0.002)."""
    rng = np.random.default_rng(12)
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    fab = T.fabric(_sample_axisymmetric(rng, 200000, a, axis))
    assert abs(fab["anisotropy"] - a) < 0.015
    assert "5/2" in fab["anisotropy_convention"] and "3 cos^2" in fab["anisotropy_convention"]
    assert abs(abs(np.dot(fab["direction"], axis)) - 1) < 1e-3
    l1, _l2, l3 = fab["eigenvalues"]
    assert abs(l1 - (1 / 3 + 4 * a / 15)) < 0.004 and abs(l3 - (1 / 3 - 2 * a / 15)) < 0.004


def test_fabric_in_cylindrical_components_follows_the_azimuth():
    """Normals along e_theta at every azimuth: isotropic-looking in x, y, aligned in (r, theta, z)."""
    rng = np.random.default_rng(4)
    phi = rng.uniform(0, 2 * np.pi, 5000)
    pts = np.column_stack([0.04 * np.cos(phi), 0.04 * np.sin(phi), np.zeros_like(phi)])
    e_theta = np.column_stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)])
    # Cartesian: spread over the plane, eigenvalues (1/2, 1/2, 0)
    assert abs(T.fabric(e_theta)["anisotropy"] - 2.5 * 0.5) < 0.05
    cyl = T.fabric(e_theta, pts)
    assert abs(cyl["anisotropy"] - 2.5) < 1e-9  # parallel normals: (5/2) (1 - 0)
    assert abs(abs(cyl["direction"][1]) - 1) < 1e-9


def test_contact_stress_of_a_prescribed_state():
    """Isotropic branch vectors of length d and forces f = S l: sigma = N d^2 / (3 V) S^T."""
    rng = np.random.default_rng(8)
    d, n, volume = 0.002, 200000, 1e-5
    l = rng.normal(size=(n, 3))
    l *= d / np.linalg.norm(l, axis=1)[:, None]
    s_true = np.array([[5.0, 0.0, 0.4], [0.0, 4.0, -1.2], [0.3, -1.0, 9.0]])
    forces = l @ s_true.T
    pts = np.tile([0.04, 0.0, 0.003], (n, 1))  # on the +x axis: (r, theta, z) = (x, y, z)
    st = T.contact_stress(l, forces, pts, volume)
    expect = n * d**2 / (3 * volume) * s_true.T
    assert np.allclose(st["tensor"], expect, rtol=0, atol=0.02 * np.abs(expect).max())
    assert abs(st["shear_to_normal"] - expect[2, 1] / expect[2, 2]) < 0.01


def test_contact_stress_shear_under_a_turning_plate():
    """Vertical chains at all azimuths, each leaning towards +theta at the top: sigma_z,theta / sigma_zz
    = -F_t / F_n (compression positive), the same in every direction of the annulus."""
    phi = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    r, d, fn, ft = 0.033, 0.002, 2e-3, 6e-4
    lower = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full_like(phi, 0.001)])
    upper = lower + [0, 0, d]
    e_theta = np.column_stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)])
    # atom 1 below, atom 2 above: the upper one pushes it down and drags it towards +theta
    force_on_lower = ft * e_theta + [0, 0, -fn]
    pairs = _pairs_from(lower, upper, force_on_lower)
    vol = T.annulus_volume(0.03, 0.036, 0, 0.003)
    st = T.contact_stress(pairs.branch, pairs.force, pairs.midpoint, vol)
    assert abs(st["shear_to_normal"] - (-ft / fn)) < 1e-12
    assert abs(st["tensor"][2][2] - 360 * d * fn / vol) < 1e-9 * st["tensor"][2][2]
    assert abs(st["tensor"][1][2]) < 1e-12  # l_theta = 0
    # the normal force of a repulsive contact is positive
    assert np.all(pairs.normal_force > 0)


def test_plate_torque_of_known_contacts_and_both_orderings():
    """A bead of the plate (id 1) touched by grains at known points; the same contacts with the
    atoms swapped (the bead as atom 2) give the same torque."""
    rng = np.random.default_rng(1)
    n = 50
    radius = B.radii_by_id(5, 0, 200, 0.0012, 0.001)  # plate beads bigger than grains
    bead = np.column_stack(
        [0.033 * np.cos(np.linspace(0, 6, n)), 0.033 * np.sin(np.linspace(0, 6, n)), np.full(n, 0.006)]
    )
    normal = rng.normal(size=(n, 3))
    normal[:, 2] = -np.abs(normal[:, 2]) - 1
    normal /= np.linalg.norm(normal, axis=1)[:, None]  # from the bead towards the grain, downwards
    overlap = rng.uniform(1e-7, 2e-6, n)
    grain = bead + normal * (0.0012 + 0.001 - overlap)[:, None]
    f_on_bead = rng.normal(size=(n, 3)) * 1e-3
    # the contact point the engine uses, at r_bead - overlap/2 from the bead's centre
    c = bead + normal * (0.0012 - overlap / 2)[:, None]
    expected = float(np.sum(c[:, 0] * f_on_bead[:, 1] - c[:, 1] * f_on_bead[:, 0]))
    fn_bead = np.einsum("ij,ij->i", f_on_bead, -normal)[:, None] * -normal
    ft_bead = f_on_bead - fn_bead
    tq_bead = np.cross((c - bead), ft_bead)
    ids_bead = rng.integers(1, 6, n)
    ids_grain = rng.integers(6, 206, n)
    as1 = C.PairContacts(0, bead, grain, ids_bead, ids_grain, f_on_bead, tq_bead, overlap)
    # swapped: the grain is atom 1, its force is -F, its torque (r_g - overlap/2)/(r_b - overlap/2) tq
    tq_grain = tq_bead * ((0.001 - overlap / 2) / (0.0012 - overlap / 2))[:, None]
    as2 = C.PairContacts(0, grain, bead, ids_grain, ids_bead, -f_on_bead, tq_grain, overlap)
    for pairs in (as1, as2):
        t = B.plate_torque(pairs, 5, radius)
        assert abs(t["centre_torque"] - expected) < 1e-12 * abs(expected) + 1e-18
        assert abs(t["contact_point"] - expected) < 1e-12 * abs(expected) + 1e-18
        assert t["n_contacts"] == n
    with pytest.raises(InputDataError, match="plate-plate"):
        B.plate_torque(as1, 300, B.radii_by_id(300, 0, 10, 0.001, 0.001))


def test_atom_loads_newton_third_law_and_duplicates():
    x1 = np.array([[0, 0, 0.0], [0.002, 0, 0]])
    x2 = np.array([[0.002, 0, 0], [0.004, 0, 0]])
    f = np.array([[-1.0, 0.2, 0], [-0.5, 0, 0.1]])
    p = C.PairContacts(0, x1, x2, np.array([1, 2]), np.array([2, 3]), f, np.zeros((2, 3)), np.zeros(2))
    force, _ = B.atom_loads(p, 3, B.radii_by_id(0, 0, 3, 0.001, 0.001))
    assert np.allclose(force[1:], [[-1.0, 0.2, 0], [0.5, -0.2, 0.1], [0.5, 0, -0.1]])
    assert np.allclose(force.sum(axis=0), 0)
    assert B.duplicate_pairs(p) == 0
    q = C.PairContacts(
        0,
        *(np.concatenate([a, a[:1]]) for a in (x1, x2)),
        np.array([1, 2, 2]),
        np.array([2, 3, 1]),
        np.concatenate([f, f[:1]]),
        np.zeros((3, 3)),
        np.zeros(3),
    )
    assert B.duplicate_pairs(q) == 1


def test_effective_radius_and_friction():
    ri, ro = 0.03, 0.05
    r = np.linspace(ri, ro, 200001)
    numeric = np.trapezoid(r**2, r) / np.trapezoid(r, r)
    assert abs(effective_radius(ri, ro) - numeric) < 1e-9
    assert abs(S.effective_friction([-0.1, -0.3], 1.0, ri, ro) - 0.2 / (9.81 * numeric)) < 1e-9


def test_rfbm_loads_and_comparison():
    loads = S.rfbm_loads(100, 300, "exponential:scale=1", seed=1)
    assert loads.size > 1000 and abs(loads.mean() - 1) < 0.05
    x = np.random.default_rng(0).exponential(1.0, 6000)
    labels = np.repeat(np.arange(10), 600)
    cmp = D.compare_distributions(x, labels, np.random.default_rng(1).exponential(1.0, 6000), bootstrap=200)
    assert cmp["ks_distance"] < 0.04 and cmp["ks_distance_paper"] < 0.03
    assert abs(cmp["tail_rate_difference"]) < 2 * cmp["tail_rate_difference_halfwidth"] + 0.05
    far = D.compare_distributions(x, labels, np.full(100, 1.0) + np.linspace(0, 0.2, 100), bootstrap=50)
    assert far["ks_distance"] > 0.3


def test_rfbm_comparison_is_of_the_tails_above_the_mean():
    """Contacts and loads with the same tail above the mean (excess exponential of rate 2, the
    RFBM's) but different bodies below it (uniform against a narrow peak at 0.9): the tails are
    the same (KS distance ~0), however far apart the whole distributions are (KS ~0.5). Against
    the paper's exp(-x), the excess of rate 2 is at KS distance max(e^-y - e^-2y) = 1/4."""
    rng = np.random.default_rng(21)
    n = 40000
    tail_c = rng.uniform(size=n) < 0.35
    x = np.where(tail_c, 1 + rng.exponential(0.5, n), rng.uniform(0, 1, n))
    tail_l = rng.uniform(size=n) < 0.35
    loads = np.where(tail_l, 1 + rng.exponential(0.5, n), rng.normal(0.9, 0.02, n).clip(0, 0.99))
    labels = np.repeat(np.arange(40), n // 40)
    cmp = D.compare_distributions(x, labels, loads, bootstrap=200)
    from scipy import stats as sps

    assert sps.ks_2samp(x, loads).statistic > 0.4  # the whole distributions differ
    assert cmp["ks_distance"] < 0.03
    assert abs(cmp["ks_distance_paper"] - 0.25) < 0.015
    assert abs(cmp["loads_ks_distance_paper"] - 0.25) < 0.015
    assert abs(cmp["tail_rate_contacts"]["rate"] - 2) < 0.06 and abs(cmp["tail_rate_loads"]["rate"] - 2) < 0.06
    assert "tail" in cmp["compared"] and "RFBM" in cmp["reference"] and "q-model" in cmp["reference"]
    assert cmp["q_model_tail_rate"] == 2.0 and cmp["paper_tail_rate"] == 1.0
    # a different tail (rate 1.3) is told apart by the tail distance
    other = np.where(tail_l, 1 + rng.exponential(1 / 1.3, n), 0.5)
    assert D.compare_distributions(x, labels, other, bootstrap=50)["ks_distance"] > 0.1


# ======================================================= the small real files (tests/data/contacts)
def _data_geometry():
    return _geometry(DATA)


def test_real_rows_rebuild_the_engine_per_atom_forces():
    """Setup snapshot: atom 1 gets F and T, atom 2 gets -F and (c2/c1) T; with the wall rows and
    gravity this is each particle's force and torque as the engine dumped it, to round-off."""
    g = _data_geometry()
    pairs = C.pair_contacts(dumps.read_snapshots(DATA / "exact_contacts.dump")[0])
    walls = C.wall_contacts(dumps.read_snapshots(DATA / "exact_wall_contacts.dump")[0])
    atoms = dumps.read_snapshots(DATA / "exact_atoms.dump")[0]
    assert pairs.step == walls.step == atoms.step
    n = g.n_plate + g.n_floor + g.n_grains
    f, t = B.atom_loads(pairs, n, g.radius_by_id, walls)
    ids, fa, ta = _atom_arrays(atoms)
    fa = fa.copy()
    fa[:, 2] += 9.81 * atoms["mass"]
    free = atoms["type"] == 2
    scale = np.abs(pairs.force).max()
    assert np.abs(fa[free] - f[ids[free]]).max() < 1e-12 * scale
    assert np.abs(ta[free] - t[ids[free]]).max() < 1e-12 * np.abs(pairs.torque).max()
    # a broken rule (atom 2 getting +F) is far off: the test can fail
    bad = np.zeros_like(f)
    np.add.at(bad, pairs.id1, pairs.force)
    np.add.at(bad, pairs.id2, pairs.force)
    assert np.abs(fa[free] - bad[ids[free]]).max() > 0.1 * scale
    assert B.duplicate_pairs(pairs) == 0


def test_real_plate_torque_equals_the_engine_sum():
    step, engine = _exact_torque(DATA)
    g = _data_geometry()
    pairs = C.pair_contacts(dumps.read_snapshots(DATA / "exact_contacts.dump")[0])
    assert pairs.step == step
    t = B.plate_torque(pairs, g.n_plate, g.radius_by_id)
    assert abs(t["centre_torque"] / engine - 1) < 1e-9
    assert abs(t["contact_point"] / engine - 1) < 1e-9
    assert abs(t["centres_only"] / engine - 1) > 1e-3  # the contact torques matter


def test_real_walls_carry_the_weight_of_a_static_bed():
    g = _data_geometry()
    walls = C.wall_contacts(dumps.read_snapshots(DATA / "static_wall_contacts.dump")[0])
    atoms = dumps.read_snapshots(DATA / "exact_atoms.dump")[0]
    weight = 9.81 * float(atoms["mass"][atoms["type"] != 3].sum())
    assert abs(weight / g.weight - 1) < 1e-9  # the plate's mass is in its beads
    assert abs(B.vertical_support(walls) / weight - 1) < 0.01
    # at any moment, sheared too: support - weight = the total vertical force (m a) of the atoms
    sheared = C.wall_contacts(dumps.read_snapshots(DATA / "exact_wall_contacts.dump")[0])
    assert abs((B.vertical_support(sheared) - weight) - atoms["fz"].sum()) < 1e-9 * weight


def test_real_run_analysis(tmp_path):
    folder = _data_run_folder(tmp_path)
    from couette_dem.runs.contacts import load_contact_run as load_run

    run = load_run(folder)
    # the bed is ~2 layers: a band of 1.5 mm under the plate's bead centres holds the plate's
    # contacts and those of the top layer
    res = S.analyze(run["pairs"], run["geometry"], walls=run["walls"], trace=run["trace"], bootstrap=200, band=0.0015)
    assert res["n_snapshots"] == 3
    assert 0 < res["strong_fraction"] < 0.6 and 0.4 < res["strong_force_share"] < 1
    # one bead size: every branch vector is ~d long, so the trace's share is the force share
    for block in (res, res["band"]):
        assert abs(block["strong_pressure_share"] - block["strong_force_share"]) < 0.01
        assert 0.5 < block["strong_shear_stress_share"] < 1.2
    assert res["band_source"] == "given"
    tc = res["torque_check"]
    # against the trace: the dump evaluates the damping with the step's final velocities, the
    # trace sums the forces of the step (velocities half a step older): ~1e-3 of the sum of the
    # terms; swapping atoms 1 and 2 or taking the wrong plate ids gives errors of order 1
    assert abs(tc["relative_error"]) < 0.05 and tc["error_over_term_sum"] < 5e-3
    assert tc["centres_only_relative_error"] > 1e-3
    assert res["band"]["n_contacts_mean"] < res["n_contacts_mean"]
    # the stress under the plate carries its weight: sigma_zz ~ M g / A within the band's scatter
    area = math.pi * (0.036**2 - 0.03**2)
    szz = res["band"]["stress"]["tensor"][2][2]
    assert 0.3 < szz / (0.05 * 9.81 / area) < 3


def _data_run_folder(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    for name in ("contacts.dump", "wall_contacts.dump", "trace.h5", "provenance.json", "scene.toml"):
        shutil.copy(DATA / name, folder / name)
    return folder


def test_cli_contacts_json_h5_and_plots(tmp_path, capsys):
    folder = _data_run_folder(tmp_path)
    png = tmp_path / "forces.png"
    assert (
        main(
            [
                "contacts",
                str(folder),
                "--json",
                "--plot",
                str(png),
                "--bootstrap",
                "100",
                "--fbm-bundles",
                "300",
                "--vtk",
                str(tmp_path / "net.vtp"),
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    for key in (
        "n_snapshots",
        "n_contacts_mean",
        "normal_force",
        "strong_fraction",
        "strong_force_share",
        "fabric",
        "stress",
        "torque_check",
        "band",
        "rfbm",
    ):
        assert key in out
    for key in ("mean", "tail_rate", "tail_rate_ci", "tail_beta"):
        assert key in out["normal_force"] and key in out["band"]["normal_force"]
    assert set(out["fabric"]) >= {"anisotropy", "direction"}
    assert set(out["stress"]) >= {"tensor", "shear_to_normal"}
    assert out["torque_check"]["relative_error"] is not None
    assert png.stat().st_size > 10000
    back = storage.read_contacts(folder / "contacts.h5")
    first = C.pair_contacts(dumps.read_snapshots(folder / "contacts.dump")[0])
    assert len(back["pairs"]) == 3 and len(back["walls"]) == 3
    assert np.array_equal(back["pairs"][0].force, first.force) and np.array_equal(back["pairs"][0].id2, first.id2)
    import h5py

    with h5py.File(folder / "contacts.h5") as h5:
        assert h5["pairs"][sorted(h5["pairs"])[0]]["force"].attrs["unit"] == "N"
    import pyvista as pv

    net = pv.read(str(tmp_path / "net.vtp"))
    assert net.n_cells == len(dumps.read_snapshots(folder / "contacts.dump")[-1])
    assert "normal_force" in net.cell_data


def _layered_pairs(rng, step, n=90):
    """Vertical contacts at uniform heights 0.5-4.5 mm, exponential normal forces, at random
    azimuths of the annulus."""
    phi = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(0.0005, 0.0045, n)
    mid = np.column_stack([0.033 * np.cos(phi), 0.033 * np.sin(phi), z])
    half = np.array([0, 0, 0.001])
    force = np.column_stack([np.zeros(n), np.zeros(n), rng.exponential(1e-3, n)])
    return _pairs_from(mid + half, mid - half, force, step=step)


def test_band_comes_from_the_measured_shear_profile():
    """With a measured shear band the contacts analysed apart are those between its z10 and z90,
    in the annulus volume between them; without one, 2 d under the plate; a given thickness wins."""
    rng = np.random.default_rng(3)
    pairs = [_layered_pairs(rng, step) for step in (10, 20, 30)]
    g = S.CellGeometry(
        inner_radius=0.03,
        outer_radius=0.036,
        grain_diameter=0.002,
        plate_bead_diameter=0.002,
        plate_mass=0.05,
        n_plate=0,
        n_floor=0,
        n_grains=10,
    )
    z10, z90 = 0.00124, 0.00316
    res = S.analyze(pairs, g, shear_band={"z10": z10, "z90": z90, "center": 1.1, "width": 0.96}, bootstrap=0)
    assert res["band_source"] == "profile" and "z10" in res["band_note"]
    assert abs(res["band"]["thickness"] - (z90 - z10)) < 1e-15
    assert res["band"]["z_range"] == [[z10, z90]] * 3
    inside = [(p.midpoint[:, 2] >= z10) & (p.midpoint[:, 2] <= z90) for p in pairs]
    assert res["band"]["n_contacts_mean"] == np.mean([m.sum() for m in inside])
    volume = math.pi * (0.036**2 - 0.03**2) * (z90 - z10)
    szz = np.mean([np.sum(p.branch[m, 2] * p.force[m, 2]) / volume for p, m in zip(pairs, inside)])
    assert abs(res["band"]["stress"]["tensor"][2][2] / szz - 1) < 1e-12
    # no profile (or one without a band): the fixed 2 d under the plate (here the highest contact)
    for shear_band, why in ((None, "no particle snapshots"), ({"z10": None, "z90": None}, "no band")):
        fixed = S.analyze(pairs, g, shear_band=shear_band, bootstrap=0)
        assert fixed["band_source"] == "fixed" and why in fixed["band_note"]
        assert abs(fixed["band"]["thickness"] - 0.004) < 1e-15
        top = float(pairs[0].midpoint[:, 2].max())
        assert np.allclose(fixed["band"]["z_range"][0], [top - 0.004, top])
    given = S.analyze(pairs, g, band=0.001, shear_band={"z10": z10, "z90": z90}, bootstrap=0)
    assert given["band_source"] == "given" and abs(given["band"]["thickness"] - 0.001) < 1e-15


def _particle_dump(path, layers, omega_plate=0.2, plate_z=0.00443, n_per=80, seed=0):
    """Two snapshots of a hand-made bed: plate beads (type 1) at ``plate_z`` turning at
    ``omega_plate`` (rad/s), and layers (height m, angular velocity over the plate's) of free
    grains turning rigidly, ``n_per`` atoms each at random places in the annulus."""
    rng = np.random.default_rng(seed)
    rows, pid = [], 1
    for z, u, kind in [(plate_z, 1.0, 1)] + [(z, u, 2) for z, u in layers]:
        phi, r = rng.uniform(0, 2 * np.pi, n_per), rng.uniform(0.031, 0.035, n_per)
        x, y, om = r * np.cos(phi), r * np.sin(phi), u * omega_plate
        for k in range(n_per):
            rows.append(" ".join(f"{v:.17g}" for v in (pid, kind, x[k], y[k], z, -om * y[k], om * x[k], 0.0, 0.001)))
            pid += 1
    head = "ITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff ff\n-0.04 0.04\n-0.04 0.04\n0 0.01\n"
    Path(path).write_text(
        "".join(
            f"ITEM: TIMESTEP\n{step}\n"
            + head.format(len(rows))
            + "ITEM: ATOMS id type x y z vx vy vz radius\n"
            + "\n".join(rows)
            + "\n"
            for step in (100, 200)
        )
    )


def test_cli_contacts_band_from_particle_snapshots(tmp_path, capsys):
    """A run folder with particle snapshots: three layers of grains at 1.0, 2.2 and 3.4 mm turning
    at 0, 0.5 and 1 times the plate. From the top, u falls to 0.9 at 3.4 - 1.2 (0.1/0.5) = 3.16 mm
    and to 0.1 at 2.2 - 1.2 (0.4/0.5) = 1.24 mm: the band holds the contacts between those heights.
    Without the snapshots: 2 d under the plate."""
    folder = _data_run_folder(tmp_path)
    _particle_dump(folder / "particles.dump", [(0.001, 0.0), (0.0022, 0.5), (0.0034, 1.0)])
    assert main(["contacts", str(folder), "--json", "--bootstrap", "20", "--fbm-bundles", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["band_source"] == "profile"
    assert abs(out["band"]["thickness"] - 0.00192) < 1e-12
    assert np.allclose(out["band"]["z_range"][0], [0.00124, 0.00316], rtol=0, atol=1e-12)
    assert out["band"]["profile"]["particle_file"].endswith("particles.dump")
    pairs = [C.pair_contacts(sn) for sn in dumps.read_snapshots(folder / "contacts.dump")]
    inside = [np.count_nonzero((p.midpoint[:, 2] >= 0.00124) & (p.midpoint[:, 2] <= 0.00316)) for p in pairs]
    assert abs(out["band"]["n_contacts_mean"] - np.mean(inside)) < 1e-9
    assert 50 < np.mean(inside) < 0.9 * np.mean([len(p) for p in pairs])  # a real selection
    (folder / "particles.dump").unlink()
    assert main(["contacts", str(folder), "--json", "--bootstrap", "20", "--fbm-bundles", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["band_source"] == "fixed" and abs(out["band"]["thickness"] - 0.004) < 1e-12


def test_force_network_png(tmp_path):
    from couette_dem.presentation import contact_figures as reports

    pairs = C.pair_contacts(dumps.read_snapshots(DATA / "exact_contacts.dump")[0])
    png = tmp_path / "network.png"
    try:
        reports.plot_force_network(pairs, png)
    except Exception as err:  # pragma: no cover - depends on the machine's OpenGL
        if "display" in str(err).lower() or "opengl" in str(err).lower():
            pytest.skip(f"off-screen rendering is not available here: {err}")
        raise
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB"))
    assert img.shape[0] > 500 and (img < 200).any(axis=2).mean() > 0.01  # something was drawn


def test_cli_errors_name_the_file(tmp_path, capsys):
    assert main(["contacts", str(tmp_path / "nowhere")]) == 2
    assert "no run folder" in capsys.readouterr().err
    folder = _data_run_folder(tmp_path)
    (folder / "contacts.dump").write_text("")
    assert main(["contacts", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "contacts.dump: no snapshots" in err
    (folder / "contacts.dump").unlink()
    assert main(["contacts", str(folder)]) == 2
    assert "no contact dump at" in capsys.readouterr().err
    shutil.copy(DATA / "contacts_truncated.dump", folder / "contacts.dump")
    assert main(["contacts", str(folder)]) == 2
    assert "truncated" in capsys.readouterr().err
    shutil.copy(DATA / "contacts.dump", folder / "contacts.dump")
    (folder / "provenance.json").write_text("{}")
    assert main(["contacts", str(folder)]) == 2
    assert "lacks the plan's timestep" in capsys.readouterr().err


def test_layout_errors():
    snap = dumps.read_snapshots(DATA / "exact_atoms.dump")[0]
    with pytest.raises(ReadError, match="dump local"):
        C.pair_contacts(snap)
    walls = dumps.read_snapshots(DATA / "exact_wall_contacts.dump")[0]
    pairs = C.pair_contacts(dumps.read_snapshots(DATA / "exact_contacts.dump")[0])
    assert len(C.wall_contacts(walls)) == len(walls)
    fake = dumps.Snapshot(
        step=1,
        kind="entries",
        columns=tuple(f"c_x[{k}]" for k in range(1, 13)),
        data=np.zeros((2, 12)),
        box=np.zeros((3, 2)),
    )
    with pytest.raises(ReadError, match="16 columns"):
        C.pair_contacts(fake)
    bad = dumps.Snapshot(
        step=1, kind="entries", columns=C.PAIR_COLUMNS, data=np.full((1, 16), 0.5), box=np.zeros((3, 2))
    )
    with pytest.raises(ReadError, match="not integers"):
        C.pair_contacts(bad)
    assert len(pairs) > 100


# ===================================================================== the real engine
@pytest.fixture(scope="module")
def engine_run(tmp_path_factory):
    return make_contact_run(tmp_path_factory.mktemp("contacts_engine"))


@pytest.mark.engine
def test_engine_dumps_leave_the_trajectory_unchanged(engine_run):
    assert (engine_run / "trace.txt").read_text() == (engine_run / "trace_first_run.txt").read_text()


@pytest.mark.engine
def test_engine_snapshots_and_rows(engine_run):
    prov = json.loads((engine_run / "provenance.json").read_text())
    d, cd = prov["derived"], prov["cell_data"]
    every = 10 * d["sample_every_steps"]
    snaps = dumps.read_snapshots(engine_run / "contacts.dump")
    steps = [s.step for s in snaps]
    start, end = d["measure_start_step"], d["measure_start_step"] + d["measure_steps"]
    assert steps == [k for k in range(start + 1, end + 1) if k % every == 0]
    n_plate, n_floor = cd["n_plate"], cd["n_floor"]
    for s in snaps:
        p = C.pair_contacts(s)
        assert B.duplicate_pairs(p) == 0
        assert np.all(p.overlap > 0)  # touching pairs only
        kind = lambda i: np.where(i <= n_plate, 1, np.where(i <= n_plate + n_floor, 3, 2))  # noqa: E731
        k1, k2 = kind(p.id1), kind(p.id2)
        excluded = ((k1 == 1) & (k2 == 1)) | ((k1 == 3) & (k2 == 3)) | ((k1 + k2 == 4) & (k1 != k2))
        assert not excluded.any()
    walls = dumps.read_snapshots(engine_run / "wall_contacts.dump")
    assert [w.step for w in walls] == steps


@pytest.mark.engine
def test_engine_newton_third_law_row_by_row(engine_run):
    g = _geometry(engine_run)
    pairs = C.pair_contacts(dumps.read_snapshots(engine_run / "exact_contacts.dump")[0])
    walls = C.wall_contacts(dumps.read_snapshots(engine_run / "exact_wall_contacts.dump")[0])
    atoms = dumps.read_snapshots(engine_run / "exact_atoms.dump")[0]
    f, t = B.atom_loads(pairs, g.n_plate + g.n_floor + g.n_grains, g.radius_by_id, walls)
    ids, fa, ta = _atom_arrays(atoms)
    fa = fa.copy()
    fa[:, 2] += 9.81 * atoms["mass"]
    free = atoms["type"] == 2
    assert np.abs(fa[free] - f[ids[free]]).max() < 1e-12 * np.abs(pairs.force).max()
    assert np.abs(ta[free] - t[ids[free]]).max() < 1e-12 * np.abs(pairs.torque).max()
    plate = (atoms["type"] == 1) & ~np.isin(
        ids, json.loads((engine_run / "provenance.json").read_text())["cell_data"]["driver_ids"]
    )
    assert np.abs(fa[plate] - f[ids[plate]]).max() < 1e-12 * np.abs(pairs.force).max()


@pytest.mark.engine
def test_engine_torque_balance(engine_run):
    g = _geometry(engine_run)
    step, engine = _exact_torque(engine_run)
    exact = C.pair_contacts(dumps.read_snapshots(engine_run / "exact_contacts.dump")[0])
    t = B.plate_torque(exact, g.n_plate, g.radius_by_id)
    assert exact.step == step
    assert abs(t["centre_torque"] / engine - 1) < 1e-9 and abs(t["contact_point"] / engine - 1) < 1e-9
    # against the trace at the dump steps: the damping differs (velocities half a step apart,
    # measured up to ~1 % of the sum of the terms' magnitudes; without damping it is exact, below)
    trace = np.loadtxt(engine_run / "trace.txt")
    torque_at = dict(zip(trace[:, 0].astype(int), trace[:, 4]))
    pairs = [C.pair_contacts(s) for s in dumps.iter_snapshots(engine_run / "contacts.dump")]
    check = S.torque_check(pairs, g.n_plate, g.radius_by_id, {p.step: torque_at[p.step] for p in pairs})
    assert abs(check["relative_error"]) < 0.1 and check["error_over_term_sum"] < 0.03
    last = (pairs[-1].step, check["contact_torque_contacts"][-1])
    # a dump at the run's last step is evaluated as the setup snapshot that follows: identical values
    if last[0] == step:
        assert abs(last[1] / t["centre_torque"] - 1) < 1e-12


@pytest.fixture(scope="module")
def undamped_run(engine_run, tmp_path_factory):
    """The same deck with restitution 1 (no velocity damping in any contact), run again."""
    out = tmp_path_factory.mktemp("contacts_undamped")
    for p in engine_run.iterdir():
        if p.suffix in (".stl", ".json", ".toml"):
            shutil.copy(p, out / p.name)
    (out / "restart").mkdir()
    deck = re.sub(
        r"(coefficientRestitution peratomtypepair 4)( \S+)+",
        lambda m: m.group(1) + " 1.0" * 16,
        (engine_run / "in.couette").read_text(),
    )
    (out / "in.couette").write_text(deck)
    res = subprocess.run(
        ["liggghts", "-in", "in.couette", "-echo", "none"],
        cwd=out,
        env=_engine_env(),
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
    )
    assert res.returncode == 0, res.stdout[-2000:]
    return out


@pytest.mark.engine
def test_engine_torque_balance_is_exact_without_damping(undamped_run):
    """Without damping the forces do not depend on the velocities: the dumped contacts give the
    trace's contact torque at every dump step to the 15 digits the trace prints."""
    g = _geometry(undamped_run)
    trace = np.loadtxt(undamped_run / "trace.txt")
    torque_at = dict(zip(trace[:, 0].astype(int), trace[:, 4]))
    pairs = [C.pair_contacts(s) for s in dumps.iter_snapshots(undamped_run / "contacts.dump")]
    assert len(pairs) >= 5
    check = S.torque_check(pairs, g.n_plate, g.radius_by_id, {p.step: torque_at[p.step] for p in pairs})
    assert abs(check["relative_error"]) < 1e-9
    assert check["centres_only_relative_error"] > 1e-4  # the contact torques are in it


@pytest.mark.engine
def test_engine_weight_balance(engine_run):
    g = _geometry(engine_run)
    walls = C.wall_contacts(dumps.read_snapshots(engine_run / "static_wall_contacts.dump")[0])
    atoms = dumps.read_snapshots(engine_run / "static_atoms.dump")[0]
    assert abs(B.vertical_support(walls) / g.weight - 1) < 0.01
    sheared = C.wall_contacts(dumps.read_snapshots(engine_run / "exact_wall_contacts.dump")[0])
    a = dumps.read_snapshots(engine_run / "exact_atoms.dump")[0]
    assert abs(B.vertical_support(sheared) - g.weight - a["fz"].sum()) < 1e-9 * g.weight
    assert atoms.step > a.step


@pytest.mark.engine
def test_engine_cli(engine_run, capsys):
    assert main(["contacts", str(engine_run), "--json", "--bootstrap", "100", "--fbm-bundles", "200"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_snapshots"] >= 5
    assert abs(out["torque_check"]["relative_error"]) < 0.1


if __name__ == "__main__":  # regenerate tests/data/contacts
    import argparse
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--make-data", metavar="DIR", required=True)
    target = Path(ap.parse_args().make_data)
    target.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = make_contact_run(tmp, every_samples=20)
        for name in (
            "contacts.dump",
            "wall_contacts.dump",
            "exact_contacts.dump",
            "exact_wall_contacts.dump",
            "exact_atoms.dump",
            "static_wall_contacts.dump",
            "trace.h5",
            "provenance.json",
            "scene.toml",
        ):
            shutil.copy(folder / name, target / name)
        step, torque = _exact_torque(folder)
        (target / "exact_torque.txt").write_text(f"COUETTE_EXACT_TORQUE {step} {torque!r}\n")
    # the broken files: see the README
    lines = (target / "contacts.dump").read_bytes().split(b"\n")
    second = [i for i, ln in enumerate(lines) if ln == b"ITEM: TIMESTEP"][1]
    (target / "contacts_truncated.dump").write_bytes(
        b"\n".join(lines[: second + 9 + 300]) + b"\n" + lines[second + 9 + 300][:37]
    )
    first = lines[:second]
    row = first[208].split(b" ")
    row[9] = b"1.0.5e-3"
    first[208] = b" ".join(row)
    (target / "contacts_malformed.dump").write_bytes(b"\n".join(first) + b"\n")
    import gzip

    (target / "contacts.dump.gz").write_bytes(gzip.compress((target / "contacts.dump").read_bytes(), 9, mtime=0))
    print(f"wrote {target}")
