"""The typed records the verbs of :mod:`couette_dem.api` return.

Each analysis record has its headline numbers as fields (SI units, NaN where undefined) and under
``data`` the whole result exactly as the command's ``--json`` prints it (NaN and infinities as
None), so that a number not promoted to a field is still there, and the record can grow fields
without changing what ``data`` holds.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.analysis.storage import Trace
from couette_dem.common import jsonio
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.provenance import Provenance
from couette_dem.runs.record import RunCost, RunRecord
from couette_dem.runs.run import RunOutcome
from couette_dem.scene.config import Scene
from couette_dem.scene.plan import Plan


@dataclass(frozen=True)
class ScenePlan:
    """A scene's plan and what ``couette-dem check`` prints of it.

    Attributes
    ----------
    plan : Plan
        Every derived number of the scene (:class:`couette_dem.scene.plan.Plan`; SI units).
    report : dict
        JSON-ready, as ``couette-dem check SCENE --json`` prints it: the plan's summary, the
        predicted wall times (s), memory (MB), disk (MB) and core-hours, and under ``settings``
        the machine's engine, launcher, bed store and cache.
    """

    plan: Plan
    report: dict[str, Any]

    @property
    def predicted_wall_time(self) -> float:
        """Predicted wall time of the whole run, bed preparation included, s."""
        return float(self.report["predicted_wall_time"])


@dataclass(frozen=True)
class Run:
    """A run folder, opened: its typed record and its trace, read once.

    Attributes
    ----------
    record : RunRecord
        What the folder records (:class:`couette_dem.runs.record.RunRecord`): the scene, the
        plan's numbers, the engine's invocations (wall times s, memory MB), the prepared bed,
        ``cost()`` (core-seconds) and ``trace()``.
    trace : Trace or None
        The trace (:class:`couette_dem.analysis.storage.Trace`: arrays in SI units, e.g.
        ``trace["time"]`` s, ``trace["contact_torque"]`` N m), None before the run has finished.
    outcome : RunOutcome or None
        What :func:`run` measured of the engine (wall time s, atom-steps), None for a folder
        opened by :func:`open_run`.
    """

    record: RunRecord
    trace: Trace | None
    outcome: RunOutcome | None = None

    def __fspath__(self) -> str:
        return os.fspath(self.record.path)

    @property
    def folder(self) -> RunFolder:
        """The folder and the paths and readers of its files (:class:`couette_dem.runs.folder.RunFolder`)."""
        return RunFolder(self.record.path)

    @property
    def path(self) -> Path:
        """The run folder."""
        return self.record.path

    @property
    def scene(self) -> Scene:
        """The run's scene, from the folder's copy (SI units)."""
        return self.record.scene

    @property
    def provenance(self) -> Provenance:
        """``provenance.json``, typed (:class:`couette_dem.runs.record.Provenance`; empty when
        the folder has none yet)."""
        return self.record.provenance

    @property
    def finished(self) -> bool:
        """Whether the run ended: its trace written and its provenance closed."""
        return self.trace is not None and self.record.finished

    def plan(self) -> Plan:
        """The run's plan, with the MPI ranks it ran on (:meth:`RunFolder.plan`)."""
        return self.folder.plan()

    def cost(self) -> RunCost:
        """Engine time of the run and of its bed (:meth:`couette_dem.runs.record.RunRecord.cost`)."""
        return self.record.cost()


def _number(value: Any) -> float:
    """A float of the JSON-ready result, NaN where it holds None (undefined)."""
    return math.nan if value is None else float(value)


@dataclass(frozen=True)
class TorqueStatistics:
    """The torque statistics of a trace (``couette-dem analyze``).

    Attributes
    ----------
    preferred : str
        The shape of |f|: 'lognormal', 'reflected_lognormal', 'gaussian' or 'undecided'
        (:data:`couette_dem.stats.shape.VERDICTS`).
    n_samples : int
        Samples analysed (after ``skipped_s``).
    skipped_s : float
        Start of the trace left out, s.
    mean, std : float
        Mean and standard deviation of the torque magnitude |f| = -f_r, N m.
    skewness : float
        Skewness of |f| (dimensionless).
    effective_sample_size : float
        Independent samples the shape decision counts.
    n_slips : int
        Slips of the plate.
    data : dict
        The whole result, as ``couette-dem analyze --json`` prints it (torques N m, times s).
    """

    preferred: str
    n_samples: int
    skipped_s: float
    mean: float
    std: float
    skewness: float
    effective_sample_size: float
    n_slips: int
    data: dict[str, Any]

    @classmethod
    def from_result(cls, result: dict) -> TorqueStatistics:
        """The record of :func:`couette_dem.runs.analyses.analyze_run`'s result."""
        data = jsonio.jsonable(result)
        torque = data["reaction_torque"]
        return cls(
            preferred=data["preferred"],
            n_samples=data["n_samples"],
            skipped_s=_number(data["skipped_s"]),
            mean=_number(torque["mean"]),
            std=_number(torque["std"]),
            skewness=_number(torque["skewness"]),
            effective_sample_size=_number(data["effective_sample_size"]),
            n_slips=data["n_slips"],
            data=data,
        )


