"""The public API: load a mesh, detect primitives, simplify, write, rebuild, count.

The functions a notebook needs, each a thin, documented door onto the one pipeline the
command line and the viewer run; :func:`load_mesh` and :func:`from_arrays` are those of
:mod:`houghcore.io.load` (:mod:`houghcore.pipeline`, :mod:`houghcore.detectors.engine`).
``import houghcore as hc`` loads this module only when one of its names is first used.

Examples
--------
>>> import houghcore as hc
>>> from houghcore import synthetic
>>> can = synthetic.weld(synthetic.combine(*synthetic.closed_cylinder(radius=0.5, height=2.0)))
>>> mesh = hc.from_arrays(can.vertices, can.faces)
>>> result = hc.detect(mesh, kinds="all", max_error=1e-3, objective="coverage")
>>> sorted({p.kind for p in result.primitives})
['cylinder', 'plane']
>>> model = hc.simplify(mesh, result)
>>> len(model.faces) < mesh.n_faces
True
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from houghcore.detectors.engine import EngineResult, run
from houghcore.io.load import Mesh, from_arrays, load_mesh
from houghcore.model.substitute import Simplified
from houghcore.parameters import Parameters

__all__ = ["Model", "load_mesh", "from_arrays", "detect", "simplify", "write_simplified", "rebuild", "table"]


@dataclass(frozen=True)
class Model:
    """A simplified model: the mesh it comes from, what is kept of it, and the primitives.

    Parameters
    ----------
    mesh : Mesh
        The input mesh.
    simplified : Simplified
        The kept faces and vertices (input order) and the primitives that replace the rest.
    parameters : Parameters
        What decided the detection; written to the provenance sidecar.
    """

    mesh: Mesh
    simplified: Simplified
    parameters: Parameters

    @property
    def primitives(self) -> tuple:
        """The primitives, in the order the engine took them."""
        return self.simplified.primitives

    @property
    def vertices(self):
        """The kept vertices, ``(n', 3)``."""
        return self.simplified.vertices

    @property
    def faces(self):
        """The kept faces, ``(m', 3)``, indexing :attr:`vertices`."""
        return self.simplified.faces


def detect(
    mesh: Mesh,
    kinds="sphere",
    *,
    max_error: float | None = None,
    objective: str = "bytes",
    rest: str = "keep",
    **parameters,
) -> EngineResult:
    """Find primitives: the detection engine over every kind asked for, within an error budget.

    Parameters
    ----------
    mesh : Mesh
    kinds : str or sequence of str
        ``"sphere"`` (the paper's), a comma list or sequence of kinds, or ``"all"``
        (:func:`houghcore.parameters.all_kinds`).
    max_error : float, optional
        The error budget as a fraction of the bounding-box diagonal (default
        :data:`houghcore.parameters.DEFAULT_MAX_ERROR`).
    objective : {"bytes", "coverage"}
        ``"bytes"``: every primitive makes the file smaller; ``"coverage"``: every primitive
        within the budget, the most faces first.
    rest : {"keep", "decimate"}
        ``"keep"`` (the paper's): a primitive's saving is counted against its triangles;
        ``"decimate"`` (the hybrid, for ``simplify``): against decimating them.
    **parameters
        Any other field of :class:`houghcore.parameters.Parameters` (``cell_size``,
        ``resolution``, ``spheres``, ``cylinders``, ``planes``...).

    Returns
    -------
    EngineResult
        ``result.primitives`` lists what was found, in the order taken; ``result.steps``
        their candidates (votes, faces, bytes saved, error).

    Examples
    --------
    >>> import houghcore as hc
    >>> from houghcore import synthetic
    >>> ball = synthetic.icosphere(radius=2.0, subdivisions=3)
    >>> result = hc.detect(hc.from_arrays(ball.vertices, ball.faces))
    >>> [(p.kind, round(p.radius, 2)) for p in result.primitives]
    [('sphere', 2.0)]
    """
    from houghcore.parameters import check_kinds

    params = Parameters(kinds=check_kinds(kinds), max_error=max_error, objective=objective, rest=rest, **parameters)
    return run(mesh, params)


def simplify(mesh: Mesh, result: EngineResult | tuple | list, *, rest: str | None = None) -> Model:
    """The mesh with the found primitives' faces removed and the primitives kept.

    Parameters
    ----------
    mesh : Mesh
    result : EngineResult or sequence of primitives
        What :func:`detect` returned, or primitives chosen by hand.
    rest : {"keep", "decimate"}, optional
        The faces no primitive takes: kept as they are (``"keep"``, the paper's), or decimated
        within the budget with the primitives' loops locked (``"decimate"``, the hybrid;
        :func:`houghcore.model.hybrid.decimate_rest`). Default: the ``rest`` the detection ran
        with (``detect(..., rest="decimate")`` prices each primitive against decimating its
        faces), else ``"keep"``. The hybrid is plain decimation where that is no larger and
        no less accurate; ``model.simplified.choice`` gives the figures.

    Returns
    -------
    Model

    Examples
    --------
    >>> import houghcore as hc
    >>> from houghcore import synthetic
    >>> scene = synthetic.combine(synthetic.icosphere(radius=1.0, subdivisions=3), synthetic.box(center=(3, 0, 0)))
    >>> mesh = hc.from_arrays(scene.vertices, scene.faces)
    >>> model = hc.simplify(mesh, hc.detect(mesh, spheres=1))
    >>> len(model.faces) == len(scene.faces_of(1)), [p.kind for p in model.primitives]
    (True, ['sphere'])
    >>> hybrid = hc.simplify(mesh, hc.detect(mesh, rest="decimate"))
    >>> hybrid.simplified.rest, len(hybrid.faces) < len(scene.faces_of(1))
    ('decimate', True)
    """
    from dataclasses import replace

    from houghcore.pipeline import simplify as substitute

    if isinstance(result, EngineResult):
        prims, params, budget = result.primitives, result.state.context.params, result.budget
    else:
        prims, params, budget = tuple(result), Parameters(), None  # by hand: no budget recorded
    if rest is not None:
        params = replace(params, rest=rest)
    rule = result.rule if isinstance(result, EngineResult) else "hausdorff"
    return Model(mesh, substitute(mesh, prims, rest=params.rest, budget=budget, rule=rule), params)


def write_simplified(model: Model, path, *, preview=None) -> dict:
    """Write the simplified OBJ (kept faces, one line per primitive and its boundary loops) and
    its JSON provenance sidecar, atomically; never over the input.

    Parameters
    ----------
    model : Model
    path : str or os.PathLike
        The OBJ to write; the sidecar goes beside it (``OUT.primitives.json``).
    preview : str or os.PathLike, optional
        Also write the rebuilt model (the primitives tessellated in their loops) there.

    Returns
    -------
    dict
        The paths written and their sizes in bytes.

    Examples
    --------
    >>> import tempfile, pathlib, houghcore as hc
    >>> from houghcore import synthetic
    >>> ball = synthetic.icosphere(radius=2.0, subdivisions=3)
    >>> mesh = hc.from_arrays(ball.vertices, ball.faces)
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "ball.simplified.obj"
    >>> written = hc.write_simplified(hc.simplify(mesh, hc.detect(mesh)), out)
    >>> out.read_text().count("#sphere")
    1
    """
    from houghcore.io.export import write_simplified as write

    return write(
        str(path),
        model.mesh,
        model.simplified,
        parameters=model.parameters.as_dict(),
        preview=None if preview is None else str(preview),
    )


def rebuild(path, *, segments: int | None = None) -> Mesh:
    """The whole triangle mesh a simplified OBJ stands for, from that file alone.

    Parameters
    ----------
    path : str or os.PathLike
        A file :func:`write_simplified` wrote.
    segments : int, optional
        Tessellation density of the primitives (segments per full turn); default as fine as
        the file's budget needs (:func:`houghcore.model.decode.budget_segments`).

    Returns
    -------
    Mesh

    Examples
    --------
    >>> import tempfile, pathlib, houghcore as hc
    >>> corners = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    >>> tetra = hc.from_arrays(corners, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "tetra.simplified.obj"
    >>> _ = hc.write_simplified(hc.simplify(tetra, []), path)     # nothing replaced: the mesh comes back
    >>> hc.rebuild(path).n_faces
    4
    """
    from houghcore.io.load import from_arrays as arrays
    from houghcore.model.decode import read_simplified
    from houghcore.model.decode import rebuild as tessellate

    v, f = tessellate(read_simplified(path), segments=segments)
    return arrays(v, f, path=str(Path(path)))


def table(model: Model, *, name: str | None = None):
    """The paper's Table I row: #V, #E, #F and bytes before and after, like with like.

    Parameters
    ----------
    model : Model
    name : str, optional
        Row label (default: the mesh file's stem).

    Returns
    -------
    houghcore.assess.metrics.TableRow

    Examples
    --------
    >>> import houghcore as hc
    >>> from houghcore import synthetic
    >>> dome = synthetic.uv_sphere(radius=0.5)
    >>> row = hc.table(hc.simplify(mesh := hc.from_arrays(dome.vertices, dome.faces), hc.detect(mesh)))
    >>> row.before.faces, row.after.faces
    (4224, 0)
    """
    from houghcore.pipeline import table_row

    return table_row(model.mesh, model.simplified, name=name)
