"""What a mesh file can be refused for: :class:`MeshError`, one line naming the file and the problem."""

from __future__ import annotations

import os
import unicodedata

#: Largest coordinate magnitude accepted: squares, cross products and sums over millions of
#: vertices stay finite in float64 (|x| near 1e154 already overflows a square).
MAX_COORDINATE = 1e100


def printable(path: str) -> str:
    r"""``path`` with control and line-separator characters escaped (``\n``), so a message
    naming it stays one line; other characters (non-ASCII included) are kept."""
    if path.isprintable():
        return path
    return "".join(repr(c)[1:-1] if unicodedata.category(c) in ("Cc", "Zl", "Zp") else c for c in path)


class MeshError(ValueError):
    """Bad input mesh; ``str()`` is one line: ``'<path>: <problem>'``.

    Parameters
    ----------
    path : str or os.PathLike or None
        The offending file (``None`` for in-memory arrays).
    problem : str
        What is wrong, one line. Face and vertex numbers in it are 0-based unless a file
        line number is given.
    """

    def __init__(self, path, problem: str) -> None:
        self.path = None if path is None else os.fsdecode(path)
        self.problem = " ".join(str(problem).split())
        super().__init__(f"{printable(self.path) if self.path else '<arrays>'}: {self.problem}")
