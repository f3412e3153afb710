"""What a benchmark ran on and how it was started: one description, shared by every benchmark's output."""

from __future__ import annotations

import os
import platform
import shlex
import sys
from pathlib import Path


def processor() -> str:
    """The processor's model name (from /proc/cpuinfo), or what :mod:`platform` says."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown processor"


def memory_gb() -> float | None:
    """The machine's total memory (GB, 1 GB = 1e9 bytes, from /proc/meminfo), None where unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024 / 1e9
    except (OSError, ValueError, IndexError):
        pass
    return None


def operating_system() -> str:
    """The operating system's name and version (``PRETTY_NAME`` of /etc/os-release), else
    :func:`platform.system` and its release."""
    try:
        with open("/etc/os-release") as fh:
            for line in fh:
                if line.startswith("PRETTY_NAME="):
                    return line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return f"{platform.system()} {platform.release()}".strip() or "unknown"


def describe() -> dict:
    """``platform``, ``os``, ``machine``, ``processor``, ``cpu_count``, ``memory_gb``, ``python``
    and the 1/5/15-minute ``load_average`` at the time of the call (None where the system has
    none): a benchmark's figures are only comparable on an otherwise idle machine, and the load
    says whether it was."""
    return {
        "platform": platform.platform(),
        "os": operating_system(),
        "machine": platform.machine(),
        "processor": processor(),
        "cpu_count": os.cpu_count(),
        "memory_gb": memory_gb(),
        "python": platform.python_version(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def command_line(argv: list[str] | None = None) -> str:
    """The command line that started this process, as a shell would take it again.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default :data:`sys.argv`).

    Returns
    -------
    str
        ``couette-dem ...`` for the installed command, ``python3 -m PACKAGE ...`` for a
        package's ``__main__.py``, ``python3 SCRIPT ...`` for a script (its path as given).
    """
    argv = list(sys.argv if argv is None else argv)
    if not argv:
        return ""
    prog = Path(argv[0])
    if prog.name == "__main__.py":
        head = ["python3", "-m", prog.parent.name]
    elif prog.suffix == ".py":
        head = ["python3", argv[0]]
    else:
        head = [prog.name]
    return shlex.join(head + argv[1:])
