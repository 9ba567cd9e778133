"""A minimal progress bar on stderr, shown only for runs longer than a couple of seconds."""
from __future__ import annotations

import sys
import time


class Progress:
    """Call ``update(done, total)``; draws after ``delay`` seconds, at most every ``interval`` s."""

    def __init__(self, label: str, *, delay: float = 2.0, interval: float = 0.5, stream=None):
        self.label = label
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.delay, self.interval = delay, interval
        self._last = 0.0
        self._shown = False
        self._next = 0.0
        self._tty = getattr(self.stream, "isatty", lambda: False)()

    def update(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if now - self.t0 < self.delay or (now - self._last < self.interval and done < total):
            return
        self._last = now
        frac = done / total if total else 1.0
        if self._tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r{self.label} [{bar:<30s}] {100 * frac:5.1f}% {now - self.t0:6.1f} s")
            if done >= total:
                self.stream.write("\n")
        elif frac >= self._next or done >= total:  # logs: a line per quarter, not a redraw
            self._next = (int(frac * 4) + 1) / 4
            self.stream.write(f"{self.label}: {100 * frac:.0f}% after {now - self.t0:.1f} s\n")
        self._shown = True
        self.stream.flush()

    __call__ = update
