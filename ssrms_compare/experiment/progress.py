"""The one progress display of long work: the steps of a run, the runs of a sweep, the stages.

On a terminal it is a tqdm bar; otherwise (a log file, a pipe) it prints one line per finished
item (a method of a run, a run of a sweep, a stage of ``reproduce``) with the elapsed time and
an estimate of what is left, so that a log shows where the work is.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["Progress", "is_terminal"]


def is_terminal(stream: TextIO) -> bool:
    """Whether ``stream`` is an interactive terminal (a bar), not a file or pipe (lines)."""
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if isatty is not None else False
    except (OSError, ValueError):
        return False


def _seconds(value: float) -> str:
    if value < 60:
        return f"{value:.1f} s"
    minutes, seconds = divmod(round(value), 60)
    return f"{minutes} min {seconds:02d} s"


class Progress:
    """Count units of work (steps, runs, stage weights) done by named items.

    Args:
        total: Units to do.
        label: What the work is (``free_motion``, ``sweep seeds``).
        unit: The unit's name in the lines and the bar (``steps``, ``runs``).
        stream: Where to write (stderr by default).
        bar: A tqdm bar (True) or one line per finished item (False); by default a bar when
            ``stream`` is a terminal.
        items: How many items there are, when the units are weights (``reproduce``'s
            stages): the lines then count items, and the estimate still uses the weights.
        clock: The clock [s] (tests give their own).
    """

    def __init__(
        self,
        total: float,
        label: str,
        unit: str,
        stream: TextIO | None = None,
        *,
        bar: bool | None = None,
        items: int | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total = max(float(total), 1e-12)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0.0
        self.finished = 0
        self.failed = 0
        self.items = items
        self._clock = clock
        self._started = clock()
        self._items: dict[str, float] = {}
        self._lock = threading.Lock()
        self._bar = None
        if bar if bar is not None else is_terminal(self.stream):
            from tqdm import tqdm

            self._bar = tqdm(
                total=round(self.total),
                desc=label,
                unit=unit.rstrip("s") if unit.endswith("s") else unit,
                file=self.stream,
                mininterval=0.1,
                leave=True,
                dynamic_ncols=True,
            )

    @property
    def elapsed(self) -> float:
        """Seconds since the start."""
        return self._clock() - self._started

    def left(self) -> float | None:
        """Seconds left at the rate so far (``None`` before any unit is done)."""
        if self.done <= 0:
            return None
        return self.elapsed * max(self.total - self.done, 0.0) / self.done

    def _advance(self, units: float, item: str) -> None:
        self.done += units
        if self._bar is not None:
            self._bar.update(round(self.done) - self._bar.n)
            if item:
                self._bar.set_postfix_str(item, refresh=False)

    def item_at(self, item: str, units_done: float) -> None:
        """``item`` has done ``units_done`` units so far (the bar moves; no line)."""
        with self._lock:
            self._advance(units_done - self._items.get(item, 0.0), item)
            self._items[item] = units_done

    def finish(self, item: str, units: float, failed: bool = False, note: str = "") -> None:
        """``item`` is done, ``units`` units in all: the bar moves, or one line is printed."""
        with self._lock:
            self._advance(units - self._items.get(item, 0.0), item)
            self._items[item] = units
            self.finished += 1
            self.failed += int(failed)
            if self._bar is not None:
                return
            left = self.left()
            estimate = f", about {_seconds(left)} left" if left is not None else ""
            status = " FAILED" if failed else " done"
            count = (
                f"{self.finished}/{self.items}"
                if self.items is not None
                else f"{self.done:.0f}/{self.total:.0f}"
            )
            self.stream.write(
                f"{self.label}: {item}{status}{note} ({count} {self.unit}), "
                f"{_seconds(self.elapsed)} elapsed{estimate}\n"
            )
            self.stream.flush()

    def line(self, text: str) -> None:
        """A line of its own (above the bar on a terminal)."""
        with self._lock:
            if self._bar is not None:
                self._bar.write(text, file=self.stream)
            else:
                self.stream.write(text + "\n")
                self.stream.flush()

    def close(self) -> None:
        """The work is over (the bar is closed; nothing more is printed)."""
        with self._lock:
            if self._bar is not None:
                self._bar.close()
                self._bar = None

    abort = close
