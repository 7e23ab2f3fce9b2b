"""A one-line progress report on stderr: points done, rate (points/s), ETA. No dependency."""

from __future__ import annotations

import sys
import time
from typing import Optional, TextIO


def _hms(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


class Progress:
    """``update(n)`` after ``n`` more points; redraws at most every ``interval_s`` on a
    terminal (carriage return), every ``log_interval_s`` as plain lines otherwise.
    The rate counts only the points computed in this run (``already`` are resumed ones)."""

    def __init__(self, total: int, already: int = 0, enabled: bool = True, stream: Optional[TextIO] = None,
                 label: str = "map", interval_s: float = 0.2, log_interval_s: float = 10.0):
        self.total, self.done, self.already = total, already, already
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.label = label
        self.interval_s = interval_s if self.tty else log_interval_s
        self.t0 = time.perf_counter()
        self.last = -float("inf")
        self.drawn = None

    def line(self) -> str:
        el = time.perf_counter() - self.t0
        new = self.done - self.already
        rate = new / el if el > 0 else 0.0
        eta = _hms((self.total - self.done) / rate) if rate > 0 else "?"
        pct = 100.0 * self.done / self.total if self.total else 100.0
        return f"{self.label}: {self.done}/{self.total} points ({pct:5.1f} %), {rate:.3g} points/s, elapsed {_hms(el)}, ETA {eta}"

    def update(self, n: int) -> None:
        self.done += n
        now = time.perf_counter()
        if self.enabled and (now - self.last >= self.interval_s or self.done >= self.total):
            self.last = now
            self._draw()

    def _draw(self) -> None:
        self.drawn = self.done
        if self.tty:
            self.stream.write("\r" + self.line() + "\033[K")
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            if self.drawn != self.done:
                self._draw()
            if self.tty:
                self.stream.write("\n")
            self.stream.flush()
