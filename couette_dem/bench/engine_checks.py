"""The figures behind the engine tests, measured in one run (``scripts/engine_checks.py``,
about 2-3 min on 2 cores):

- calibration (no grains): period of the deflection against 2 pi sqrt(I/kappa) and the drift of
  its amplitude over 5 periods, for two (I, kappa) pairs (:data:`CALIBRATIONS`);
- tiny sheared bed: eq. 1 (I theta'' + kappa (theta - omega0 t), theta'' from the sampled
  angular velocity) against the directly summed contact torque;
- the same bed on 2 MPI ranks: mean torques and their block standard errors, serial vs MPI;
- wall time and atom-steps per second of each run.

The scenes are the shipped ones of :mod:`couette_dem.scene.library`, which the engine tests run too.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from couette_dem.analysis import storage
from couette_dem.analysis.torque import checks
from couette_dem.runs.run import run_scene
from couette_dem.scene import library as scenes
from couette_dem.stats.timeseries import block_standard_error

#: the calibration's (plate mass kg, moment of inertia kg m2, spring constant N m/rad)
CALIBRATIONS = ((0.3, 4e-4, 0.15), (0.2, 2.5e-4, 0.4))


def _run(base: str, out: Path, ranks: int | None = None, **overrides):
    scene, text = scenes.scene(base, **overrides)
    outcome = run_scene(scene, out, scene_text=text, ranks=ranks, progress=False, plot=False)
    return scene, storage.read_trace(out), outcome


def _throughput(outcome) -> dict:
    return {"wall_s": outcome.wall_time, "atom_steps_per_s": outcome.atom_steps_per_second}


def engine_checks(root: Path) -> dict:
    """Run the checks' scenes in the folder ``root`` (one run folder each): ``calibration`` (per
    pair: ``I``, ``kappa``, the expected period s and the oscillator's errors),
    ``reconstruction`` (eq. 1 against the contact torque, N m), ``serial_vs_mpi`` (means and
    block standard errors, SI units) and ``runs`` (wall s, atom-steps/s)."""
    report: dict = {"calibration": [], "runs": {}}
    for k, (mass, inertia, kappa) in enumerate(CALIBRATIONS):
        period = 2 * math.pi * math.sqrt(inertia / kappa)
        scene, tr, outcome = _run(
            "calibration",
            root / f"cal{k}",
            plate__mass=mass,
            plate__moment_of_inertia=inertia,
            drive__spring_constant=kappa,
            run__measure_time=round(5.3 * period, 3),
        )
        fig = checks.oscillator_figures(tr["time"], tr["deflection"], inertia, kappa, scene.drive.omega)
        report["calibration"].append(
            {
                "I": inertia,
                "kappa": kappa,
                "period_expected_s": period,
                **{k_: fig[k_] for k_ in ("period_relative_error", "amplitude_drift", "amplitude_vs_analytic")},
            }
        )
        report["runs"][f"cal{k}"] = _throughput(outcome)
    traces = {}
    for name, ranks in (("serial", 1), ("mpi2", 2)):
        scene, tr, outcome = _run("tiny_bed", root / name, ranks=ranks)
        traces[name] = tr
        report["runs"][name] = _throughput(outcome)
    tr = traces["serial"]
    fr = checks.eq1_reaction_torque(tr)
    ct = tr["contact_torque"]
    report["reconstruction"] = {
        "correlation": float(np.corrcoef(fr[1:-1], ct[1:-1])[0, 1]),
        "mean_eq1": float(fr[1:-1].mean()),
        "mean_contact": float(ct[1:-1].mean()),
    }
    report["serial_vs_mpi"] = {
        name: {f"{k}_mean": float(v[name].mean()) for k, v in traces.items()}
        | {f"{k}_block_se": block_standard_error(v[name]) for k, v in traces.items()}
        for name in ("contact_torque", "spring_torque", "plate_height")
    }
    return report
