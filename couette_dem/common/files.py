"""Every file name the project writes or reads in its folders, in one place.

A run folder (:class:`couette_dem.runs.folder.RunFolder` opens one)::

    scene.toml          copy of the scene file as given
    provenance.json     scene hash, engine version, host, argv, timings, throughput
    cell.data           LIGGGHTS data file (plate beads; the calibration case only)
    in.couette          the measuring deck (in.couette.resume: the deck that resumes it)
    wall_*.stl          wall meshes (cell.walls = "mesh")
    screen.txt          the engine's screen output (all invocations, appended)
    restart/            restart files written while measuring
    trace.txt           raw samples printed by the engine
    trace.h5            the trace (schema in :mod:`couette_dem.analysis.storage`)
    trace.png           plot of the trace
    particles.dump      particle snapshots (output.particles), read by ``profile``
    contacts.dump       contact snapshots (output.contacts), with wall_contacts.dump
    contacts.h5         the contact snapshots in HDF5, written by ``contacts``
    analysis.json       the torque statistics (a sweep's points)
    slips.csv           one record per slip, written by ``analyze``
    .lock               held by the run writing into the folder (a second one is refused)

A prepared bed in the bed store (:mod:`couette_dem.beds`)::

    bed.json            what the bed is: key, the scene parts it depends on, reports
    bed.restart         the engine's state
    in.prepare          the deck that fills, settles and lays it; in.preshear.K its chunks
    prepare.txt         the engine's screen output; preshear.txt the pre-shear trace
    (beside it) KEY.lock held while the bed is looked up or made; KEY.corrupt a corrupt bed set aside

A sweep's folder (:mod:`couette_dem.studies.sweep`): ``sweep.json``, ``sweep.csv``,
``sweep.png``, ``sweep_scene.toml``, one run folder per point and, run with ``--slurm``, its jobs'
output in ``slurm/``. The cache folder holds the
measured engine throughput, ``throughput.json``.

``couette-dem report DIR`` writes ``report.html`` (one page, its figures embedded) and the
``report_*.png`` it embeds beside it.
"""

from __future__ import annotations

# --- a run folder
SCENE_COPY = "scene.toml"
PROVENANCE = "provenance.json"
DATA_FILE = "cell.data"
DECK_FILE = "in.couette"
RESUME_DECK_FILE = "in.couette.resume"
SCREEN_FILE = "screen.txt"
#: the lock file of a run folder (:mod:`couette_dem.common.locks`), held while a run writes there
RUN_LOCK = ".lock"
RESTART_DIR = "restart"
RESTART_ROOT = f"{RESTART_DIR}/state.*.restart"
#: a branched replica's copy of its trunk's restart file, which it starts from
BRANCH_RESTART = "trunk.restart"
TRACE_TEXT = "trace.txt"
TRACE = "trace.h5"
TRACE_PLOT = "trace.png"
PARTICLES_FILE = "particles.dump"
#: the particle snapshots, as written or compressed afterwards
PARTICLE_FILES = (PARTICLES_FILE, PARTICLES_FILE + ".gz")
CONTACTS_FILE = "contacts.dump"
WALL_CONTACTS_FILE = "wall_contacts.dump"
CONTACTS_H5 = "contacts.h5"
ANALYSIS_JSON = "analysis.json"
SLIPS_CSV = "slips.csv"
MESH_FILES = {"inner": "wall_inner.stl", "outer": "wall_outer.stl", "floor": "wall_floor.stl"}

# --- a prepared bed
BED_JSON = "bed.json"
BED_RESTART = "bed.restart"
PREPARE_DECK_FILE = "in.prepare"
PREPARE_SCREEN = "prepare.txt"
PRESHEAR_TRACE = "preshear.txt"


def bed_lock(key: str) -> str:
    """Name of the lock file of the bed ``key`` in the bed store (beside its folder)."""
    return f"{key}.lock"


def bed_corrupt(key: str) -> str:
    """Name of the folder a corrupt bed ``key`` is set aside to, in the bed store."""
    return f"{key}.corrupt"


def preshear_deck(chunk: int) -> str:
    """Name of the deck of pre-shear chunk ``chunk`` (0-based)."""
    return f"in.preshear.{chunk}"


def preshear_restart(chunk: int) -> str:
    """Name of the restart file that pre-shear chunk ``chunk`` (0-based) starts from."""
    return f"bed.{chunk}.restart"


# --- a sweep, the cache
SWEEP_JSON = "sweep.json"
#: a published or measured sweep's record: the sweep file it ran, its date and machine (docs/data/studies/NAME/)
PUBLISHED_JSON = "published.json"
#: the cost model's calibration (throughput.json) kept beside a measured sweep, as it was when planned
PLAN_CALIBRATION = "calibration.json"
SWEEP_CSV = "sweep.csv"
SWEEP_PLOT = "sweep.png"
SWEEP_SCENE = "sweep_scene.toml"
#: the sweep file as given, kept beside the table (its base scene is SWEEP_SCENE)
SWEEP_SPEC = "sweep_spec.json"
#: one point's pooled row, in its folder (beside its replicas' run folders)
POINT_JSON = "point.json"
#: a replica's error, in its run folder, when its run failed
REPLICA_ERROR = "error.txt"
#: the output of a sweep's Slurm jobs (``--slurm``), one .out and .err per job
SLURM_LOGS = "slurm"
#: the figures of a study, from a sweep folder
STUDY_FIG2 = "fig2.png"
STUDY_FIG1 = "fig1.png"
STUDY_FRICTION = "friction.png"
STUDY_MOHR_COULOMB = "mohr_coulomb.png"
STUDY_SUMMARY_JSON = "study.json"
#: a one-at-a-time study's sensitivity table and its figure (skewness against each knob)
SENSITIVITY_JSON = "sensitivity.json"
SENSITIVITY_PLOT = "sensitivity.png"
#: a published bed study's beds against a sensitivity study's base (couette_dem.studies.bed_effect)
BED_EFFECT_JSON = "bed_effect.json"
BED_EFFECT_PLOT = "bed_effect.png"


def replica_folder(seed: int) -> str:
    """Name of the run folder of the replica of seed ``seed`` inside its point's folder."""
    return f"seed_{seed}"


def replica_seed(name: str) -> int | None:
    """The seed of a replica's run folder from its name (:func:`replica_folder`), None for another name."""
    prefix, _, digits = name.partition("_")
    return int(digits) if prefix == "seed" and digits.isdigit() else None


# --- the report of a run or sweep folder (``couette-dem report``), beside its HTML page
REPORT_HTML = "report.html"
REPORT_TRACE = "report_trace.png"
REPORT_DISTRIBUTION = "report_distribution.png"
REPORT_SLIPS = "report_slips.png"
REPORT_PROFILE = "report_profile.png"
REPORT_CONTACTS = "report_contacts.png"
REPORT_NETWORK = "report_network.png"
REPORT_BED_3D = "report_bed3d.png"
REPORT_FBM = "report_fbm.png"

THROUGHPUT = "throughput.json"
SPEED_ERROR_JSON = "speed_error.json"

# --- the results of bench engine, dumps and timestep (in the folder of their --out)
ENGINE_THROUGHPUT_JSON = "engine_throughput.json"
DUMP_READER_JSON = "dump_reader.json"
TIMESTEP_JSON = "timestep.json"

# --- the results of the benchmark scripts (in the folder of their --out)
STIFFNESS_JSON = "stiffness.json"
ENSEMBLE_JSON = "ensemble.json"
BENCH_BRANCHES_JSON = "bench_branches.json"
