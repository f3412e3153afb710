"""Advisory locks on files (``fcntl.flock``): one writer of a run folder, one maker of a bed.

:func:`hold` takes the lock of a lock file for the time of a ``with`` block. The lock file
keeps the holder's process id, host and start time, so that a process refused (or waiting)
can say who holds it. The operating system drops a lock when its holder exits, however it
exits (a killed process included), so a lock file left behind holds nothing: it is simply
taken by the next process.

Two uses: the bed store's ``KEY.lock`` beside each bed (:func:`couette_dem.beds.prepare.ensure_bed`,
which waits: one process prepares a bed, the others then reuse it) and a run folder's
``.lock`` (:func:`couette_dem.runs.run.run_scene`, which refuses a second writer at once).
"""

from __future__ import annotations

import fcntl
import os
import socket
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from couette_dem.common.errors import CouetteError


class LockedError(CouetteError):
    """The lock is held by another process (and the caller would not wait)."""


def holder(path: str | Path) -> str:
    """Who holds (or last held) the lock file ``path``: 'pid N on HOST since TIME', or 'unknown'."""
    try:
        text = Path(path).read_text().strip()
    except OSError:
        return "unknown"
    return text or "unknown"


@contextmanager
def hold(
    path: str | Path,
    *,
    wait: bool,
    busy: Callable[[str], str] | None = None,
    waiting: Callable[[str], None] | None = None,
) -> Iterator[Path]:
    """Hold the lock of the file ``path`` (made if missing) for the ``with`` block.

    Parameters
    ----------
    path : str or Path
        The lock file; its folder must exist.
    wait : bool
        Wait for another holder to let go (True), or raise :class:`LockedError` at once.
    busy : callable, optional
        The holder's description -> the refusal's message (``wait`` False).
    waiting : callable, optional
        Called once with the holder's description before waiting (``wait`` True).
    """
    path = Path(path)
    with open(path, "a+") as fh:  # "a+": a waiting process must not erase the holder's line
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            who = holder(path)
            if not wait:
                raise LockedError(busy(who) if busy else f"{path} is locked by {who}") from None
            if waiting is not None:
                waiting(who)
            fcntl.flock(fh, fcntl.LOCK_EX)
        fh.truncate(0)
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%dT%H:%M:%S%z')}\n")
        fh.flush()
        try:
            yield path
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
