"""The work the controller runs off the GUI thread: thin calls into :mod:`houghcore`.

Nothing here re-implements a step of the method: the candidates are the states of
``houghcore.detectors.engine`` (the CLI's ``engine.run`` steps them too) and the rest calls the same
``houghcore.pipeline`` / ``houghcore.io.export`` functions the CLI uses. No Qt here, so
these run in a worker thread (or inline in tests) and can be tested on their own.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from houghcore.io.load import Mesh
    from houghcore.vote.normals import FaceFrames

#: At most this many normals (and voting lines) are drawn; larger sets are subsampled.
MAX_LINES = 20_000


@dataclass(frozen=True)
class Loaded:
    """A mesh ready for analysis: the mesh, its face frames and the file's sha256."""

    mesh: Mesh
    frames: FaceFrames
    sha256: str = ""


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load(path) -> Loaded:
    """Read and validate a mesh file, compute its face frames, warm the voting kernel up."""
    from houghcore.io.load import load_mesh

    mesh = load_mesh(path)
    return prepare(mesh, sha256=file_sha256(path))


def prepare(mesh, *, sha256: str = "") -> Loaded:
    """Face frames of an in-memory mesh (the first vote then compiles or loads the kernel)."""
    from houghcore.vote.normals import face_frames

    return Loaded(mesh, face_frames(mesh.vertices, mesh.faces), sha256)


