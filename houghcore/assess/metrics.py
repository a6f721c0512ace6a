"""The paper's Table I: V, E, F and bytes before and after, percentage decrease, summary rows.

Like is compared with like: "before" is the input written by the same OBJ writer, in the same
number formats and with the same header lines, as the simplified "after" file
(:func:`houghcore.pipeline.table_row`), so a model with nothing substituted shows 0.00 %
whatever its file format; a triangle soup (STL) is counted and written welded by position. The
input file as read is reported beside it: its vertices (a soup's 3F) and its size in bytes.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict, dataclass

import numpy as np

COLUMNS = ("vertices", "edges", "faces", "bytes")


@dataclass(frozen=True)
class Counts:
    vertices: int
    edges: int
    faces: int
    bytes: int

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TableRow:
    """One model's line of Table I."""

    model: str
    before: Counts
    after: Counts
    primitives: int
    #: Optional error columns (``houghcore table --error``, ``houghcore report``): Hausdorff
    #: and RMS of the simplified model and of quadric decimation at equal bytes, in % of
    #: the bounding-box diagonal. None: not measured (the columns are then left out).
    hausdorff_pct: float | None = None
    rms_pct: float | None = None
    baseline_hausdorff_pct: float | None = None
    baseline_rms_pct: float | None = None
    #: The input file as read: its vertex count (3F for a triangle soup, which ``before``
    #: counts welded) and its size in bytes. None: no file (a mesh from arrays).
    file_vertices: int | None = None
    file_bytes: int | None = None

    def decrease(self, column: str) -> float:
        """Percentage decrease of a column (positive when the simplified model is smaller)."""
        b, a = getattr(self.before, column), getattr(self.after, column)
        return 100.0 * (b - a) / b if b else 0.0

    def as_dict(self) -> dict:
        return {
            "model": self.model,
            "before": self.before.as_dict(),
            "after": self.after.as_dict(),
            "primitives": self.primitives,
            "decrease_percent": {c: self.decrease(c) for c in COLUMNS},
            "file_vertices": self.file_vertices,
            "file_bytes": self.file_bytes,
            **({"error_percent": {k: getattr(self, k) for k in ERROR_FIELDS}} if self.has_error else {}),
        }

    @property
    def has_error(self) -> bool:
        return self.hausdorff_pct is not None


#: The optional error fields of a row and their column headers.
ERROR_FIELDS = ("hausdorff_pct", "rms_pct", "baseline_hausdorff_pct", "baseline_rms_pct")
ERROR_HEADER = ("Hausdorff (% diag)", "RMS (% diag)", "Decimation Hausdorff (% diag)", "Decimation RMS (% diag)")


def _errors(row: TableRow) -> list[float]:
    return [math.nan if getattr(row, k) is None else float(getattr(row, k)) for k in ERROR_FIELDS]


#: The paper's ten columns, then the input file as read: "File #V" (a soup's unwelded
#: vertices) and "File size" (its bytes, in its own format).
HEADER = (
    "Model",
    "Orig. #V",
    "Orig. #E",
    "Orig. #F",
    "Orig. size (OBJ)",
    "New #V",
    "New #E",
    "New #F",
    "New size (OBJ)",
    "% decrease",
    "File #V",
    "File size",
)
_BYTES, _PERCENT = (3, 7, 10), 8


def _values(row: TableRow) -> list[float]:
    b, a = row.before, row.after
    return [
        b.vertices,
        b.edges,
        b.faces,
        b.bytes,
        a.vertices,
        a.edges,
        a.faces,
        a.bytes,
        row.decrease("bytes"),
        *(math.nan if x is None else x for x in (row.file_vertices, row.file_bytes)),
    ]


def summary(rows: list[TableRow]) -> tuple[np.ndarray, np.ndarray]:
    """Average and sample standard deviation (ddof=1, as the paper's Std. Dev.) per column,
    over the rows that have the column (the file columns of a mesh without a file: none;
    NaN when no row has it)."""
    vals = np.array([_values(r) for r in rows], dtype=np.float64).reshape(len(rows), len(HEADER) - 1)
    has = ~np.isnan(vals)
    n = has.sum(axis=0)
    x = np.where(has, vals, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, x.sum(axis=0) / np.maximum(n, 1), np.nan)
        dev = np.where(has, vals - mean, 0.0)
        std = np.where(n > 1, np.sqrt((dev**2).sum(axis=0) / np.maximum(n - 1, 1)), np.where(n > 0, 0.0, np.nan))
    return mean, std


def _fmt(v: float, column: int, integral: bool) -> str:
    if math.isnan(v):
        return "—"
    if column == _PERCENT:
        return f"{v:.2f} %"
    if column in _BYTES:
        return f"{v / 1000:.0f}kB" if integral else f"{v / 1000:.2f}kB"
    return f"{int(round(v)):,}" if integral else f"{v:,.2f}"


def _csv(v: float, integral: bool) -> str:
    if math.isnan(v):
        return ""
    return str(int(v)) if integral else f"{v:.4f}"


def _json(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def format_table(rows: list[TableRow], fmt: str = "md") -> str:
    """Table I over ``rows`` as Markdown, CSV or JSON, with Average and Std. Dev. rows."""
    extra = any(r.has_error for r in rows)
    if fmt == "json":
        out: dict[str, object] = {"rows": [r.as_dict() for r in rows]}
        if rows:
            mean, std = summary(rows)
            out["average"] = dict(zip(HEADER[1:], map(_json, mean)))
            out["std_dev"] = dict(zip(HEADER[1:], map(_json, std)))
        return json.dumps(out, indent=2)
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(HEADER + (ERROR_HEADER if extra else ()))
        for r in rows:
            w.writerow(
                [r.model]
                + [_csv(v, i != _PERCENT) for i, v in enumerate(_values(r))]
                + ([f"{v:.4f}" for v in _errors(r)] if extra else [])
            )
        if rows:
            mean, std = summary(rows)
            w.writerow(["Average", *(_csv(v, False) for v in mean)])
            w.writerow(["Std. Dev.", *(_csv(v, False) for v in std)])
        return buf.getvalue()
    if fmt != "md":
        raise ValueError(f"unknown table format {fmt!r} (md, csv or json)")
    head = HEADER + (ERROR_HEADER if extra else ())
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        errs = [f"{v:.3f} %" for v in _errors(r)] if extra else []
        lines.append("| " + " | ".join([r.model] + [_fmt(v, i, True) for i, v in enumerate(_values(r))] + errs) + " |")
    if rows:
        mean, std = summary(rows)
        lines.append("| Average | " + " | ".join(_fmt(v, i, False) for i, v in enumerate(mean)) + " |")
        lines.append("| Std. Dev. | " + " | ".join(_fmt(v, i, False) for i, v in enumerate(std)) + " |")
    return "\n".join(lines) + "\n"
