"""How a run stops early: Ctrl-C and SIGTERM as a request that the run loop honours between
two steps (so that a checkpoint always holds a whole number of steps), or, for a command whose
work cannot look for it (a validation case), as a :class:`StopSignalError` raised where it is;
and the one line that says which error ended a run."""

from __future__ import annotations

import signal


def describe_error(exc: BaseException) -> str:
    """One line for an error that ended a run (an ``OSError`` by its message and file)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        return f"failed: {exc.strerror}{where}"
    kind = "" if isinstance(exc, ValueError) else f"{exc.__class__.__name__}: "
    return f"failed: {kind}{' '.join(str(exc).split())}"


class StopSignalError(Exception):
    """Ctrl-C or SIGTERM under a raising :class:`StopRequest` (the message says which)."""


class StopRequest:
    """Turns Ctrl-C and SIGTERM into a request that the run loop honours between two steps,
    so a checkpoint always holds a whole number of steps (restores the old handlers on exit).
    With ``raising`` the signal also raises :class:`StopSignalError` where the program is; set
    ``raising`` back to ``False`` to finish up (a second signal is then only recorded)."""

    def __init__(self, raising: bool = False):
        self.requested = False
        self.reason = ""
        self.raising = raising

    def _handler(self, signum, frame):
        self.requested = True
        self.reason = (
            "interrupted by Ctrl-C" if signum == signal.SIGINT else "terminated by SIGTERM"
        )
        if self.raising:
            raise StopSignalError(self.reason)

    def __enter__(self):
        self._old = {s: signal.signal(s, self._handler) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc):
        for s, handler in self._old.items():
            signal.signal(s, handler)
