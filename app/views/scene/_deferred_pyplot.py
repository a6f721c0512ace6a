"""pyvista without matplotlib.pyplot until something uses it.

``pyvista.plotting.colors`` imports ``matplotlib.pyplot`` at module level (pyvista 0.49) and reads
it in one function only (the default colour cycle); pyplot is 0.2 s of imports (its figure
manager, the text and image machinery) that the first frame of the mesh never uses.
:func:`defer_pyplot` puts a module in its place whose code runs at the first use of a name it
defines (the criterion plot's ``matplotlib.use`` switching the backend, a chart): the same module
then as an eager import would have made. Not :class:`importlib.util.LazyLoader`: that loads on any
attribute, and PySide's signature support reads every module's ``__file__`` when it first explains
a call, which ran pyplot while the window was built.
"""

from __future__ import annotations

import importlib.util
import sys
import types

NAME = "matplotlib.pyplot"


class _Deferred(types.ModuleType):
    """A module whose code has not run: the import system's attributes (``__file__``,
    ``__spec__``, ...) are set; the first other name read runs the code, in this module."""

    def __getattr__(self, name: str):
        spec = self.__spec__
        assert spec is not None and spec.loader is not None  # as defer_pyplot made it
        self.__class__ = types.ModuleType  # type: ignore[assignment]  # from now on an ordinary module
        try:
            spec.loader.exec_module(self)
        except BaseException:
            del sys.modules[self.__name__]  # as a failed import leaves it: not imported
            raise
        return getattr(self, name)


def defer_pyplot() -> None:
    """Make ``import matplotlib.pyplot`` cheap until pyplot is used (a no-op once imported)."""
    if NAME in sys.modules:
        return
    spec = importlib.util.find_spec(NAME)  # imports matplotlib itself (pyvista needs its colors)
    if spec is None or spec.loader is None:
        return
    module = importlib.util.module_from_spec(spec)
    module.__class__ = _Deferred
    sys.modules[NAME] = module
    sys.modules["matplotlib"].pyplot = module  # type: ignore[attr-defined]  # as an import binds it