@dataclass(frozen=True)
class ShapeVerdict:
    """The shape of a column of values (``couette-dem fit``).

    Attributes
    ----------
    preferred : str
        'lognormal', 'reflected_lognormal', 'gaussian' or 'undecided'.
    n : int
        Values fitted.
    mean, std : float
        Their mean and standard deviation, in the values' unit (magnitudes when all were <= 0).
    skewness : float
        Their skewness (dimensionless).
    effective_sample_size : float
        Independent values the decision counts (``n`` with ``independent``).
    data : dict
        The whole result, as ``couette-dem fit --json`` prints it.
    """

    preferred: str
    n: int
    mean: float
    std: float
    skewness: float
    effective_sample_size: float
    data: dict[str, Any]

    @classmethod
    def from_result(cls, result: dict) -> ShapeVerdict:
        """The record of :func:`couette_dem.runs.analyses.fit_values`'s result."""
        data = jsonio.jsonable(result)
        summary = data["summary"]
        return cls(
            preferred=data["preferred"],
            n=summary["n"],
            mean=_number(summary["mean"]),
            std=_number(summary["std"]),
            skewness=_number(summary["skewness"]),
            effective_sample_size=_number(data["effective_sample_size"]),
            data=data,
        )


@dataclass(frozen=True)
class BedProfile:
    """Where the bed shears (``couette-dem profile``), time-averaged over the particle snapshots.

    Attributes
    ----------
    n_snapshots : int
        Snapshots averaged.
    z : numpy.ndarray
        Height of each bin's centre above the floor, m.
    v_theta : numpy.ndarray
        Grains' angular velocity over the plate's in each bin (dimensionless).
    phi : numpy.ndarray
        Packing fraction of each bin (dimensionless).
    band_center, band_width : float
        Centre and width of the shear band, grain diameters.
    inertial_number : float
        Inertial number of the band (dimensionless).
    mu_eff : float
        Effective friction from the trace's torque (dimensionless).
    data : dict
        The whole result, as ``couette-dem profile --json`` prints it (lengths m, velocities m/s).
    """

    n_snapshots: int
    z: np.ndarray
    v_theta: np.ndarray
    phi: np.ndarray
    band_center: float
    band_width: float
    inertial_number: float
    mu_eff: float
    data: dict[str, Any]

    @classmethod
    def from_result(cls, result: dict) -> BedProfile:
        """The record of :func:`couette_dem.runs.profile.profile_report`'s result."""
        data = jsonio.jsonable(result)
        band = data.get("shear_band") or {}

        def array(key: str) -> np.ndarray:
            return np.array([np.nan if v is None else v for v in data[key]], dtype=np.float64)

        return cls(
            n_snapshots=data["n_snapshots"],
            z=array("z"),
            v_theta=array("v_theta"),
            phi=array("phi"),
            band_center=_number(band.get("center")),
            band_width=_number(band.get("width")),
            inertial_number=_number(data.get("inertial_number")),
            mu_eff=_number(data.get("mu_eff")),
            data=data,
        )


@dataclass(frozen=True)
class ContactStatistics:
    """The contact forces of a run (``couette-dem contacts``).

    Attributes
    ----------
    n_snapshots : int
        Contact snapshots analysed.
    n_contacts_mean : float
        Mean number of contacts per snapshot.
    mean_normal_force : float
        Mean normal force of a contact, N.
    strong_fraction : float
        Fraction of the contacts above the mean force (dimensionless).
    torque_relative_error : float
        The plate's torque summed from the contacts against the trace's, relative (dimensionless).
    data : dict
        The whole result, as ``couette-dem contacts --json`` prints it (its ``units`` name the rest).
    """

    n_snapshots: int
    n_contacts_mean: float
    mean_normal_force: float
    strong_fraction: float
    torque_relative_error: float
    data: dict[str, Any]

    @classmethod
    def from_result(cls, result: dict) -> ContactStatistics:
        """The record of :func:`couette_dem.runs.contacts.contacts_report`'s result."""
        data = jsonio.jsonable(result)
        return cls(
            n_snapshots=data["n_snapshots"],
            n_contacts_mean=_number(data.get("n_contacts_mean")),
            mean_normal_force=_number((data.get("normal_force") or {}).get("mean")),
            strong_fraction=_number(data.get("strong_fraction")),
            torque_relative_error=_number((data.get("torque_check") or {}).get("relative_error")),
            data=data,
        )
