"""couette_dem: a sheared granular Couette cell in LIGGGHTS, torque statistics, fiber bundles.

From Python (a notebook), the verbs of the commands are the package's own names::

    import couette_dem as cd

    scene = cd.load_scene("scene.toml")   # the scene, checked
    cd.plan(scene)                        # its plan and predicted cost (couette-dem check)
    record = cd.run(scene, "my_run")      # deck, engine, trace (couette-dem run)
    cd.analyze(record)                    # torque statistics (couette-dem analyze)

They live in :mod:`couette_dem.api` (``docs/python.md`` has a worked example) and are imported
on first use, so that ``import couette_dem`` stays cheap for the command line. The rooms of
the package, one concern each, are described in ``docs/development.md``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from couette_dem.common.version import __version__

#: the names re-exported from :mod:`couette_dem.api`
__all__ = [
    "BedProfile",
    "ContactStatistics",
    "RfbmComparison",
    "Run",
    "RunRecord",
    "ScenePlan",
    "ShapeVerdict",
    "TorqueStatistics",
    "__version__",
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

if TYPE_CHECKING:  # what mypy and editors see; at run time the names come from __getattr__
    from couette_dem.api import (
        BedProfile,
        ContactStatistics,
        RfbmComparison,
        Run,
        RunRecord,
        ScenePlan,
        ShapeVerdict,
        TorqueStatistics,
        analyze,
        contacts,
        fit,
        load_scene,
        open_run,
        open_sweep,
        plan,
        profile,
        run,
        sweep,
    )


def __getattr__(name: str) -> Any:
    """The names of :mod:`couette_dem.api`, imported when first asked for (PEP 562)."""
    if name in __all__ and name != "__version__":
        value = getattr(importlib.import_module("couette_dem.api"), name)
        globals()[name] = value  # once imported, an ordinary attribute
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
