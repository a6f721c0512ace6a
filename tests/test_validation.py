"""Input validation at the public boundary, by property: only the documented error, one line.

- ``load_mesh`` on arbitrary bytes, token soup and mutated valid files under every extension
  raises only ``MeshError`` (one line, naming the file) and warns nothing; random valid
  small meshes written in every format load back exactly.
- ``from_arrays`` on arbitrary arrays (shapes, dtypes, NaN, huge and negative indices)
  raises only ``MeshError``/``ValueError`` with a one-line message, warns nothing, and
  returns a valid mesh otherwise.
- ``VoxelGrid``, ``vote`` and ``find_peaks`` raise ``ValueError`` naming the problem on
  invalid input and never raise on valid random small input (whose results keep their
  invariants); wrong types (None, str, complex, bool, object) too, never a TypeError or a
  silent cast or truncation.
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from houghcore.io.errors import MeshError
from houghcore.io.load import from_arrays, load_mesh
from houghcore.vote.dense import count_traversed, vote
from houghcore.vote.grid import GridTooLargeError, VoxelGrid
from houghcore.vote.peaks import find_peaks

#: Examples per property; ``HOUGH_FUZZ_EXAMPLES=2000 pytest tests/test_validation.py`` digs deeper.
FAST = settings(
    max_examples=int(os.environ.get("HOUGH_FUZZ_EXAMPLES", "40")),
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
EXTS = [".obj", ".ply", ".stl", ".off", ".glb", ".gltf"]


def _hostile():
    """tests/io/test_hostile.py (the file builders), imported by path."""
    name = "hostile_corpus"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).parent / "io" / "test_hostile.py")
        module = sys.modules[name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return sys.modules[name]


H = _hostile()


class Quiet:
    """Records every warning raised inside; ``.caught`` lists them."""

    def __enter__(self):
        self._cm = warnings.catch_warnings(record=True)
        self.caught = self._cm.__enter__()
        warnings.simplefilter("always")
        return self

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)


def _one_line(exc: BaseException) -> bool:
    return "\n" not in str(exc) and "\r" not in str(exc) and str(exc).strip() != ""


# == loaders ==============================================================================
@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("validation")


def _load(folder: Path, ext: str, data: bytes):
    """``load_mesh`` of ``data`` saved as ``fuzz<ext>``: the mesh, or the MeshError; any other
    exception or a warning fails."""
    path = folder / f"fuzz{ext}"
    path.write_bytes(data)
    with Quiet() as q:
        try:
            mesh = load_mesh(path)
        except MeshError as exc:
            mesh = exc
    assert not q.caught, [str(w.message) for w in q.caught]
    if isinstance(mesh, MeshError):
        assert _one_line(mesh) and str(mesh).startswith(f"{path}: "), str(mesh)
        return mesh
    assert mesh.n_faces > 0 and mesh.faces.min() >= 0 and mesh.faces.max() < mesh.n_vertices
    assert np.isfinite(mesh.vertices).all()
    return mesh


TOKENS = [
    "v",
    "vt",
    "vn",
    "f",
    "l",
    "p",
    "g x",
    "usemtl m",
    "#",
    "1",
    "2",
    "3",
    "-1",
    "-4",
    "0",
    "2.5",
    "nan",
    "inf",
    "1e999",
    "99999999999999999999",
    "1/1",
    "1//1",
    "1/1/1",
    "/",
    "\\",
    "solid",
    "facet normal 0 0 0",
    "outer loop",
    "vertex",
    "endloop",
    "endfacet",
    "endsolid",
    "OFF",
    "ply",
    "format ascii 1.0",
    "format binary_little_endian 1.0",
    "element vertex 3",
    "element face 1",
    "property float x",
    "property list uchar int vertex_indices",
    "end_header",
    "{",
    "}",
    "[",
    "]",
    '"asset"',
    '"nodes"',
    '"meshes"',
    ":",
    ",",
    "\xef\xbb\xbf",
    "\r",
    "\t",
]
token_soup = st.lists(st.lists(st.sampled_from(TOKENS), max_size=8).map(" ".join), max_size=30).map(
    lambda lines: "\n".join(lines).encode("latin-1")
)


@FAST
@given(ext=st.sampled_from(EXTS), data=st.binary(max_size=600))
def test_loaders_on_arbitrary_bytes_raise_only_mesh_error(folder, ext, data):
    _load(folder, ext, data)


@FAST
@given(ext=st.sampled_from(EXTS), data=token_soup)
def test_loaders_on_token_soup_raise_only_mesh_error(folder, ext, data):
    _load(folder, ext, data)


def _valid_files():
    h = H
    return {
        ".obj": h.obj_text,
        ".off": h.off_text,
        ".ply": h.ply_ascii,
        ".ply-binary": h.ply_binary,
        ".stl": h.stl_ascii,
        ".stl-binary": h.stl_binary,
        ".glb": lambda v, f: h.glb(*h.gltf_doc(v, f)),
        ".gltf": lambda v, f: h.gltf_text(v=v, f=f),
    }


# coordinates that every format writes exactly (%g, %.6f, float32): multiples of 1/8 below 1000
coordinate = st.integers(-7999, 7999).map(lambda k: k / 8)


@st.composite
def small_meshes(draw):
    n = draw(st.integers(3, 10))
    v = np.array(draw(st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=n, max_size=n)))
    f = np.array(draw(st.lists(st.tuples(*[st.integers(0, n - 1)] * 3), min_size=1, max_size=8)), np.int64)
    return v, f


@FAST
@given(kind=st.sampled_from(sorted(_valid_files())), mesh=small_meshes())
def test_random_valid_small_meshes_load_back_exactly_in_every_format(folder, kind, mesh):
    v, f = mesh
    m = _load(folder, kind.split("-")[0], _valid_files()[kind](v, f))
    assert not isinstance(m, MeshError), str(m)
    if kind.startswith(".stl"):  # an STL has 3 vertices per facet
        v, f = v[f].reshape(-1, 3), np.arange(3 * len(f)).reshape(-1, 3)
    np.testing.assert_array_equal(m.vertices, v)
    np.testing.assert_array_equal(m.faces, f)


@FAST
@given(
    kind=st.sampled_from(sorted(_valid_files())),
    mesh=small_meshes(),
    how=st.sampled_from(["truncate", "flip", "insert", "duplicate"]),
    at=st.floats(0, 1),
    junk=st.binary(min_size=1, max_size=16),
)
def test_mutated_valid_files_load_or_raise_only_mesh_error(folder, kind, mesh, how, at, junk):
    data = _valid_files()[kind](*mesh)
    k = min(int(at * len(data)), len(data) - 1)
    data = {
        "truncate": lambda: data[:k],
        "flip": lambda: data[:k] + bytes([data[k] ^ junk[0]]) + data[k + 1 :],
        "insert": lambda: data[:k] + junk + data[k:],
        "duplicate": lambda: data[:k] + data[k // 2 :],
    }[how]()
    _load(folder, kind.split("-")[0], data)


# == from_arrays ==========================================================================
any_dtype = st.one_of(
    hnp.scalar_dtypes(),
    hnp.unicode_string_dtypes(max_len=3),
    hnp.byte_string_dtypes(max_len=3),
    st.just(np.dtype(object)),
)
any_array = hnp.arrays(any_dtype, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4))
index_array = hnp.arrays(
    st.sampled_from([np.int8, np.int64, np.uint64, np.float64, np.float32, bool]),
    st.tuples(st.integers(0, 4), st.sampled_from([2, 3, 4])),
)
python_values = st.recursive(
    st.one_of(
        st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(), st.complex_numbers(), st.text(max_size=3)
    ),
    lambda inner: st.lists(inner, max_size=4),
    max_leaves=20,
)


def _from_arrays_checked(vertices, faces, **kwargs):
    with Quiet() as q:
        try:
            m = from_arrays(vertices, faces, path="in memory.obj", **kwargs)
        except ValueError as exc:  # MeshError is a ValueError
            assert _one_line(exc), str(exc)
            m = None
    assert not q.caught, [str(w.message) for w in q.caught]
    if m is not None:
        assert m.vertices.shape[1:] == (3,) and m.faces.shape[1:] == (3,) and np.isfinite(m.vertices).all()
        assert not len(m.faces) or (m.faces.min() >= 0 and m.faces.max() < m.n_vertices)
    return m


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@FAST
@given(vertices=st.one_of(any_array, python_values), faces=st.one_of(any_array, index_array, python_values))
def test_from_arrays_on_arbitrary_input_raises_only_one_line_value_errors(vertices, faces):
    _from_arrays_checked(vertices, faces)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@FAST
@given(
    mesh=small_meshes(),
    which=st.sampled_from(["texcoords", "file_normals"]),
    values=st.one_of(any_array, python_values),
    index=st.one_of(any_array, index_array, python_values),
)
def test_from_arrays_corner_attributes_on_arbitrary_input(mesh, which, values, index):
    _from_arrays_checked(*mesh, **{which: values, "face_" + which: index})


@FAST
@given(
    mesh=small_meshes(),
    dtype=st.sampled_from([np.float32, np.float64, np.int32]),
    fdtype=st.sampled_from([np.int32, np.int64, np.uint16, np.float64]),
)
def test_from_arrays_on_valid_input_keeps_the_arrays_and_copies(mesh, dtype, fdtype):
    v, f = mesh[0].astype(dtype), mesh[1].astype(fdtype)
    v0, f0 = v.copy(), f.copy()
    m = _from_arrays_checked(v, f)
    np.testing.assert_array_equal(m.vertices, v0.astype(np.float64))
    np.testing.assert_array_equal(m.faces, f0.astype(np.int64))
    v[...] = 7
    assert not np.shares_memory(m.vertices, v) and (m.vertices == v0).all()


@pytest.mark.parametrize(
    "vertices, faces, problem",
    [
        (np.zeros((3, 3)) + 1j, [[0, 1, 2]], "vertices must be real numbers"),
        (np.zeros((3, 3), "m8[s]"), [[0, 1, 2]], "vertices must be real numbers"),
        (np.zeros((3, 3)), np.array([[0, 1, 2**64 - 1]], np.uint64), "in int64 range"),
        (np.zeros((3, 3)), [[0, 1, np.inf]], "face indices must be integers"),
        (np.zeros((3, 3)), [[0, 1, 1e30]], "face indices must be integers"),
        (np.zeros((3, 3)), [[0, 1, 2**70]], "face indices must be integers"),
        (np.full((3, 3), 1e200), [[0, 1, 2]], "vertex 0 has a coordinate too large to compute with"),
        (np.zeros((3, 3)), [[0, 1, -1]], "face 0 refers to vertex -1"),
        (np.zeros((3, 3)), [[0, 1, 3]], "face 0 refers to vertex 3, but there are 3 vertices"),
    ],
)
def test_from_arrays_names_the_problem(vertices, faces, problem):
    assert _from_arrays_checked(vertices, faces) is None  # refused on one line, without a warning
    with pytest.raises(MeshError) as info:
        from_arrays(vertices, faces, path="in memory.obj")
    assert problem in str(info.value) and str(info.value).startswith("in memory.obj: ")


# == VoxelGrid ============================================================================
finite = st.floats(-1e6, 1e6, allow_nan=False)
positive = st.floats(1e-6, 1e6)


@FAST
@given(
    origin=st.tuples(finite, finite, finite),
    cell=positive,
    shape=st.tuples(*[st.integers(1, 10**6)] * 3),
    ijk=st.tuples(*[st.floats(0, 1)] * 3),
)
def test_voxel_grid_on_valid_input(origin, cell, shape, ijk):
    g = VoxelGrid(origin, cell, shape)
    assert g.shape == shape and g.n_cells == math.prod(shape) and np.isfinite(g.bounds).all()
    c = np.minimum((np.array(ijk) * shape).astype(np.int64), np.array(shape) - 1)
    np.testing.assert_array_equal(g.world_to_index(g.cell_center(c)), c)


bad_number = st.sampled_from([math.nan, math.inf, -math.inf])


@FAST
@given(data=st.data(), what=st.sampled_from(["origin-value", "origin-length", "cell", "shape-value", "shape-length"]))
def test_voxel_grid_rejects_invalid_values_naming_them(data, what):
    origin, cell, shape = [0.0, 0.0, 0.0], 1.0, [2, 2, 2]
    if what == "origin-value":
        origin[data.draw(st.integers(0, 2))] = data.draw(bad_number)
    elif what == "origin-length":
        origin = data.draw(st.lists(finite, max_size=6).filter(lambda x: len(x) != 3))
    elif what == "cell":
        cell = data.draw(st.one_of(bad_number, st.floats(-1e6, 0)))
    elif what == "shape-value":
        shape[data.draw(st.integers(0, 2))] = data.draw(st.integers(-10, 0))
    else:
        shape = data.draw(st.lists(st.integers(1, 5), max_size=6).filter(lambda x: len(x) != 3))
    with pytest.raises(ValueError) as info:
        VoxelGrid(tuple(origin), cell, tuple(shape))
    assert {"origin": "origin", "cell": "cube size", "shape": "shape"}[what.split("-")[0]] in str(info.value)
    assert _one_line(info.value)


@pytest.mark.parametrize(
    "origin, cell, shape, named",
    [
        pytest.param((0, 0, 0), None, (2, 2, 2), "cube size", id="cell-None"),
        pytest.param((0, 0, 0), "1", (2, 2, 2), "cube size", id="cell-str"),
        pytest.param((0, 0, 0), 1j, (2, 2, 2), "cube size", id="cell-complex"),
        pytest.param(5, 1.0, (2, 2, 2), "origin", id="origin-scalar"),
        pytest.param(None, 1.0, (2, 2, 2), "origin", id="origin-None"),
        pytest.param("abc", 1.0, (2, 2, 2), "origin", id="origin-str"),
        pytest.param((0, 0, 0), 1.0, (2.5, 2, 2), "shape", id="shape-2.5"),
        pytest.param((0, 0, 0), 1.0, (math.nan, 2, 2), "shape", id="shape-nan"),
        pytest.param((0, 0, 0), 1.0, (10**20, 1, 1), "shape", id="shape-1e20"),
        pytest.param((0, 0, 0), 1.0, None, "shape", id="shape-None"),
    ],
)
def test_voxel_grid_rejects_wrong_types_naming_them(origin, cell, shape, named):
    with pytest.raises(ValueError, match=named) as info:
        VoxelGrid(origin, cell, shape)
    assert _one_line(info.value)


def test_voxel_grid_accepts_numpy_and_integral_values():
    g = VoxelGrid(np.array([0, 1, 2], np.int32), np.float32(0.5), np.array([2, 3, 4]))
    assert (g.origin, g.cell_size, g.shape) == ((0.0, 1.0, 2.0), 0.5, (2, 3, 4))
    assert all(type(v) is int for v in g.shape) and type(g.cell_size) is float
    assert VoxelGrid([0.0, 0, 0], 1, (2.0, np.int64(3), 4)).shape == (2, 3, 4)


def test_voxel_grid_counts_cells_without_overflow():
    g = VoxelGrid((0, 0, 0), 1.0, (2**32, 2**32, 1))
    assert g.n_cells == 2**64
    with pytest.raises(GridTooLargeError):
        g.check_memory(4)


# == vote =================================================================================
@st.composite
def grids(draw):
    shape = draw(st.tuples(*[st.integers(1, 6)] * 3))
    return VoxelGrid(draw(st.tuples(*[st.floats(-5, 5)] * 3)), draw(st.floats(0.1, 2.0)), shape)


@st.composite
def lines(draw, n=None):
    n = draw(st.integers(0, 20)) if n is None else n
    p = draw(hnp.arrays(np.float64, (n, 3), elements=st.floats(-10, 10)))
    d = draw(hnp.arrays(np.float64, (n, 3), elements=st.floats(-1, 1)))
    d[np.abs(d).max(axis=1) < 1e-3] = [0.0, 0.0, 1.0]  # nonzero directions
    return p, d


@FAST
@given(grid=grids(), pd=lines(), data=st.data())
def test_vote_on_valid_input(grid, pd, data):
    p, d = pd
    mask = data.draw(hnp.arrays(np.bool_, len(p)))
    with Quiet() as q:
        v = vote(p, d, grid)
        weighted = vote(p, d, grid, weights=np.ones(len(p)))
        masked = vote(p, d, grid, mask=mask)
    assert not q.caught
    assert v.shape == grid.shape and v.dtype == np.int32 and weighted.dtype == np.float64
    assert v.min() >= 0 and v.max() <= len(p)  # each line once per cube at most
    assert v.sum() == count_traversed(p, d, grid)
    np.testing.assert_array_equal(weighted, v)
    np.testing.assert_array_equal(masked, vote(p[mask], d[mask], grid))


@FAST
@given(
    grid=grids(),
    pd=lines(n=4),
    what=st.sampled_from(
        [
            "points-shape",
            "directions-shape",
            "nan-point",
            "inf-direction",
            "zero-direction",
            "weights-shape",
            "weights-nan",
            "mask-dtype",
            "mask-shape",
        ]
    ),
    k=st.integers(0, 3),
)
def test_vote_rejects_invalid_input_naming_it(grid, pd, what, k):
    p, d = pd
    kwargs = {}
    if what == "points-shape":
        p = p[:, :2]
    elif what == "directions-shape":
        d = d[:3]
    elif what == "nan-point":
        p[k, k % 3] = np.nan
    elif what == "inf-direction":
        d[k, k % 3] = np.inf
    elif what == "zero-direction":
        d[k] = 0.0
    elif what == "weights-shape":
        kwargs["weights"] = np.ones(k)
    elif what == "weights-nan":
        kwargs["weights"] = np.where(np.arange(4) == k, np.nan, 1.0)
    elif what == "mask-dtype":
        kwargs["mask"] = np.ones(4, np.int64)
    else:
        kwargs["mask"] = np.ones(k, bool)
    named = {
        "points": "points",
        "directions": "directions",
        "nan": "non-finite",
        "inf": "non-finite",
        "zero": "zero direction",
        "weights": "weights",
        "mask": "mask",
    }[what.split("-")[0]]
    with pytest.raises(ValueError, match=named) as info:
        vote(p, d, grid, **kwargs)
    assert _one_line(info.value)


def _one_line_vote(**kw):
    grid = VoxelGrid((0, 0, 0), 1.0, (4, 4, 4))
    args = {"points": np.full((1, 3), 0.5), "directions": np.array([[1.0, 0.2, 0.1]]), "grid": grid}
    args.update(kw)
    return args


@pytest.mark.parametrize(
    "args, named",
    [
        pytest.param(_one_line_vote(points=np.full((1, 3), 0.5) + 1j), "points", id="points-complex"),
        pytest.param(_one_line_vote(grid=None), "grid", id="grid-None"),
        pytest.param(
            _one_line_vote(directions=np.array([[1.0, 0.2, 0.1]]) * 1j), "directions", id="directions-complex"
        ),
        pytest.param(_one_line_vote(points=np.full((1, 3), "0.5")), "points", id="points-str"),
    ],
)
def test_vote_rejects_wrong_types_naming_them(args, named):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=named):
            vote(args["points"], args["directions"], args["grid"])


# == find_peaks ===========================================================================
@FAST
@given(
    grid=grids(),
    data=st.data(),
    min_distance=st.integers(1, 3),
    threshold=st.one_of(st.none(), st.integers(0, 10)),
    num_peaks=st.one_of(st.none(), st.integers(1, 5)),
    dtype=st.sampled_from([np.int32, np.float64]),
)
def test_find_peaks_on_valid_input(grid, data, min_distance, threshold, num_peaks, dtype):
    votes = data.draw(hnp.arrays(dtype, grid.shape, elements=st.integers(0, 20)))
    exclude = np.array(
        data.draw(st.lists(st.tuples(*[st.integers(0, s - 1) for s in grid.shape]), max_size=3)), np.int64
    ).reshape(-1, 3)
    pk = find_peaks(votes, grid, min_distance=min_distance, threshold=threshold, num_peaks=num_peaks, exclude=exclude)
    assert len(pk.cells) == len(pk.votes) == len(pk.centers) <= (num_peaks or votes.size)
    assert (np.diff(pk.votes) <= 0).all()  # rank order
    assert (pk.votes >= (2 if threshold is None else threshold)).all() and (pk.votes > 0).all()
    np.testing.assert_array_equal(pk.votes, votes[tuple(pk.cells.T)])
    np.testing.assert_allclose(pk.centers, grid.cell_center(pk.cells))
    excluded = {tuple(c) for c in exclude.tolist()}
    for i, c in enumerate(pk.cells):
        assert tuple(c) not in excluded
        lo, hi = np.maximum(c - min_distance, 0), c + min_distance + 1
        assert votes[c[0], c[1], c[2]] == votes[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]].max()  # local maximum
        for c2 in pk.cells[:i]:
            assert np.abs(c - c2).max() > min_distance


@FAST
@given(grid=grids(), what=st.sampled_from(["votes-shape", "min_distance"]), k=st.integers(-3, 0))
def test_find_peaks_rejects_invalid_values_naming_them(grid, what, k):
    votes, kwargs = np.zeros(grid.shape), {}
    if what == "votes-shape":
        votes = np.zeros(tuple(s + 1 - k for s in grid.shape))
    else:
        kwargs["min_distance"] = k
    with pytest.raises(ValueError, match=what.split("-")[0]) as info:
        find_peaks(votes, grid, **kwargs)
    assert _one_line(info.value)


G4 = VoxelGrid((0, 0, 0), 1.0, (4, 4, 4))
V4 = np.zeros((4, 4, 4))
V4[1, 1, 1], V4[3, 0, 0] = 5, 3


@pytest.mark.parametrize(
    "votes, kwargs, named",
    [
        pytest.param(V4, {"num_peaks": -1}, "num_peaks", id="num_peaks--1"),
        pytest.param(V4, {"min_distance": 1.5}, "min_distance", id="min_distance-1.5"),
        pytest.param(V4, {"min_distance": math.nan}, "min_distance", id="min_distance-nan"),
        pytest.param(V4, {"min_distance": "1"}, "min_distance", id="min_distance-str"),
        pytest.param(V4, {"threshold": math.nan}, "threshold", id="threshold-nan"),
        pytest.param(V4, {"threshold": "2"}, "threshold", id="threshold-str"),
        pytest.param(V4, {"exclude": [[9, 9, 9]]}, "exclude", id="exclude-outside"),
        pytest.param(V4, {"exclude": [[-1, 0, 0]]}, "exclude", id="exclude-negative"),
        pytest.param(V4, {"exclude": [[1.5, 1, 1]]}, "exclude", id="exclude-float"),
        pytest.param(V4, {"exclude": [[1, 2]]}, "exclude", id="exclude-shape"),
        pytest.param(V4 + 1j, {}, "votes", id="votes-complex"),
        pytest.param(V4 > 0, {}, "votes", id="votes-bool"),
        pytest.param(V4.astype(str), {}, "votes", id="votes-str"),
        pytest.param(V4.astype(object), {}, "votes", id="votes-object"),
        pytest.param(V4, {"grid": None}, "grid", id="grid-None"),
    ],
)
def test_find_peaks_rejects_wrong_input_naming_it(votes, kwargs, named):
    kwargs = dict(kwargs)
    grid = kwargs.pop("grid", G4)
    with pytest.raises(ValueError, match=named) as info:
        find_peaks(votes, grid, **kwargs)
    assert _one_line(info.value)


def test_find_peaks_with_num_peaks_0_finds_none():
    assert len(find_peaks(V4, G4, num_peaks=0)) == 0
    assert len(find_peaks(V4, G4, num_peaks=1)) == 1


@pytest.mark.parametrize(
    "exclude",
    [
        None,
        [],
        np.zeros((0, 3), np.int64),
        np.zeros((0, 3)),
        np.array([[3, 0, 0]], np.int32),
        [3, 0, 0],
        [[3.0, 0.0, 0.0]],
    ],
)
def test_find_peaks_accepts_every_form_of_exclude(exclude):
    cells = find_peaks(V4, G4, exclude=exclude).cells.tolist()
    assert cells == ([[1, 1, 1], [3, 0, 0]] if exclude is None or not len(exclude) else [[1, 1, 1]])
