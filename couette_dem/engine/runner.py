"""Launching LIGGGHTS: serial or under ``mpirun``, from an argv list (never a shell).

Machine settings live here, apart from the physics of a scene: which executable, which MPI
launcher (environment variables ``COUETTE_DEM_LIGGGHTS`` and ``COUETTE_DEM_MPIRUN`` override the
defaults). :func:`launch` streams the engine's screen output to a file, drives a progress bar
with simulated time and ETA from the deck's progress lines, enforces a timeout, and turns an
engine failure into :class:`~couette_dem.common.errors.EngineError` quoting the offending deck line.

The engine's stdout is line-buffered with ``stdbuf -oL``: through a pipe, the engine's
"ERROR ..." line is otherwise lost when MPI_Abort kills it before its buffer is flushed.

Three guards keep a run from waiting forever on an engine that has finished its work:

- a serial engine runs as an *isolated* Open MPI singleton (``OMPI_MCA_ess_singleton_isolated=1``):
  otherwise ``MPI_Init`` forks a supporting ``orted`` daemon that inherits the output pipe, and a
  daemon that outlives the engine keeps that pipe open;
- once the engine process has exited, its output is read for at most :data:`DRAIN_GRACE` seconds
  more, then the process group is killed;
- after an ``ERROR`` line the engine gets :data:`ERROR_GRACE` seconds to exit (an error raised on
  one MPI rank only can leave the other ranks blocked in a collective call), then it is killed and
  the error reported as usual.

The engine never reads this process's standard input (it gets ``/dev/null``).
"""

from __future__ import annotations

import os
import queue
import shutil
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from couette_dem.common import settings
from couette_dem.common.errors import EngineError, EngineNotFoundError, EngineTimeoutError, UnstableRunError
from couette_dem.common.files import SCREEN_FILE
from couette_dem.engine import readers

#: Seconds the engine's output is still read after the engine process has exited.
DRAIN_GRACE = 5.0
#: Seconds an engine that has printed an ERROR line gets to exit before it is killed.
ERROR_GRACE = 20.0


@dataclass
class EngineProfile:
    """How to start the engine on this machine.

    Attributes
    ----------
    executable : str
        The LIGGGHTS command (default ``liggghts``, the Debian package's).
    mpirun : str
        The MPI launcher used when more than one rank is asked for.
    extra_env : dict
        Variables added to the engine's environment.
    """

    executable: str = field(default_factory=lambda: settings.current().liggghts)
    mpirun: str = field(default_factory=lambda: settings.current().mpirun)
    extra_env: dict[str, str] = field(default_factory=dict)

    def resolve(self, ranks: int) -> tuple[str, str | None]:
        """Full paths of the executable (and launcher); raises EngineNotFoundError."""
        exe = shutil.which(self.executable)
        if exe is None:
            raise EngineNotFoundError(
                f"the LIGGGHTS executable '{self.executable}' is not on PATH "
                "(install it with 'apt-get install liggghts', or set COUETTE_DEM_LIGGGHTS)"
            )
        launcher = None
        if ranks > 1:
            launcher = shutil.which(self.mpirun)
            if launcher is None:
                raise EngineNotFoundError(
                    f"the MPI launcher '{self.mpirun}' is not on PATH "
                    "(it comes with the liggghts package; or set COUETTE_DEM_MPIRUN)"
                )
        return exe, launcher

    def argv(self, deck: str | Path, ranks: int, log: str = "log.liggghts") -> list[str]:
        """The command line that runs ``deck`` on ``ranks`` ranks."""
        exe, launcher = self.resolve(ranks)
        engine = [exe, "-echo", "screen", "-in", str(deck), "-log", log, "-nocite"]
        stdbuf = shutil.which("stdbuf")
        if stdbuf:
            engine = [stdbuf, "-oL", "-eL"] + engine
        if launcher:
            return [launcher, "-np", str(ranks), "--oversubscribe"] + engine
        return engine

    def environment(self, ranks: int = 1) -> dict[str, str]:
        """The engine's environment: this process's, plus the Open MPI settings it needs."""
        env = dict(os.environ)
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
            env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        if ranks <= 1:
            env.setdefault("OMPI_MCA_ess_singleton_isolated", "1")
        env.update(self.extra_env)
        return env

    def version(self) -> str:
        """The engine's version string, from ``liggghts -h``."""
        exe, _ = self.resolve(1)
        out = subprocess.run(
            [exe, "-h"], stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60, env=self.environment()
        ).stdout
        return readers.engine_version(out) or "unknown"


