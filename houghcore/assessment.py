"""Table I with error columns: the simplified model's geometric error and the decimation
baseline's at the same bytes, both in % of the bounding-box diagonal."""
from __future__ import annotations

import math
from dataclasses import replace


def with_error(mesh, simplified, row, *, samples: int | None = None, rng=0):
    """``row`` (a :class:`houghcore.metrics.TableRow`) with its error fields filled in.

    The model's error is :func:`houghcore.error.hausdorff` of ``simplified``; the baseline's
    is :func:`houghcore.baseline.baseline_error` at ``row.after.bytes``.
    """
    from .baseline import baseline_error
    from .error import hausdorff

    rel = hausdorff(mesh, simplified, samples=samples, rng=rng).relative
    base = baseline_error(mesh, int(row.after.bytes), samples=samples, rng=rng)["error"]["relative"]
    def pct(v):
        return math.nan if v is None else 100.0 * float(v)

    return replace(row, hausdorff_pct=pct(rel["hausdorff"]), rms_pct=pct(rel["rms"]),
                   baseline_hausdorff_pct=pct(base["hausdorff"]), baseline_rms_pct=pct(base["rms"]))


__all__ = ["with_error"]
