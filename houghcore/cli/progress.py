"""Progress on stderr for work longer than a second, only when stderr is a terminal."""

from __future__ import annotations

import sys
import time

#: Characters of the bar drawn when a :class:`Progress` has a ``unit`` (files, say).
BAR_WIDTH = 24


class Progress:
    """``with Progress("voting") as p: p(i, n)``; silent unless stderr is a TTY and 1 s passed.

    With ``unit`` (``Progress("table", unit="files")``) each line is a bar and the count of
    units done: ``table [#########-------] 3/8 files (38 %) cow.obj``.
    """

    def __init__(self, label: str, *, stream=None, delay: float = 1.0, enabled: bool | None = None, unit: str = ""):
        self.label = label
        self.stream = stream or sys.stderr
        self.delay = delay
        self.enabled = _isatty(self.stream) if enabled is None else enabled
        self.unit = unit
        self.start = time.monotonic()
        self.shown = False

    def __call__(self, done: int, total: int, what: str = "") -> None:
        if not self.enabled or time.monotonic() - self.start < self.delay:
            return
        pct = 100.0 * done / total if total else 100.0
        if self.unit:
            full = round(BAR_WIDTH * done / total) if total else BAR_WIDTH
            line = (
                f"{self.label} [{'#' * full}{'-' * (BAR_WIDTH - full)}] {done}/{total} {self.unit} ({pct:.0f} %) {what}"
            )
        else:
            line = f"{self.label}: {done}/{total} ({pct:.0f} %) {what}"
        self.stream.write(f"\r{line}\033[K")
        self.stream.flush()
        self.shown = True

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False
