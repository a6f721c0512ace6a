"""Rate against distortion: OBJ bytes against Hausdorff error for three models of a mesh,
swept over the error budget.

Notes
-----
*Models.* ``primitives``: the mesh with the regions the primitives found at a budget replace
(:func:`houghcore.pipeline.simplify`), everything else kept. ``decimation``: quadric edge
collapse of the whole mesh (``fast-simplification``, as :mod:`houghcore.assess.baseline`) at a
sweep of face fractions. ``hybrid``: the primitives of a budget plus the kept faces (the
rest) decimated with their borders, i.e. the primitive region boundaries, locked
(``pyfqmr`` with ``preserve_border``; fast-simplification cannot lock them), at a sweep of
fractions of the rest. A hybrid without primitives is decimation alone, so the hybrid
family also holds the decimation models (rows with ``primitives`` 0): its frontier is the
lower envelope of both, never above decimation's.

*Measured, never estimated.* Every row is a model that was built: its ``bytes`` are the
``v``/``f`` and primitive lines of its OBJ text with the primitives' ``#loop`` records and
``#end``, in the mesh's number format (geometry bytes,
:func:`houghcore.assess.assessment.geometry_bytes`, :func:`hybrid_text`; texture coordinates and
file normals are left out of every model alike), its error the two-sided Hausdorff distance
of the whole model against the original mesh measured to convergence
(:func:`houghcore.assess.converged.converged_compare`; for the primitives model, of the file decoded, as
a reader gets it and as ``table --error`` measures it), with its RMS, in % of the
bounding-box diagonal. ``frontier`` marks the rows no other row
of the same model beats in both bytes and error.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, replace

import numpy as np

from houghcore.model.hybrid import decimate_locked, hybrid_text

#: Error budgets swept, as fractions of the bounding-box diagonal.
DEFAULT_BUDGETS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
#: Fractions of the faces quadric decimation keeps.
DECIMATION_FRACTIONS = (0.5, 0.2, 0.1, 0.05, 0.02, 0.01)
#: Fractions of the rest's faces the hybrid's decimation keeps (1: the primitives model).
REST_FRACTIONS = (1.0, 0.5, 0.2, 0.1, 0.05, 0.02)
DEFAULT_KINDS = ("sphere", "cylinder", "plane")
MODELS = ("primitives", "decimation", "hybrid")
COLUMNS = ("model", "budget", "bytes", "hausdorff_pct", "rms_pct", "faces", "primitives", "fraction", "frontier")
#: Fewest faces a decimation is asked for.
MIN_FACES = 4


@dataclass(frozen=True)
class CurvePoint:
    """One measured model.

    Parameters
    ----------
    model : {"primitives", "decimation", "hybrid"}
    budget : float or None
        Error budget (fraction of the diagonal) the primitives were found at; None without.
    bytes : int
        Geometry bytes of its OBJ text.
    hausdorff, rms : float
        Two-sided error against the original, fractions of the diagonal.
    faces, primitives : int
        Triangles and primitive lines of the model.
    fraction : float or None
        Faces kept by its decimation (of the whole mesh, or of the rest); None for none.
    frontier : bool
        No other point of the same model has fewer-or-equal bytes and error, one fewer.
    """

    model: str
    budget: float | None
    bytes: int
    hausdorff: float
    rms: float
    faces: int
    primitives: int
    fraction: float | None = None
    frontier: bool = False

    def row(self) -> dict:
        return {
            "model": self.model,
            "budget": "" if self.budget is None else f"{self.budget:g}",
            "bytes": self.bytes,
            "hausdorff_pct": f"{100 * self.hausdorff:.6g}",
            "rms_pct": f"{100 * self.rms:.6g}",
            "faces": self.faces,
            "primitives": self.primitives,
            "fraction": "" if self.fraction is None else f"{self.fraction:g}",
            "frontier": int(self.frontier),
        }


def _primitives_at(mesh, budget: float, kinds, rest: str = "keep") -> tuple:
    """The primitives found at an error budget: the one call of the detection engine."""
    from houghcore.detectors.engine import run
    from houghcore.parameters import Parameters

    return tuple(run(mesh, Parameters(kinds=tuple(kinds), max_error=budget, rest=rest)).primitives)


def welded(mesh):
    """``mesh`` as the simplified OBJ holds it: a triangle soup welded by position
    (:func:`houghcore.io.objsize.working_parts`), in its number format; the decimation peer
    decimates that, never the soup."""
    from houghcore.io.load import from_arrays
    from houghcore.io.objsize import working_parts

    if getattr(mesh, "soup_weld", None) is None:
        return mesh
    v, f = working_parts(mesh)
    return from_arrays(v, f, number_format=mesh.number_format or "%.6f")


def _decoded_error(mesh, simp, rng) -> dict:
    """The relative Hausdorff and RMS errors of ``simp``'s file as it decodes, against ``mesh``
    (converged); both infinite when the file does not decode (its loops cross in a chart)."""
    from houghcore.assess.converged import converged_compare
    from houghcore.io.decoded import decoded_model

    try:
        dv, df = decoded_model(mesh, simp)  # what a reader of the file gets
    except ValueError:
        return {"hausdorff": math.inf, "rms": math.inf}
    return converged_compare(mesh, dv, df, rng=rng).relative


def _hybrid_at(mesh, budget: float, kinds, rng) -> list:
    """The ``rest="decimate"`` model at ``budget`` (the engine pricing each primitive against
    decimating its faces, the rest decimated within the budget) as its file decodes, and
    quadric decimation of the welded mesh at its bytes
    at its best (:func:`houghcore.assess.baseline.best_decimation`)."""
    from houghcore.assess.assessment import geometry_bytes
    from houghcore.assess.baseline import best_decimation
    from houghcore.pipeline import simplify

    prims = _primitives_at(mesh, budget, kinds, rest="decimate")
    simp = simplify(mesh, prims, rest="decimate", budget=budget)
    size = geometry_bytes(mesh, simp)
    rel = _decoded_error(mesh, simp, rng)
    hybrid = CurvePoint(
        "hybrid", budget, size, float(rel["hausdorff"]), float(rel["rms"]), len(simp.faces), len(simp.primitives)
    )
    peer, report = best_decimation(welded(mesh), size, rng=rng, number_format=mesh.number_format)
    rel = report.relative
    frac = len(peer.faces) / max(mesh.n_faces, 1)
    dec = CurvePoint(
        "decimation", budget, peer.bytes, float(rel["hausdorff"]), float(rel["rms"]), len(peer.faces), 0, frac
    )
    return [hybrid, dec]


def _decimate(vertices, faces, count: int):
    """Quadric decimation of a whole (merged) mesh to about ``count`` faces."""
    import fast_simplification

    v, f = fast_simplification.simplify(vertices, faces, target_count=count)
    return np.asarray(v, np.float64), np.asarray(f, np.int64).reshape(-1, 3)


def _point(model, budget, mesh, report, v, f, prims, fraction) -> CurvePoint:
    rel = report.relative
    size = len(hybrid_text(mesh, prims, v, f).encode("utf-8"))
    return CurvePoint(model, budget, size, float(rel["hausdorff"]), float(rel["rms"]), len(f), len(prims), fraction)


def mark_frontier(points) -> list[CurvePoint]:
    """``points`` with ``frontier`` set per model (Pareto-optimal in bytes and error)."""
    out = []
    for p in points:
        beaten = any(
            q.model == p.model
            and q.bytes <= p.bytes
            and q.hausdorff <= p.hausdorff
            and (q.bytes < p.bytes or q.hausdorff < p.hausdorff)
            for q in points
        )
        out.append(replace(p, frontier=not beaten))
    return out


def bytes_at(points, model: str, error: float) -> float:
    """Fewest bytes of a ``model`` point with Hausdorff at most ``error`` (inf: none)."""
    return min((p.bytes for p in points if p.model == model and p.hausdorff <= error), default=math.inf)


def error_at(points, model: str, size: float) -> float:
    """Least Hausdorff of a ``model`` point of at most ``size`` bytes (inf: none)."""
    return min((p.hausdorff for p in points if p.model == model and p.bytes <= size), default=math.inf)


def curve(
    mesh,
    budgets=DEFAULT_BUDGETS,
    *,
    kinds=DEFAULT_KINDS,
    decimation=DECIMATION_FRACTIONS,
    rest=REST_FRACTIONS,
    rest_mode: str = "keep",
    rng=0,
    progress=None,
) -> list[CurvePoint]:
    """Bytes and Hausdorff error of the three models of ``mesh`` (see the module notes).

    Parameters
    ----------
    mesh : houghcore.io.load.Mesh
    budgets : sequence of float
        Error budgets, fractions of the bounding-box diagonal, each in (0, 1].
    kinds : sequence of str
        Primitive kinds to look for.
    decimation, rest : sequence of float
        Face fractions in (0, 1] of the decimation alone and of the hybrid's rest
        (``rest_mode="keep"``).
    rest_mode : {"keep", "decimate"}
        ``"keep"``: the hybrid rows are the primitives of each budget with the rest decimated
        at the ``rest`` fractions, and the decimation rows as hybrids without primitives.
        ``"decimate"``: the hybrid row of each budget is the file ``simplify --rest decimate``
        writes (:func:`houghcore.pipeline.simplify`), decoded, beside a decimation row of the
        welded mesh at its bytes (with that ``budget``; ``fraction`` its faces kept); the
        decimation sweep is of the welded mesh.
    rng : int
        Seed of the error sampling.
    progress : callable, optional
        ``progress(done, total)`` after each budget.

    Returns
    -------
    list of CurvePoint
        Decimation rows first, then per budget its primitives row and hybrid rows, then the
        hybrid rows without primitives; ``frontier`` marked.

    Raises
    ------
    ValueError
        No faces, or a budget or fraction out of range.
    """
    from houghcore.assess.baseline import welded_mesh
    from houghcore.assess.converged import converged_compare
    from houghcore.parameters import check_rest

    check_rest(rest_mode)
    budgets, decimation, rest = (tuple(float(x) for x in seq) for seq in (budgets, decimation, rest))
    for name, seq in (("budget", budgets), ("decimation fraction", decimation), ("rest fraction", rest)):
        if not seq or not all(0 < x <= 1 for x in seq):
            raise ValueError(f"every {name} must lie in (0, 1], got {list(seq)}")
    if not mesh.n_faces:
        raise ValueError("the mesh has no faces")
    v0, f0 = welded_mesh(mesh)  # a soup welded as the file is written
    points, seen = [], {}
    for frac in sorted(set(decimation), reverse=True):
        dv, df = _decimate(v0, f0, max(MIN_FACES, round(frac * len(f0))))
        points.append(_point("decimation", None, mesh, converged_compare(mesh, dv, df, rng=rng), dv, df, (), frac))
    for k, budget in enumerate(budgets):
        prims = _primitives_at(mesh, budget, kinds)
        key = tuple((p.kind, tuple(np.asarray(p.faces).tolist())) for p in prims)
        if key not in seen:  # the same model as at an earlier budget: measured once
            seen[key] = _measure(mesh, prims, rest if rest_mode == "keep" else None, rng)
        points += [replace(p, budget=budget) for p in seen[key]]
        if rest_mode == "decimate":
            points += _hybrid_at(mesh, budget, kinds, rng)
        if progress:
            progress(k + 1, len(budgets))
    if rest_mode == "keep":
        points += [replace(p, model="hybrid", budget=None) for p in points if p.model == "decimation"]
    return mark_frontier(points)


def _measure(mesh, prims, rest, rng) -> list:
    """The primitives model of ``prims`` and its hybrids, the rest decimated to each fraction."""
    from houghcore.assess.assessment import geometry_bytes
    from houghcore.assess.baseline import merged_vertices
    from houghcore.assess.converged import converged_compare
    from houghcore.io.export import output_parts
    from houghcore.pipeline import simplify

    simp = simplify(mesh, prims)
    rel = _decoded_error(mesh, simp, rng)
    out = [
        CurvePoint(
            "primitives",
            None,
            geometry_bytes(mesh, simp),
            float(rel["hausdorff"]),
            float(rel["rms"]),
            len(output_parts(mesh, simp).faces),
            len(prims),
            None,
        )
    ]
    if not prims:
        return out
    if rest is None:  # rest_mode "decimate": the hybrid is measured on its own
        return out
    out.append(replace(out[0], model="hybrid", fraction=1.0))  # the rest not decimated
    if not len(simp.faces):
        return out
    rest_part = output_parts(mesh, simp)  # a soup's rest welded as the file writes it
    rv, rf = merged_vertices(rest_part.vertices, rest_part.faces)
    for frac in sorted(set(rest) - {1.0}, reverse=True):
        count = round(frac * len(rf))
        if count < MIN_FACES:
            continue
        dv, df = decimate_locked(rv, rf, count)
        if len(df) >= len(rf):
            continue  # nothing was collapsed (all of it is border)
        out.append(
            _point(
                "hybrid", None, mesh, converged_compare(mesh, dv, df, primitives=prims, rng=rng), dv, df, prims, frac
            )
        )
    return out


def curve_csv(points) -> str:
    """The rows as CSV, header :data:`COLUMNS`."""
    import csv

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for p in points:
        w.writerow(p.row())
    return buf.getvalue()


def curve_figure(points, title: str = "") -> tuple[bytes, bytes]:
    """Bytes against Hausdorff error, log-log: every model's points and its frontier; PNG and
    PDF bytes (matplotlib's Agg canvas, imported here only)."""
    from houghcore.assess._figures import agg_figure

    fig = agg_figure(6.4, 4.8)
    ax = fig.add_subplot(1, 1, 1)
    style = {"decimation": ("tab:blue", "o"), "primitives": ("tab:orange", "s"), "hybrid": ("tab:green", "^")}
    for model in ("decimation", "primitives", "hybrid"):
        pts = [p for p in points if p.model == model and 0 < p.hausdorff < math.inf]
        if not pts:
            continue
        color, marker = style[model]
        ax.scatter([100 * p.hausdorff for p in pts], [p.bytes for p in pts], c=color, marker=marker, s=14, alpha=0.35)
        front = sorted((p for p in pts if p.frontier), key=lambda p: p.hausdorff)
        ax.step(
            [100 * p.hausdorff for p in front],
            [p.bytes for p in front],
            where="post",
            color=color,
            label=model,
            lw=1.6 if model == "hybrid" else 1.2,
            ls="--" if model == "hybrid" else "-",
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Hausdorff error (% of bounding-box diagonal)")
    ax.set_ylabel("OBJ geometry bytes")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend()
    fig.tight_layout()
    out = []
    for fmt in ("png", "pdf"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, facecolor="white")
        out.append(buf.getvalue())
    return out[0], out[1]


def write_curve(
    path, out_dir, budgets=DEFAULT_BUDGETS, *, kinds=DEFAULT_KINDS, stem: str | None = None, **options
) -> tuple[list, list]:
    """Load ``path``, sweep :func:`curve` and write ``out_dir/<stem>.curve.{csv,png,pdf}``
    atomically.

    Returns
    -------
    (list of CurvePoint, list of pathlib.Path)
        The points and the files written.
    """
    from pathlib import Path

    from houghcore.io.atomic import atomic_write_bytes, atomic_write_text
    from houghcore.io.load import load_mesh

    mesh = load_mesh(path)
    points = curve(mesh, budgets, kinds=kinds, **options)
    stem = stem or Path(path).stem
    out = Path(out_dir)
    files = [out / f"{stem}.curve.{ext}" for ext in ("csv", "png", "pdf")]
    png, pdf = curve_figure(points, stem)
    atomic_write_text(files[0], curve_csv(points))
    atomic_write_bytes(files[1], png)
    atomic_write_bytes(files[2], pdf)
    return points, files


__all__ = [
    "COLUMNS",
    "CurvePoint",
    "DECIMATION_FRACTIONS",
    "DEFAULT_BUDGETS",
    "DEFAULT_KINDS",
    "MODELS",
    "REST_FRACTIONS",
    "bytes_at",
    "curve",
    "curve_csv",
    "curve_figure",
    "decimate_locked",
    "error_at",
    "hybrid_text",
    "mark_frontier",
    "welded",
    "write_curve",
]
