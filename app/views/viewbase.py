"""What every panel shares: state connections that end with the widget.

A panel does two things only. Its *user handlers* assign to the state. Its *state
handlers* redraw its widgets inside ``superqt.utils.signals_blocked`` so that redrawing
never echoes back into the state. :class:`StateView` keeps the psygnal connections of a
panel and drops them when the Qt widget is destroyed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from qtpy.QtCore import SignalInstance

    from app.model.state import AppState


class _Panel(Protocol):
    """What :class:`StateView` needs of the widget it is mixed into."""

    state: AppState

    @property
    def destroyed(self) -> SignalInstance: ...

    def _unbind_all(self) -> None: ...


class StateView:
    """Mixin for QWidget panels bound to an :class:`app.model.state.AppState`."""

    def bind(self: _Panel, field: str, slot, *, now: bool = True) -> None:
        """Call ``slot(value)`` whenever ``state.<field>`` changes (and once now)."""
        sig = getattr(self.state.events, field)
        sig.connect(slot)
        conns = self.__dict__.setdefault("_state_connections", [])
        if not conns:
            self.destroyed.connect(lambda *_: self._unbind_all())
        conns.append((sig, slot))
        if now:
            slot(getattr(self.state, field))

    def _unbind_all(self) -> None:
        for sig, slot in self.__dict__.get("_state_connections", []):
            try:
                sig.disconnect(slot)
            except (ValueError, RuntimeError):
                pass
        self.__dict__["_state_connections"] = []
