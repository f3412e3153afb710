"""One engine job: the input files of one invocation, how to launch them, how to read its output.

Every invocation of the engine is an :class:`EngineJob`, made alike by :meth:`EngineJob.of`
from the plan: the bed's fill (settle and lay), each pre-shear chunk, the measuring run and its
resume. The plan gives the launch options (ranks, timeout, time step, the stability watch);
the caller gives the inputs (an :class:`~couette_dem.engine.deck.InputSet`), the steps the job
runs and where it starts (for the progress bar), and a name. :meth:`EngineJob.run` writes the
inputs into a folder, launches the engine there and returns a :class:`JobResult`, which reads
the stage markers the deck prints (``COUETTE_BED ...``) from the screen output.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.common.files import SCREEN_FILE
from couette_dem.engine import readers
from couette_dem.engine.runner import EngineProfile, LaunchResult, launch
from couette_dem.engine.watch import Watch

if TYPE_CHECKING:
    from couette_dem.engine.deck import InputSet
    from couette_dem.scene.plan import Plan


@dataclass(frozen=True)
class JobResult:
    """What one engine job left: the launcher's result and the deck's stage markers.

    Attributes
    ----------
    launch : LaunchResult
        Command line, return code, wall time (s), screen output and the stability watch's summary.
    markers : dict
        ``{marker: {field: value}}`` of the deck's stage lines (see
        :func:`couette_dem.engine.readers.stage_markers`).
    """

    launch: LaunchResult
    markers: dict

    @property
    def wall_time(self) -> float:
        """Wall-clock seconds the engine ran."""
        return self.launch.wall_time

    @property
    def monitor(self) -> dict:
        """The stability watch's summary: samples read, largest overlap (m) and rms speed (m/s)."""
        return self.launch.monitor


@dataclass(frozen=True)
class EngineJob:
    """One invocation of the engine.

    Attributes
    ----------
    inputs : InputSet
        The input files, written into the job's folder; ``inputs.deck`` is started.
    plan : Plan
        The scene's plan: ranks, timeout, time step (s) and the stability watch come from it.
    total_steps : int
        Steps this invocation runs (for the progress bar).
    first_step : int
        Engine step it starts at.
    desc : str
        What the progress bar calls it.
    screen_file : str
        File of the folder that receives the engine's screen output (appended).
    """

    inputs: InputSet
    plan: Plan
    total_steps: int
    first_step: int = 0
    desc: str = "LIGGGHTS"
    screen_file: str = SCREEN_FILE

    @classmethod
    def of(
        cls,
        plan: Plan,
        inputs: InputSet,
        *,
        total_steps: int,
        desc: str,
        first_step: int = 0,
        screen_file: str = SCREEN_FILE,
    ) -> EngineJob:
        """The job that runs ``inputs`` with the launch options of ``plan``."""
        return cls(inputs, plan, total_steps, first_step, desc, screen_file)

    def run(self, folder: str | Path, profile: EngineProfile, *, progress: bool = True) -> JobResult:
        """Write the inputs into ``folder`` and run the engine there, watched for a blow-up.

        Raises
        ------
        EngineNotFoundError, EngineError, EngineTimeoutError, UnstableRunError
            As :func:`couette_dem.engine.runner.launch`.
        """
        folder = Path(folder)
        self.inputs.write(folder)
        plan = self.plan
        result = launch(
            profile,
            self.inputs.deck,
            folder,
            ranks=plan.scene.numerics.ranks,
            timeout=plan.scene.run.timeout,
            total_steps=self.total_steps,
            first_step=self.first_step,
            timestep=plan.timestep,
            progress=progress,
            desc=self.desc,
            screen_file=self.screen_file,
            watch=Watch(plan.limits),
        )
        return JobResult(result, readers.stage_markers(result.output))
