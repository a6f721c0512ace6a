"""houghcore: the headless core of hough-simplify.

Simplify triangle meshes by replacing regions with elementary primitives (spheres, planes,
cylinders, cones, tori) found by Hough transforms of face-normal lines ("3D Model
Simplification through Elementary Geometric Structures using Hough Transform"). No GUI import
anywhere in this package.

The public API (:mod:`houghcore.api`) is loaded lazily, on first use of one of its names, so
``import houghcore`` and ``houghcore --help`` load neither numba nor scipy.

Examples
--------
>>> import houghcore as hc
>>> from houghcore.synthetic import box
>>> cube = box(extents=(2, 2, 2), subdivisions=3)
>>> [p.kind for p in hc.detect(hc.from_arrays(cube.vertices, cube.faces), kinds="plane").primitives]
['plane', 'plane', 'plane', 'plane', 'plane', 'plane']
"""

__version__ = "0.1.0"

#: the names of :mod:`houghcore.api`, importable from here
_API = ("Model", "load_mesh", "from_arrays", "detect", "simplify", "write_simplified", "rebuild", "table")

__all__ = list(_API)


def __getattr__(name: str):
    if name in _API:
        from houghcore import api

        return getattr(api, name)
    raise AttributeError(f"module 'houghcore' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
