"""Matplotlib for the package's figures: the Agg backend (PNG, no display needed) and one lock.

Matplotlib is not thread-safe (pyplot's state, the mathtext parser): every figure function
holds :data:`LOCK` while it draws (:func:`serialised`), so runs analysed in threads (a Dask
worker's) can plot at once.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import Any, TypeVar

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

__all__ = ["LOCK", "plt", "serialised"]

#: held by every figure function while it draws
LOCK = threading.Lock()

F = TypeVar("F", bound=Callable[..., Any])


def serialised(func: F) -> F:
    """``func`` run under :data:`LOCK`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with LOCK:
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
