"""A plain progress bar on stderr: redrawn in place on a terminal, a line per tenth elsewhere."""

from __future__ import annotations

import sys
import time

BAR_WIDTH = 30


class Progress:
    """Progress of ``total`` units; :meth:`update` takes the number done and a status text."""

    def __init__(self, total: int, label: str, *, enabled: bool = True, stream=None):
        self.total = max(1, int(total))
        self.label = label
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self._last_tenth = -1

    def update(self, done: int, status: str = "") -> None:
        """Show ``done`` of ``total`` with elapsed and remaining time."""
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        fraction = min(1.0, done / self.total)
        eta = elapsed / fraction - elapsed if fraction > 0 else 0.0
        filled = int(BAR_WIDTH * fraction)
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        line = (
            f"{self.label} [{bar}] {done}/{self.total} {status} "
            f"{elapsed:5.1f}s elapsed, {eta:5.1f}s left"
        )
        if self.tty:
            self.stream.write("\r" + line)
            self.stream.flush()
        elif int(10 * fraction) > self._last_tenth:
            self._last_tenth = int(10 * fraction)
            self.stream.write(line + "\n")
            self.stream.flush()

    def finish(self) -> None:
        """End the bar's line."""
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