def lod_mesh(vertices, faces, target: int):
    """A level-of-detail copy of the mesh with about ``target`` faces, for drawing while the
    user interacts: decimated by ``fast_simplification`` (quadric edge collapse), or, without
    it, a subsample of the faces. ``(vertices, faces)``; never used for votes."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    if len(f) <= target:
        return v, f
    try:
        import fast_simplification

        pv_, pf = fast_simplification.simplify(
            v.astype(np.float32), f.astype(np.int32), target_reduction=1.0 - target / len(f)
        )
        if len(pf):
            return np.asarray(pv_, np.float64), np.asarray(pf, np.int64)
    except ImportError:
        pass
    return v, f[subsample(len(f), target)]


def subsample(n: int, limit: int = MAX_LINES, *, rng=0) -> np.ndarray:
    """Sorted indices of at most ``limit`` of ``n`` items (all of them when n <= limit)."""
    if n <= limit:
        return np.arange(n)
    return np.sort(np.random.default_rng(rng).choice(n, limit, replace=False))


def same(sub, cand) -> bool:
    """Is the accepted/rejected substitution ``sub`` the engine candidate ``cand`` (same kind, same faces)?"""
    return sub.kind == cand.kind and tuple(sub.faces) == tuple(int(v) for v in cand.faces)


def impose(state, prim):
    """``state`` with ``prim`` taken although it is none of its candidates (a substitution of
    another kind, or one restored from a workspace): :meth:`EngineState.accept` of a
    candidate made of it (its own line bytes counted by the engine's sizer)."""
    from houghcore.detectors.engine import Candidate

    own = state.context.sizer.primitive_bytes(prim)
    return state.accept(Candidate(prim, 0.0, 0, int(own), dict(getattr(prim, "info", {}) or {})))


def engine_states(mesh, frames, params, base, subs):
    """The engine states after taking each of ``subs`` in turn, from ``base`` (an
    ``EngineState``, or None: ``houghcore.detectors.engine.start``). A substitution that is one of the
    state's candidates is accepted as that candidate (``state.accept``, the CLI's step);
    any other is imposed (:func:`impose`). Returns ``[(state, evidence), ...]``: the state
    before the first substitution when ``base`` is None, then one per substitution;
    ``evidence`` is the sphere detector's votes per scale as they were then (its memory is
    the latest evidence of the run, so it is copied with each state)."""
    from app.controllers.workers import report
    from houghcore.detectors.engine import start

    out = []
    state = base
    if state is None:
        report(f"voting and ranking {', '.join(params.kinds)} on {mesh.n_faces:,} faces")
        state = start(mesh, params, frames=frames)
        out.append((state, evidence_of(state)))
    for i, sub in enumerate(subs):
        report("substitution", i + 1, len(subs))
        cand = next((c for c in state.pool.get(sub.kind, ()) if same(sub, c)), None)
        nxt = state.accept(cand) if cand is not None else None
        if nxt is None or len(nxt.taken) == len(state.taken):
            nxt = impose(state, sub.primitive)
        state = nxt
        out.append((state, evidence_of(state)))
    return out


def votes_then_states(mesh, frames, params, base, subs):
    """:func:`engine_states`, first yielding ``(grid, votes)``: the sphere detector's exact
    accumulator at the fixed cube size of ``params`` (the same grid and the same
    ``cast_votes`` call as the detector's first round), so the view can show the new votes
    while the engine fits, ranks and sizes the candidates (seconds on a million faces). The
    yield is also where a job made stale by a newer cube size stops. Nothing is yielded when
    there is no single fixed dense grid or ``base`` is given (votes of a later round)."""
    from houghcore.detectors.engine import sphere_lines
    from houghcore.detectors.registry import sphere_grids
    from houghcore.vote.votes import cast_votes

    grids = (
        sphere_grids(mesh, params) if base is None and "sphere" in params.kinds and params.cell_size is not None else []
    )
    if len(grids) == 1:
        lines = sphere_lines(mesh, frames)
        votes = cast_votes(
            lines.frames, grids[0], active=lines.voters(frames.valid), area_weighted=params.area_weighted
        )
        if not votes.is_sparse:
            yield grids[0], votes.data
    return engine_states(mesh, frames, params, base, subs)


#: File formats whose writers put +Y up (Wavefront OBJ by custom, glTF by its specification);
#: the others (STL, PLY, OFF: CAD and scanners) put +Z up.
Y_UP_SUFFIXES = (".obj", ".gltf", ".glb")
FLAT = 0.25  # an extent under this share of the other two is a part's thickness


def guess_up(mesh) -> tuple | None:
    """``(axis, why)``: the up axis a mesh file was most likely written with, or None to keep
    the default ("z"). An OBJ or glTF taller in y than in z is Y-up (the cow, a standing
    figure); an STL, PLY or OFF part thin in y only is Y-up (a tray exported lying in XZ)."""
    import os

    lo, hi = mesh.bounds
    x, y, z = (float(v) for v in (hi - lo))
    suffix = os.path.splitext(mesh.path or "")[1].lower()
    if suffix in Y_UP_SUFFIXES and y > 1.05 * z:
        return "y", f"a {suffix[1:].upper()} taller in y than in z"
    if suffix and suffix not in Y_UP_SUFFIXES and y < FLAT * min(x, z):
        return "y", f"a part thin in y ({suffix[1:].upper()})"
    return None


def evidence_of(state) -> dict:
    """``{scale index: (grid, votes, peaks)}`` of the sphere detector now (empty without spheres)."""
    return dict(state.memory.get("sphere", {}).get("votes", {}))


def table(mesh, spheres, budget=None):
    """Table I before/after for the mesh with ``spheres`` substituted (the file recording
    ``budget``, a fraction of the diagonal, as the export writes it)."""
    from houghcore.pipeline import simplify, table_row

    return table_row(mesh, simplify(mesh, list(spheres), budget=budget))


def export_model(mesh, primitives, params, out, *, preview=None) -> list[str]:
    """Write the simplified OBJ, its primitives sidecar and optionally a preview, as the CLI.

    The very function ``houghcore.cli.commands.cmd_simplify`` calls; refuses to overwrite the input
    mesh. Returns the paths written.
    """
    from houghcore.io.export import write_simplified
    from houghcore.parameters import budget_of, rule_of
    from houghcore.pipeline import simplify

    simp = simplify(mesh, list(primitives), budget=budget_of(params), rule=rule_of(params))  # as the engine took them
    w = write_simplified(out, mesh, simp, parameters=params.as_dict(), preview=preview)
    return [str(w["obj"]), str(w["sidecar"])] + ([str(w["preview"])] if w["preview"] else [])


def smallest_cell(bounds, params, lo: float, hi: float, *, share: float) -> float:
    """The smallest cube size in ``[lo, hi]`` whose grid, for a mesh of ``bounds`` and the
    ``params`` of its grids, takes at most ``share`` of the memory budget (the viewer's
    ``grid_for`` refuses none at or above it, and a vote there stays interactive); ``lo`` when
    it fits, ``hi`` when nothing smaller does."""
    from houghcore.parameters import make_grid
    from houghcore.vote.grid import memory_budget

    budget = share * memory_budget()
    itemsize = 8 if params.area_weighted else 4

    def fits(s: float) -> bool:
        try:
            grid = make_grid(bounds, replace(params, cell_size=float(s)))
            grid.check_memory(itemsize, budget=int(budget))
        except ValueError:
            return False
        return True

    if fits(lo):
        return lo
    if not fits(hi):
        return hi
    for _ in range(40):  # bisection in log scale: the grid's cubes grow as 1 / s^3
        mid = (lo * hi) ** 0.5
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
        if hi / lo < 1.001:
            break
    return hi