@dataclass
class LaunchResult:
    """Outcome of one engine invocation."""

    argv: list[str]
    returncode: int
    wall_time: float
    output: str
    monitor: dict = field(default_factory=dict)
    #: largest resident set (MB) of the engine's process or of any process it waited for (the
    #: ranks under mpirun), from its own resource usage; None where it was not reaped here
    peak_rss_mb: float | None = None
    #: CPU time (s, user + system) of the engine's process and of every process it waited for
    #: (the ranks under mpirun): the compute it took, which a shared machine's wall time overstates;
    #: None where it was not reaped here
    cpu_time_s: float | None = None


class _Progress:
    """tqdm bar over time steps, showing simulated time and stage."""

    def __init__(self, total_steps: int, first_step: int, timestep: float, desc: str, enabled: bool) -> None:
        self.first = first_step
        self.dt = timestep
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total_steps, desc=desc, unit="step", unit_scale=True, dynamic_ncols=True, disable=None
            )

    def update(self, stage: str, step: int) -> None:
        if self.bar is None:
            return
        self.bar.n = max(0, min(step - self.first, self.bar.total))
        self.bar.set_postfix_str(f"{stage}, t = {step * self.dt:.4g} s", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def launch(
    profile: EngineProfile,
    deck: str | Path,
    cwd: str | Path,
    *,
    ranks: int = 1,
    timeout: float | None = None,
    total_steps: int = 0,
    first_step: int = 0,
    timestep: float = 1.0,
    desc: str = "LIGGGHTS",
    progress: bool = True,
    screen_file: str = SCREEN_FILE,
    watch: Callable[[str], str | None] | None = None,
) -> LaunchResult:
    """Run the engine on ``deck`` in folder ``cwd`` and wait for it.

    Parameters
    ----------
    profile : EngineProfile
    deck : str or Path
        Input deck, relative to ``cwd`` or absolute.
    cwd : str or Path
        Folder in which the engine runs (its relative paths start there).
    ranks : int
        MPI ranks; 1 runs the engine without a launcher.
    timeout : float, optional
        Wall-clock seconds after which the engine is killed and EngineTimeoutError raised.
    total_steps, first_step : int
        For the progress bar: steps this invocation runs and the step it starts at.
    timestep : float
        Engine time step (s), for the simulated time shown.
    screen_file : str
        File in ``cwd`` that receives the engine's screen output (appended).
    watch : callable, optional
        Fed every output line; a str it returns is the reason the run went bad (a
        :class:`~couette_dem.engine.watch.Watch` reads the deck's monitor lines): the engine is
        stopped at once and UnstableRunError raised with that reason.

    Returns
    -------
    LaunchResult

    Raises
    ------
    EngineNotFoundError, EngineError, EngineTimeoutError, UnstableRunError
    """
    cwd = Path(cwd)
    argv = profile.argv(deck, ranks)
    deck_path = Path(deck) if Path(deck).is_absolute() else cwd / deck
    start = time.monotonic()
    proc, lines_q = _start(argv, cwd, profile.environment(ranks))
    usage: dict[str, float] = {}
    bar = _Progress(total_steps, first_step, timestep, desc, progress)
    out_lines = []
    timed_out = False
    exited_at = error_at = None  # when the engine exited / printed an ERROR line (monotonic s)
    unstable = None  # the watch's reason to stop
    end_of_output = False
    try:
        with open(cwd / screen_file, "a", buffering=1) as screen:  # by line: a full disk is seen at once
            while True:
                now = time.monotonic()
                remaining = None if timeout is None else timeout - (now - start)
                if remaining is not None and remaining <= 0:
                    timed_out = True
                    break
                if exited_at is None and _reap(proc, usage, block=False):
                    exited_at = now
                if exited_at is not None and now - exited_at > DRAIN_GRACE:
                    break  # the engine is gone; something it started still holds the pipe open
                if error_at is not None and now - error_at > ERROR_GRACE:
                    break  # the engine reported an error but does not exit
                try:
                    line = lines_q.get(timeout=0.5 if remaining is None else min(0.5, remaining))
                except queue.Empty:
                    continue
                if line is None:
                    end_of_output = True
                    break
                screen.write(line)
                out_lines.append(line)
                if error_at is None and readers.is_error_line(line):
                    error_at = time.monotonic()
                p = readers.progress(line)
                if p:
                    bar.update(*p)
                if watch is not None and error_at is None:
                    unstable = watch(line)
                    if unstable:
                        break
    except OSError as err:  # a full disk, met writing the screen file: the engine is stopped, the file named
        _kill(proc)
        if err.filename is None:
            raise OSError(err.errno, err.strerror, str(cwd / screen_file)) from err
        raise
    except BaseException:
        _kill(proc)
        raise
    finally:
        bar.close()
    if not end_of_output:
        _kill(proc)  # timed out, or the engine or a helper it started did not let go
    _reap(proc, usage, block=True)
    rc = proc.returncode
    wall = time.monotonic() - start
    output = "".join(out_lines)
    if unstable:
        raise UnstableRunError(unstable, hint=getattr(watch, "hint", ""))
    _raise_on_failure(output, rc, deck_path, timeout if timed_out else None)
    summary = getattr(watch, "summary", None)
    return LaunchResult(
        argv=argv,
        returncode=rc,
        wall_time=wall,
        output=output,
        monitor=summary() if callable(summary) else {},
        peak_rss_mb=usage.get("peak_rss_mb"),
        cpu_time_s=usage.get("cpu_time_s"),
    )


def _reap(proc: subprocess.Popen, usage: dict[str, float], *, block: bool) -> bool:
    """Whether the engine's process has exited. It is reaped with ``os.wait4``, so that its own
    resource usage is kept: ``usage['peak_rss_mb']``, the largest resident set of it or of any
    process it waited for (MB; Linux counts ``ru_maxrss`` in KiB), and ``usage['cpu_time_s']``,
    the user and system time of it and of the processes it waited for (s)."""
    if proc.returncode is not None:
        return True
    try:
        pid, status, rusage = os.wait4(proc.pid, 0 if block else os.WNOHANG)
    except ChildProcessError:  # reaped elsewhere: no usage of its own
        proc.wait()
        return True
    if pid == 0:
        return False
    proc.returncode = os.waitstatus_to_exitcode(status)
    usage["peak_rss_mb"] = rusage.ru_maxrss / 1024
    usage["cpu_time_s"] = rusage.ru_utime + rusage.ru_stime
    return True


def _start(argv: list[str], cwd: Path, env: dict[str, str]) -> tuple[subprocess.Popen, queue.Queue[str | None]]:
    """Start the engine in a session of its own; a thread pumps its output lines into the
    queue, ending with None."""
    proc = subprocess.Popen(
        argv,
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        encoding="utf-8",
        errors="replace",
        env=env,
        start_new_session=True,
        bufsize=1,
    )
    lines_q: queue.Queue[str | None] = queue.Queue()

    def pump() -> None:
        assert proc.stdout is not None  # stdout=PIPE
        try:  # bytes that are not UTF-8 arrive replaced, never stop the reading
            for line in proc.stdout:
                lines_q.put(line)
        finally:
            lines_q.put(None)

    threading.Thread(target=pump, daemon=True).start()
    return proc, lines_q


def _raise_on_failure(output: str, rc: int, deck_path: Path, timed_out_after: float | None) -> None:
    """EngineTimeoutError or EngineError (quoting the offending deck line) if the run failed."""
    deck_lines = deck_path.read_text().splitlines() if deck_path.is_file() else []
    if timed_out_after is not None:
        raise EngineTimeoutError(
            f"stopped after the timeout of {timed_out_after:g} s",
            readers.offending_line(output, deck_lines),
            deck_path,
            rc,
            output[-2000:],
        )
    message = readers.engine_error(output)
    if rc != 0 or message:
        if message is not None:
            message = readers.explain(message)
        else:
            message = f"{_how_it_stopped(rc)}; its last lines: " + " | ".join(last_lines(output))
        raise EngineError(message, readers.offending_line(output, deck_lines), deck_path, rc, output[-2000:])


#: lines of the engine's output an error quotes, and the characters kept of each
LAST_LINES = 5
LAST_LINE_CHARS = 160


def last_lines(output: str, count: int = LAST_LINES) -> list[str]:
    """The last ``count`` non-empty lines of the engine's ``output``, each cut to
    :data:`LAST_LINE_CHARS` characters (the screen file keeps them whole)."""
    tail = [ln.strip() for ln in output.splitlines() if ln.strip()][-count:]
    return [ln if len(ln) <= LAST_LINE_CHARS else ln[: LAST_LINE_CHARS - 3] + "..." for ln in tail]


def _how_it_stopped(rc: int) -> str:
    """How an engine that printed no error stopped: killed by a signal (rc < 0) or its exit code."""
    if rc < 0:
        try:
            name = signal.Signals(-rc).name
        except ValueError:
            name = f"signal {-rc}"
        return (
            f"the engine was killed by {name} ({-rc}) before it finished, from outside couette_dem "
            "(a user, a job scheduler or the out-of-memory killer)"
        )
    return f"the engine stopped with exit code {rc} and no error message"


def _kill(proc: subprocess.Popen) -> None:
    """Kill the engine and everything it started (its own process group)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
