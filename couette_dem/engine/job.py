"""One engine job: the input files of one invocation, how to launch them, how to read its output.

Every invocation of the engine is an :class:`EngineJob` of the plan, made alike by one
constructor each: :meth:`EngineJob.fill` (settle and lay a bed), :meth:`EngineJob.preshear`
(one pre-shear chunk), :meth:`EngineJob.measure` (the measuring run) and
:meth:`EngineJob.resume` (its continuation from a restart file). Each renders its inputs (an
:class:`~couette_dem.engine.templates.InputSet`); the plan gives the launch options (ranks, timeout,
time step, the stability limits). :meth:`EngineJob.run` writes the inputs into a folder,
launches the engine there and returns a :class:`JobResult`, which holds the stage markers the
deck prints (``COUETTE_BED ...``); :func:`read_trace` reads the samples a job printed
(:mod:`couette_dem.engine.trace`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.common.files import BED_RESTART, PREPARE_SCREEN, PRESHEAR_TRACE, SCREEN_FILE, preshear_deck
from couette_dem.engine import deck, readers, trace
from couette_dem.engine.diagnose import Atoms
from couette_dem.engine.runner import EngineProfile, LaunchResult, launch
from couette_dem.engine.templates import InputSet
from couette_dem.engine.watch import Watch

if TYPE_CHECKING:
    from couette_dem.engine.state import Bed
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

    @classmethod
    def fill(cls, plan: Plan) -> EngineJob:
        """Pour, settle and lay a bed, and keep its state in ``bed.restart`` (one invocation)."""
        return cls.of(
            plan,
            deck.render_prepare_inputs(plan, BED_RESTART),
            total_steps=plan.steps["settle"] + plan.steps["lay"],
            desc="preparing the bed",
            screen_file=PREPARE_SCREEN,
        )

    @classmethod
    def preshear(cls, plan: Plan, chunk: int, chunks: int, restart: str, state: dict) -> EngineJob:
        """Pre-shear chunk ``chunk`` (0-based, of ``chunks``) from the bed state in the restart
        file ``restart`` at ``state['step']`` (motor at ``state['motor_angle']``, rad); the
        samples are appended to ``preshear.txt``, the state kept in ``bed.restart``."""
        text = deck.build_preshear_deck(
            plan,
            restart,
            start_step=int(state["step"]),
            motor_angle=state["motor_angle"],
            chunk_steps=plan.preshear_chunk,
            trace_file=PRESHEAR_TRACE,
            bed_restart=BED_RESTART,
        )
        return cls.of(
            plan,
            InputSet(files={preshear_deck(chunk): text}, deck=preshear_deck(chunk)),
            total_steps=plan.preshear_chunk,
            first_step=int(state["step"]),
            desc=f"pre-shear {chunk + 1}/{chunks}",
            screen_file=PREPARE_SCREEN,
        )

    @classmethod
    def measure(cls, plan: Plan, bed: Bed | None) -> EngineJob:
        """The measuring run: from the prepared ``bed`` (None: the calibration case, no grains)."""
        return cls.of(plan, deck.render_inputs(plan, bed), total_steps=plan.measure_end_step, desc="measuring")

    @classmethod
    def resume(cls, plan: Plan, restart: str | Path, step: int, bed: Bed | None) -> EngineJob:
        """The measuring run continued from the restart file ``restart`` (relative to the run
        folder) written at ``step``."""
        return cls.of(
            plan,
            deck.render_resume_inputs(plan, restart, bed),
            total_steps=plan.measure_end_step - step,
            first_step=step,
            desc="measuring",
        )

    @classmethod
    def branch(
        cls, plan: Plan, restart: str | Path, step: int, bed: Bed | None, *, sigma: float, seed: int
    ) -> EngineJob:
        """A branched replica (:mod:`couette_dem.engine.branch`): the measuring run of ``plan``
        continued from the restart file ``restart`` (relative to the run folder) written at
        ``step``, every moving grain kicked by ``sigma`` (m/s) from seeds of ``seed``, then run
        for the plan's measuring length."""
        from couette_dem.engine.branch import render_branch_inputs

        return cls.of(
            plan,
            render_branch_inputs(plan, restart, bed, start_step=step, sigma=sigma, seed=seed),
            total_steps=plan.steps["measure"],
            first_step=step,
            desc="branch",
        )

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
            watch=Watch(plan.limits, atoms=Atoms.of(plan) if plan.has_grains else None),
        )
        return JobResult(result, readers.stage_markers(result.output))


def read_trace(plan: Plan, path: str | Path, *, start_step: int = 0, spring_constant: float | None = None) -> dict:
    """The samples a job printed to ``path`` (``trace.txt``, ``preshear.txt``), as columns
    (:data:`couette_dem.engine.trace.COLUMNS`, SI units; time from ``start_step``; the spring
    torque of ``spring_constant``, N m/rad, default the measuring drive's)."""
    kappa = plan.scene.drive.spring_constant if spring_constant is None else spring_constant
    return trace.read_trace_text(path, timestep=plan.timestep, start_step=start_step, spring_constant=kappa)
