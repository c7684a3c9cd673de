"""Progress reporting on stderr for long runs (stdout stays clean for ``--json``)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """A one-line progress bar on stderr, redrawn at most every `min_interval_s`.

    Parameters
    ----------
    label : str
        What is running.
    stream : file, optional
        Where to draw (stderr by default).
    enabled : bool, optional
        Draw nothing when false (for quiet runs and tests).
    """

    def __init__(
        self, label: str, stream: TextIO | None = None, enabled: bool = True, min_interval_s: float = 0.5
    ) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.min_interval_s = min_interval_s
        self._start: float | None = None  # the clock starts at the first report, not at set-up
        self._start_fraction = 0.0
        self._last = -1e9

    def __call__(self, fraction: float, detail: str = "") -> None:
        """Show `fraction` (0..1) done, with an optional `detail` text."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._start is None:
            self._start, self._start_fraction = now, fraction
        if now - self._last < self.min_interval_s and fraction < 1.0:
            return
        self._last = now
        fraction = min(max(fraction, 0.0), 1.0)
        width = 30
        filled = int(round(width * fraction))
        elapsed = now - self._start
        done = fraction - self._start_fraction
        eta = elapsed * (1 - fraction) / done if done > 0 else float("nan")
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(
            f"\r{self.label} [{bar}] {100 * fraction:5.1f}%  {elapsed:6.1f} s  eta {eta:5.0f} s {detail}"
        )
        self.stream.flush()

    def done(self, message: str = "done") -> None:
        """Finish the bar and print a closing message."""
        if self.enabled:
            self(1.0)
            self.stream.write(f"\n{self.label}: {message}\n")
            self.stream.flush()


def log(message: str) -> None:
    """One log line on stderr."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()
