"""The package's face for Python and notebooks: the verbs of the ``couette-dem`` commands as
functions, each returning a typed record (re-exported from :mod:`couette_dem`)::

    import couette_dem as cd

    scene = cd.load_scene("scene.toml", run__measure_time=0.5)
    cd.plan(scene).predicted_wall_time          # s, as `couette-dem check` predicts it
    record = cd.run(scene, "my_run")            # deck, engine, trace
    stats = cd.analyze(record)                  # as `couette-dem analyze`
    cd.fit(record.trace["contact_torque"])      # as `couette-dem fit`

Each verb calls the library function behind its command, so that its record's ``data`` equals
the command's ``--json`` output. ``running`` has the scenes and runs, ``analysing`` the
analyses of a run, ``sweeping`` the sweeps, ``records`` the records (a run folder opens as a
:class:`Run`: the folder's typed :class:`RunRecord`, :mod:`couette_dem.runs.record`, and its trace).
"""

from couette_dem.api.analysing import analyze, contacts, fit, profile
from couette_dem.api.records import (
    BedProfile,
    ContactStatistics,
    Run,
    ScenePlan,
    ShapeVerdict,
    TorqueStatistics,
)
from couette_dem.api.running import load_scene, open_run, plan, run
from couette_dem.api.sweeping import open_sweep, sweep
from couette_dem.runs.contacts import RfbmComparison
from couette_dem.runs.record import RunRecord

__all__ = [
    "BedProfile",
    "ContactStatistics",
    "RfbmComparison",
    "Run",
    "RunRecord",
    "ScenePlan",
    "ShapeVerdict",
    "TorqueStatistics",
    "analyze",
    "contacts",
    "fit",
    "load_scene",
    "open_run",
    "open_sweep",
    "plan",
    "profile",
    "run",
    "sweep",
]
