"""The JSON provenance sidecar beside a simplified OBJ: the source, the parameters, every primitive."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from houghcore.io.atomic import atomic_write_text


def sidecar_path(obj_path) -> Path:
    """``OUT.obj`` -> ``OUT.primitives.json`` (the sidecar beside the simplified OBJ)."""
    p = Path(obj_path)
    return p.with_name((p.stem if p.suffix else p.name) + ".primitives.json")


def _jsonable(x):
    """Plain JSON values: numpy scalars and arrays unwrapped, paths as strings, NaN/inf -> None."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in (x.tolist() if isinstance(x, np.ndarray) else x)]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if x is None or isinstance(x, (bool, int, str)):
        return x
    if isinstance(x, os.PathLike):
        return os.fspath(x)
    raise TypeError(f"cannot write a {type(x).__name__} to the sidecar JSON: {x!r}")


def sidecar_text(*, source, parameters: dict, primitives, hybrid: dict | None = None) -> str:
    """The sidecar JSON text: source, parameters (indented), the hybrid's choice when given
    (:meth:`houghcore.model.hybrid.Choice.as_dict`), one primitive per line."""
    params = json.dumps(_jsonable(dict(parameters)), indent=2, allow_nan=False).replace("\n", "\n  ")
    prims = ",\n".join("    " + json.dumps(_jsonable(p.as_dict()), allow_nan=False) for p in primitives)
    choice = "" if hybrid is None else f'  "hybrid": {json.dumps(_jsonable(hybrid), allow_nan=False)},\n'
    return (
        f'{{\n  "source": {json.dumps(_jsonable(source))},\n  "parameters": {params},\n{choice}'
        f'  "primitives": [' + (f"\n{prims}\n  " if prims else "") + "]\n}\n"
    )


def write_sidecar(path, *, source, parameters: dict, primitives, hybrid: dict | None = None) -> None:
    """Write the provenance JSON ``{"source", "parameters", "hybrid", "primitives"}`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Usually ``sidecar_path(out_obj)``.
    source : str or os.PathLike
        The input mesh.
    parameters : dict
        The detection parameters; numpy values become plain numbers.
    primitives : sequence of Sphere
        Written with ``as_dict()`` (centre, radius, replaced input faces, provenance).
    hybrid : dict, optional
        ``--rest decimate``: the hybrid measured against plain decimation, and what the file
        holds (:meth:`houghcore.model.hybrid.Choice.as_dict`); no ``"hybrid"`` key without.

    Notes
    -----
    Non-finite floats (JSON has none) are written as ``null``.
    """
    atomic_write_text(path, sidecar_text(source=source, parameters=parameters, primitives=primitives, hybrid=hybrid))
