"""The argument types of the viewer's command line (:mod:`app.__main__`): each parses one
option's text or raises :class:`argparse.ArgumentTypeError` with the one line the user sees."""

from __future__ import annotations

import argparse


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (0 < v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def int_in(lo: int, hi: int | None = None):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"expected {lo}..{hi if hi is not None else ''}, got {v}")
        return v

    return parse


def width(text: str) -> float:
    from app.views.scene.physical import parse_width

    try:
        return parse_width(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size must be 16..8192 pixels each way, got {text!r}")
    return w, h


def layer_names() -> dict[str, str]:
    """Every name a layer may be given on the command line -> the layer: the state's name
    (``peak_cell``) and the one the window's Layers panel and legend show ("peak cube"),
    in any case, with spaces, hyphens or underscores alike."""
    from app.model.state import LAYERS
    from app.views.scene.colors import LABELS

    names = {}
    for layer in LAYERS:
        for name in (layer, LABELS.get(layer, layer)):
            names[key(name)] = layer
    names[key("distance")] = "error"
    return names


def key(name: str) -> str:
    return "".join(c for c in name.lower() if c.isalnum())


def shown_names() -> str:
    from app.model.state import LAYERS
    from app.views.scene.colors import LABELS

    return ", ".join(LABELS.get(n, n).replace(" ", "-") for n in LAYERS)


def layer(name: str) -> str | None:
    return layer_names().get(key(name))


def opacity(text: str) -> tuple[str, float]:
    raw, sep, value = text.partition("=")
    name = layer(raw)
    if not sep or name is None:
        raise argparse.ArgumentTypeError(f"expected LAYER=VALUE with LAYER one of {shown_names()}, got {text!r}")
    try:
        v = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an opacity 0..1, got {value!r}") from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected an opacity 0..1, got {value!r}")
    return name, v


def layers(text: str) -> tuple[str, ...]:
    given = [n.strip() for n in text.split(",") if n.strip()]
    names = [layer(n) for n in given]
    bad = [n for n, name in zip(given, names) if name is None]
    if bad:
        raise argparse.ArgumentTypeError(f"unknown layer(s) {', '.join(bad)}; layers are {shown_names()}")
    return tuple(dict.fromkeys(name for name in names if name is not None))


def fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number 0..1, got {text!r}") from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction of the largest vote, 0..1, got {text!r}")
    return v


__all__ = [
    "fraction",
    "int_in",
    "key",
    "layer",
    "layer_names",
    "layers",
    "opacity",
    "positive_float",
    "shown_names",
    "size",
    "width",
]
