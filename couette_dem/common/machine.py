"""What a benchmark ran on: one description, shared by every benchmark's output."""

from __future__ import annotations

import os
import platform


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


def describe() -> dict:
    """``platform``, ``machine``, ``processor``, ``cpu_count``, ``python`` and the 1/5/15-minute
    ``load_average`` at the time of the call (None where the system has none): a benchmark's
    figures are only comparable on an otherwise idle machine, and the load says whether it was."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": processor(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
