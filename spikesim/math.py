"""Functions of random parameters (PyNEST ``nest.math``): each returns a new
:class:`~spikesim.random.Parameter`, evaluated per node or connection like its argument."""

from __future__ import annotations

from typing import Any

import numpy as np

from spikesim.api.random import Parameter
from spikesim.errors import BadParameter

__all__ = ["cos", "exp", "max", "min", "redraw", "sin"]

_MAX_REDRAWS = 1000  # per value, as NEST's RedrawParameter


def _apply(x: Any, fn: Any, name: str) -> Parameter:
    if not isinstance(x, Parameter):
        raise BadParameter(f"math.{name} takes a Parameter, got {x!r}.")
    return Parameter(lambda rng, n: fn(x.evaluate(rng, n)), f"{name}({x.text})")


def exp(x: Parameter) -> Parameter:
    """e to the power of ``x``."""
    return _apply(x, np.exp, "exp")


def sin(x: Parameter) -> Parameter:
    """Sine of ``x`` (radians)."""
    return _apply(x, np.sin, "sin")


def cos(x: Parameter) -> Parameter:
    """Cosine of ``x`` (radians)."""
    return _apply(x, np.cos, "cos")


def min(x: Parameter, value: float) -> Parameter:
    """The smaller of ``x`` and ``value``."""
    return _apply(x, lambda v: np.minimum(v, value), "min")


def max(x: Parameter, value: float) -> Parameter:
    """The larger of ``x`` and ``value``."""
    return _apply(x, lambda v: np.maximum(v, value), "max")


def redraw(x: Parameter, min: float, max: float) -> Parameter:
    """``x`` drawn again until it lies in [min, max] (at most 1 000 tries per value)."""
    if not isinstance(x, Parameter):
        raise BadParameter(f"math.redraw takes a Parameter, got {x!r}.")
    if not min <= max:
        raise BadParameter(f"math.redraw: min ({min}) must not be larger than max ({max}).")

    def draw(rng: np.random.Generator, n: int) -> np.ndarray:
        values = x.evaluate(rng, n)
        for _ in range(_MAX_REDRAWS):
            bad = (values < min) | (values > max)
            if not bad.any():
                return values
            values[bad] = x.evaluate(rng, int(bad.sum()))
        raise BadParameter(f"math.redraw: {x.text} gave no value in [{min}, {max}] in "
                           f"{_MAX_REDRAWS} draws.")

    return Parameter(draw, f"redraw({x.text}, {min}, {max})")
