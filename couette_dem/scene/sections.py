"""The sections of a scene file and their fields: typed dataclasses, in SI units.

A scene describes one Couette cell experiment: the channel, the grains, the driven top plate,
the drive (:mod:`couette_dem.scene.apparatus`), the numerics, the run schedule, the bed's
preparation and the outputs (:mod:`couette_dem.scene.procedure`). Each field carries, in its
metadata, its unit, what it means and where its default comes from: "paper" is Dalton et al., *Shear stress
fluctuations in the granular liquid and solid phases* (the cell of the experiment); "literature"
is a typical published value for glass beads; "assumption" is our choice, stated as such; and
its range check or set of choices, applied by :mod:`couette_dem.scene.config` when it reads a
scene. No formula here: what a scene implies is computed once, by :func:`~.plan.make_plan`.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import MISSING, asdict, dataclass, field, fields

from couette_dem.scene.apparatus import Cell, Drive, Grains, Plate
from couette_dem.scene.procedure import Numerics, Output, Prepare, Run

SECTIONS = {
    "cell": Cell,
    "grains": Grains,
    "plate": Plate,
    "drive": Drive,
    "numerics": Numerics,
    "run": Run,
    "prepare": Prepare,
    "output": Output,
}


@dataclass
class Scene:
    """A whole scene, one dataclass per TOML section (all SI units)."""

    cell: Cell = field(default_factory=Cell)
    grains: Grains = field(default_factory=Grains)
    plate: Plate = field(default_factory=Plate)
    drive: Drive = field(default_factory=Drive)
    numerics: Numerics = field(default_factory=Numerics)
    run: Run = field(default_factory=Run)
    prepare: Prepare = field(default_factory=Prepare)
    output: Output = field(default_factory=Output)

    def to_dict(self) -> dict:
        """Plain nested dict (None values dropped), as a TOML file would hold it."""
        return {name: {k: v for k, v in asdict(getattr(self, name)).items() if v is not None} for name in SECTIONS}


def field_docs() -> Iterator[tuple]:
    """Yield (section, key, default, unit, doc, source) for every scene field (for the docs' scene reference)."""
    for sec_name, cls in SECTIONS.items():
        for f in fields(cls):
            default = f.default if f.default is not MISSING else None
            yield sec_name, f.name, default, f.metadata["unit"], f.metadata["doc"], f.metadata["source"]
