"""Exception tree of couette_dem.

Every error the package raises on purpose derives from :class:`CouetteError`, so a caller (and
the command line) can tell our messages from bugs.
"""

import reprlib


class CouetteError(Exception):
    """Base class of all errors raised on purpose by couette_dem."""


def _shown() -> reprlib.Repr:
    shown = reprlib.Repr()
    shown.maxlevel, shown.maxdict, shown.maxlist, shown.maxtuple = 3, 8, 8, 8
    shown.maxstring, shown.maxother, shown.maxlong = 200, 200, 60
    return shown


#: how a refusal shows its value: repr, long strings, numbers and tables cut in the middle, so
#: that a refusal stays one readable line whatever the file held
SHOWN = _shown()


def printable(text) -> str:
    """``text`` with each character that does not print (a line break, a tab, a control
    character from a key of a file) written as its escape, so that a message stays one line."""
    text = str(text)
    return text if text.isprintable() else "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class ConfigError(CouetteError, ValueError):
    """A scene or parameter is invalid. The message names the field, the value (:data:`SHOWN`)
    and what is allowed."""

    def __init__(self, field, value, allowed, hint=""):
        self.field = field
        self.value = value
        self.allowed = allowed
        msg = f"{printable(field)} = {SHOWN.repr(value)} is invalid: {printable(allowed)}"
        if hint:
            msg += f" ({printable(hint)})"
        super().__init__(msg)


class InputDataError(CouetteError, ValueError):
    """A data file given by the user (trace, CSV, column of values) cannot be used as is."""


class OutputExistsError(CouetteError):
    """The output folder exists already and ``--force`` (or ``--resume``) was not given."""


class EngineNotFoundError(CouetteError):
    """The LIGGGHTS executable (or the MPI launcher) is not on PATH."""


class EngineError(CouetteError):
    """LIGGGHTS stopped with an error; carries the engine's message and the offending deck line."""

    def __init__(self, message, deck_line=None, deck_path=None, returncode=None, log_tail="", hint=""):
        self.engine_message = message
        self.deck_line = deck_line
        self.deck_path = deck_path
        self.returncode = returncode
        self.log_tail = log_tail
        self.hint = hint
        text = f"LIGGGHTS failed: {message}"
        if deck_line:
            text += f"\n  offending input line ({deck_path}): {deck_line}"
        if returncode is not None:
            text += f"\n  exit code: {returncode}"
        if hint:
            text += f"\n  {hint}"
        super().__init__(text)

    def with_hint(self, hint: str) -> "EngineError":
        """The same error (of the same class) with ``hint``, what to do next, appended."""
        return type(self)(self.engine_message, self.deck_line, self.deck_path, self.returncode, self.log_tail, hint)


class RunCheckError(CouetteError):
    """A run's output failed a check made after the engine ran without error: grains left the
    channel, the trace is short or its deflection ambiguous. The engine did not fail; the run
    is not fit for analysis."""


class EngineTimeoutError(EngineError):
    """The engine ran past the time allowed to it and was stopped."""


class DiskFullError(CouetteError):
    """The disk (or quota) of an output folder filled up while it was written: the message names
    the file, says that what was written before is kept, and how to continue once there is space."""


class ReadError(CouetteError):
    """An engine output file is missing, truncated or not of the expected format."""


class UnstableRunError(CouetteError):
    """A run went numerically unstable (grains lost, overlaps or kinetic energy beyond their
    bounds, see :mod:`couette_dem.scene.stability`) and was stopped; carries ``reason`` and ``step``."""

    def __init__(self, reason, step=None, hint=""):
        self.reason = reason
        self.step = step
        text = f"the run went unstable and was stopped: {reason}"
        if hint:
            text += f"; {hint}"
        super().__init__(text)
