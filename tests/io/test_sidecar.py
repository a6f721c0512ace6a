"""The provenance sidecar says what each primitive replaced: ``faces`` is the list of the input
faces it took (indices into the input's faces, in its order), for every kind and every seed
(a Hough peak, a flat patch, a merge of two candidates), and a provenance key never shadows
a field of the record."""

from __future__ import annotations

import json

import numpy as np
import pytest

import houghcore.detectors.regions as regions
from houghcore import synthetic as S
from houghcore.cli.main import main
from houghcore.io.export import write_obj
from houghcore.io.load import load_mesh
from houghcore.io.objsize import working_parts
from houghcore.kinds import Cone, Cylinder, Plane, Sphere, Torus

PRIMITIVES = {
    "sphere": Sphere((0, 0, 0), 1.0, [0, 1]),
    "cylinder": Cylinder((0, 0, 0), (0, 0, 1), 1.0, 0.0, 1.0, [2]),
    "plane": Plane((0, 0, 1), 0.5, [[0, 0, 0.5], [1, 0, 0.5], [0, 1, 0.5]], [3, 4]),
    "cone": Cone((0, 0, 0), (0, 0, 1), 0.5, 0.1, 1.0, [5]),
    "torus": Torus((0, 0, 0), (0, 0, 1), 1.0, 0.2, [6]),
}


@pytest.mark.parametrize("kind", list(PRIMITIVES))
def test_a_provenance_key_never_shadows_the_record(kind):
    from dataclasses import replace

    p = PRIMITIVES[kind]
    assert tuple(p.fields()) == type(p).FIELDS  # the reserved keys are the JSON's own
    d = p.as_dict()
    assert d["faces"] == [int(v) for v in p.faces] and all(type(v) is int for v in d["faces"])
    for key in sorted(type(p).record_keys()):
        with pytest.raises(ValueError, match=repr(key)):
            replace(p, info={"seed": "flat patch", key: 2})
    info = {"votes": 3.0}
    q = replace(p, info=info)
    info["faces"] = 99  # the caller's dict changing later does not reach the primitive
    assert q.as_dict()["faces"] == d["faces"] and q.as_dict()["votes"] == 3.0 and "faces" not in q.info


def _removed(mesh, out) -> set:
    """The input faces the written OBJ no longer holds: its ``f`` records are the kept input
    faces in input order, so they are matched in order against the input's faces, each face
    named by its corners' ``v`` text (the writer prints the welded input vertices)."""
    fmt = mesh.number_format or "%.6f"
    wv, wf = working_parts(mesh)
    text = [fmt % x for x in wv.ravel()]
    vkey = [" ".join(text[3 * i : 3 * i + 3]) for i in range(len(wv))]
    lines = out.read_text().splitlines()
    ov = [s[2:] for s in lines if s.startswith("v ")]
    of = [tuple(ov[int(t.split("/")[0]) - 1] for t in s.split()[1:]) for s in lines if s.startswith("f ")]
    kept, i = set(), 0
    for face in of:
        while tuple(vkey[v] for v in wf[i]) != face:
            i += 1
        kept.add(i)
        i += 1
    return set(range(mesh.n_faces)) - kept


def _merges(monkeypatch) -> list:
    """Every primitive :func:`houghcore.detectors.regions.merged` refits (the engine merges two
    candidates of one surface through it)."""
    made: list = []
    merged = regions.merged

    def spy(a, b, vertices, faces, coarse=None):
        u = merged(a, b, vertices, faces, coarse)
        if u is not None:
            made.append(u)
        return u

    monkeypatch.setattr(regions, "merged", spy)
    return made


def _surface(p) -> tuple:
    """A primitive's surface parameters (its region's extent aside: the region steps keep them)."""
    n = {"sphere": 4, "cylinder": 7, "plane": 4, "cone": 7, "torus": 8}[p["kind"]]
    return (p["kind"], *np.round(_numbers(p)[:n], 9))


def _numbers(p) -> list:
    k = p["kind"]
    if k == "sphere":
        return [*p["center"], p["radius"]]
    if k == "cylinder":
        return [*p["axis_point"], *p["axis"], p["radius"]]
    if k == "plane":
        return [*p["normal"], p["offset"]]
    if k == "cone":
        return [*p["apex"], *p["axis_direction"], p["half_angle"]]
    return [*p["center"], *p["axis_direction"], p["major_radius"], p["minor_radius"]]


def _seed(p, merged: set) -> str:
    if p.get("seed") == "flat patch":
        return "flat patch"
    return "merge" if _surface(p) in merged else "hough"


def _check(mesh, out, merged) -> set:
    """Every primitive of the sidecar names its faces as a list of input indices; together they
    are exactly the faces the OBJ no longer holds, each once. Returns the (kind, seed) seen."""
    side = json.loads(out.with_name(out.stem + ".primitives.json").read_text())
    prims = side["primitives"]
    assert prims
    taken: list = []
    for p in prims:
        faces = p["faces"]
        assert isinstance(faces, list) and faces and all(type(v) is int for v in faces), p["kind"]
        assert faces == sorted(set(faces)) and faces[0] >= 0 and faces[-1] < mesh.n_faces
        taken += faces
    assert len(taken) == len(set(taken))  # no face replaced twice
    assert set(taken) == _removed(mesh, out)
    surfaces = {_surface({"kind": u.kind, **u.fields()}) for u in merged}
    return {(p["kind"], _seed(p, surfaces)) for p in prims}


SCENES = {
    "sphere_and_box": lambda: S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 2)),
    "chamfered_cylinder": lambda: S.weld(S.combine(*S.chamfered_cylinder())),
    "filleted_cylinder": lambda: S.weld(S.combine(*S.filleted_cylinder())),
}


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_sidecar_names_the_faces_of_every_kind_and_seed(tmp_path, monkeypatch, capsys):
    seen: set = set()
    for name, scene in SCENES.items():
        sc = scene()
        path = tmp_path / f"{name}.obj"
        write_obj(path, sc.vertices, sc.faces, number_format="%.9g")
        out = tmp_path / f"{name}.simplified.obj"
        merged = _merges(monkeypatch)
        assert main(["simplify", str(path), "-o", str(out), "--kinds", "all"]) == 0
        seen |= _check(load_mesh(path), out, merged)
    capsys.readouterr()
    kinds = {k for k, _ in seen}
    assert kinds == {"sphere", "cylinder", "plane", "cone", "torus"}, seen
    assert {"hough", "merge"} <= {s for _, s in seen}, seen


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_sidecar_of_a_cad_part_names_the_faces_of_its_flat_patches(shared_models, tmp_path, monkeypatch):
    """A machined part at 0.1 %: its walls and floors are flat-patch planes (their sidecar
    entries said ``"faces": 2`` before, the patch's count, not what the plane replaced)."""
    path = shared_models / "cad" / "angle_block.STL"
    if not path.is_file():
        pytest.skip(f"{path} not available")
    out = tmp_path / "angle_block.obj"
    merged = _merges(monkeypatch)
    assert main(["simplify", str(path), "-o", str(out), "--kinds", "all", "--max-error", "0.001"]) == 0
    seen = _check(load_mesh(path), out, merged)
    assert ("plane", "flat patch") in seen and ("cylinder", "hough") in seen, seen
