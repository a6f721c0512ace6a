"""pyvista without matplotlib.pyplot until something uses it.

``pyvista.plotting.colors`` imports ``matplotlib.pyplot`` at module level (pyvista 0.49) and reads
it in one function only (the default colour cycle); pyplot is 0.2 s of imports (its figure
manager, the text and image machinery) that the first frame of the mesh never uses.
:func:`defer_pyplot` puts a module in its place whose code runs at the first use of a name it
defines (the criterion plot's ``matplotlib.use`` switching the backend, a chart): the same module
then as an eager import would have made. Not :class:`importlib.util.LazyLoader`: that loads on any
attribute, and PySide's signature support reads every module's ``__file__`` when it first explains
a call, which ran pyplot while the window was built.

``pyvista.plotting.charts`` also reads ``FigureCanvasAgg`` from ``matplotlib.backends.backend_agg``
at module level (a ``from`` import, which reads the name at once), for its matplotlib chart only:
that module brings matplotlib's backend base, text, patches and paths, 0.15-0.2 s of CPU before
the first frame. :func:`defer_agg` defers it too, and hands pyvista's charts a stand-in class
whose instances are the real canvas; any other reader (the criterion plot's Qt canvas) runs
the module and gets the real class.
"""

from __future__ import annotations

import importlib.util
import sys
import types

NAME = "matplotlib.pyplot"
AGG = "matplotlib.backends.backend_agg"
#: what the import system (is it a package?) and PySide's import hook (``inspect.unwrap`` of
#: each module imported) ask of a module: answered without running it
PROBES = frozenset({"__path__", "__wrapped__"})
CHARTS = "pyvista.plotting.charts"  # the reader of FigureCanvasAgg given the stand-in


class _Deferred(types.ModuleType):
    """A module whose code has not run: the import system's attributes (``__file__``,
    ``__spec__``, ...) are set; the first other name read runs the code, in this module."""

    def __getattr__(self, name: str):
        if name in PROBES:  # asked of any module, never defined by one that is not a package
            raise AttributeError(name)
        spec = self.__spec__
        assert spec is not None and spec.loader is not None  # as defer_pyplot made it
        self.__class__ = types.ModuleType  # type: ignore[assignment]  # from now on an ordinary module
        try:
            spec.loader.exec_module(self)
        except BaseException:
            del sys.modules[self.__name__]  # as a failed import leaves it: not imported
            raise
        return getattr(self, name)


class FigureCanvasAgg:
    """pyvista's charts' ``FigureCanvasAgg`` until backend_agg runs: making one makes the real one."""

    def __new__(cls, *args, **kwargs):
        from matplotlib.backends import backend_agg

        return backend_agg.FigureCanvasAgg(*args, **kwargs)


class _DeferredAgg(_Deferred):
    """backend_agg not run yet: pyvista's charts read the stand-in, any other name runs it."""

    def __getattr__(self, name: str):
        if name == "FigureCanvasAgg" and sys._getframe(1).f_globals.get("__name__") == CHARTS:
            return FigureCanvasAgg
        return super().__getattr__(name)


def _defer(name: str, kind: type) -> None:
    if name in sys.modules:
        return
    spec = importlib.util.find_spec(name)  # imports its parents (pyvista needs matplotlib's colors)
    if spec is None or spec.loader is None:
        return
    module = importlib.util.module_from_spec(spec)
    module.__class__ = kind
    sys.modules[name] = module
    parent, _, child = name.rpartition(".")
    setattr(sys.modules[parent], child, module)  # as an import binds it


def defer_pyplot() -> None:
    """Make ``import matplotlib.pyplot`` cheap until pyplot is used (a no-op once imported)."""
    _defer(NAME, _Deferred)


def defer_agg() -> None:
    """Make pyvista's import of matplotlib's Agg backend cheap until a canvas is made."""
    _defer(AGG, _DeferredAgg)
