"""Progress reporting on stderr for long runs and sweeps (stdout stays clean for ``--json``).

The bar is :mod:`tqdm`'s (elapsed time, rate and an ETA once a rate is known). On a terminal it
redraws in place; when stderr is not a terminal (a log file, a pipe, CI) it writes a plain line
now and then instead of carriage-return redraws, formatted by the same library.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm import tqdm

#: Plain progress lines (stderr not a terminal) are at least this far apart [s].
LINE_INTERVAL_S = 10.0


class Progress:
    """A progress bar on stderr: ``progress(fraction, detail)`` reports `fraction` (0..1) done.

    Parameters
    ----------
    label : str
        What is running.
    stream : file, optional
        Where to draw (stderr by default).
    enabled : bool, optional
        Draw nothing when false (for quiet runs and tests).
    total : float, optional
        What the whole is, in `unit` (a fraction 1 is `total`): e.g. the number of sweep cases.
    unit : str, optional
        The unit shown; the default shows a percentage.
    min_interval_s : float, optional
        Least time between redraws on a terminal [s].
    line_interval_s : float, optional
        Least time between plain lines when the stream is not a terminal [s].
    """

    def __init__(
        self,
        label: str,
        stream: TextIO | None = None,
        enabled: bool = True,
        *,
        total: float = 100.0,
        unit: str = "%",
        min_interval_s: float = 0.5,
        line_interval_s: float = LINE_INTERVAL_S,
    ) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.total = total
        self._whole = isinstance(total, int)  # count whole units (cases), else a fraction
        self.unit = unit
        self.line_interval_s = line_interval_s
        self._n = 0.0
        self._bar: tqdm | None = None
        self._plain = not _is_terminal(self.stream)
        self._start: float | None = None
        self._last_line = -1e18
        self._printed_n = -1.0
        self._min_interval_s = min_interval_s
        self._closed = False

    def _format(self) -> str:
        return (
            "{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}{postfix}"
            if self.unit == "%"
            else ("{desc}: {n_fmt}/{total_fmt} " + self.unit + "|{bar}| {elapsed}<{remaining}{postfix}")
        )

    def __call__(self, fraction: float, detail: str = "") -> None:
        """Show `fraction` (0..1) of the whole done, with an optional `detail` text."""
        if not self.enabled or self._closed:
            return
        n = min(max(float(fraction), 0.0), 1.0) * self.total
        if self._whole:
            n = round(n)
        now = time.perf_counter()
        if self._start is None:
            self._start = now
        if self._plain:
            self._n = n
            finished = n >= self.total and self._printed_n < self.total
            if now - self._last_line >= self.line_interval_s or finished:
                self._line(now, detail)
            return
        if self._bar is None:
            self._bar = tqdm(
                total=self.total, desc=self.label, file=self.stream, mininterval=self._min_interval_s,
                bar_format=self._format(), dynamic_ncols=True, leave=True,
            )  # fmt: skip
        if detail:
            self._bar.set_postfix_str(detail, refresh=False)
        if n != self._n:
            self._bar.update(n - self._n)
            self._n = n

    def _line(self, now: float, detail: str) -> None:
        elapsed = now - (self._start or now)
        line = tqdm.format_meter(
            self._n, self.total, elapsed, prefix=self.label, bar_format=self._format().replace("|{bar}|", ""),
            postfix=detail or None,
        )  # fmt: skip
        self.stream.write(line + "\n")
        self.stream.flush()
        self._last_line = now
        self._printed_n = self._n

    def write(self, message: str) -> None:
        """One log line that does not break the bar."""
        if self._bar is not None:
            self._bar.write(message, file=self.stream)
        else:
            self.stream.write(message + "\n")
            self.stream.flush()

    def close(self, message: str = "") -> None:
        """Finish the bar (drawn once more, as it stands), then print `message` if given."""
        if self._closed:
            return
        self._closed = True
        if self.enabled:
            if self._bar is not None:
                self._bar.close()
            elif self._plain and self._start is not None and self._printed_n != self._n:
                self._line(time.perf_counter(), "")
            if message:
                self.stream.write(f"{self.label}: {message}\n")
                self.stream.flush()

    def done(self, message: str = "") -> None:
        """Same as :meth:`close`."""
        self.close(message)


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def log(message: str) -> None:
    """One log line on stderr."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()
