"""Progress on stderr for work longer than a second, only when stderr is a terminal."""
from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress("voting") as p: p(i, n)``; silent unless stderr is a TTY and 1 s passed."""

    def __init__(self, label: str, *, stream=None, delay: float = 1.0, enabled: bool | None = None):
        self.label = label
        self.stream = stream or sys.stderr
        self.delay = delay
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.start = time.monotonic()
        self.shown = False

    def __call__(self, done: int, total: int, what: str = "") -> None:
        if not self.enabled or time.monotonic() - self.start < self.delay:
            return
        pct = 100.0 * done / total if total else 100.0
        self.stream.write(f"\r{self.label}: {done}/{total} ({pct:.0f} %) {what}\033[K")
        self.stream.flush()
        self.shown = True

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
