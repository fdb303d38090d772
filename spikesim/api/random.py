"""Random parameters (``spikesim.random.uniform`` ...), as PyNEST's ``nest.random``.

A parameter is evaluated once per node (in ``Create``/``set``) or per connection (in
``Connect``) from the kernel's construction stream, so ``rng_seed`` fixes every draw.
As in PyNEST, parameters support ``+ - * /`` with numbers and with each other, ``**`` with a
number exponent, the comparisons ``== != < <= > >=`` (a parameter of 1.0 where true, else
0.0), ``.clip``, ``GetValue()`` (one draw), :func:`CreateParameter` and the functions of
:mod:`spikesim.math`. A parameter has no truth value (``if p:`` raises): compare its values.
"""

from __future__ import annotations

import inspect
import operator
from collections.abc import Callable
from typing import Any

import numpy as np

from spikesim.errors import BadParameter, UnaccessedDictionaryEntry, UnknownParameter, did_you_mean
from spikesim.errors import NotImplemented as NESTNotImplemented


class Parameter:
    """A value drawn when it is used, once per node or connection."""

    def __init__(self, draw: Callable[[np.random.Generator, int], np.ndarray], text: str,
                 is_constant: bool = False) -> None:
        self._draw = draw
        self.text = text
        #: the same value everywhere, drawing nothing (``constant`` and arithmetic on them)
        self.is_constant = is_constant

    def evaluate(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Return ``n`` float64 values."""
        return np.asarray(self._draw(rng, n), dtype=np.float64)

    def __repr__(self) -> str:
        return f"Parameter({self.text})"

    def _combine(self, other: Any, op: Callable[[Any, Any], Any], sym: str,
                 reverse: bool = False) -> Parameter:
        if isinstance(other, Parameter):
            def draw(rng: np.random.Generator, n: int) -> np.ndarray:
                a, b = self.evaluate(rng, n), other.evaluate(rng, n)
                return op(b, a) if reverse else op(a, b)
            a_text, b_text = (other.text, self.text) if reverse else (self.text, other.text)
            text = f"({a_text} {sym} {b_text})"
            both_constant = self.is_constant and other.is_constant
        elif isinstance(other, (int, float, np.integer, np.floating)):
            def draw(rng: np.random.Generator, n: int) -> np.ndarray:
                a = self.evaluate(rng, n)
                return op(other, a) if reverse else op(a, other)
            text = f"({other} {sym} {self.text})" if reverse else f"({self.text} {sym} {other})"
            both_constant = self.is_constant
        else:
            return NotImplemented
        return Parameter(draw, text, both_constant)

    def __add__(self, o: Any) -> Parameter:
        return self._combine(o, operator.add, "+")

    def __radd__(self, o: Any) -> Parameter:
        return self._combine(o, operator.add, "+", True)

    def __sub__(self, o: Any) -> Parameter:
        return self._combine(o, operator.sub, "-")

    def __rsub__(self, o: Any) -> Parameter:
        return self._combine(o, operator.sub, "-", True)

    def __mul__(self, o: Any) -> Parameter:
        return self._combine(o, operator.mul, "*")

    def __rmul__(self, o: Any) -> Parameter:
        return self._combine(o, operator.mul, "*", True)

    def __truediv__(self, o: Any) -> Parameter:
        return self._combine(o, operator.truediv, "/")

    def __rtruediv__(self, o: Any) -> Parameter:
        return self._combine(o, operator.truediv, "/", True)

    def __neg__(self) -> Parameter:
        return self * -1.0

    def __pos__(self) -> Parameter:
        return self

    def __pow__(self, o: Any) -> Parameter:
        if isinstance(o, Parameter):  # as NEST: only a number exponent
            return NotImplemented
        return self._combine(o, operator.pow, "**")

    def __eq__(self, o: Any) -> Parameter:  # type: ignore[override]
        return self._compare(o, operator.eq, "==")

    def __ne__(self, o: Any) -> Parameter:  # type: ignore[override]
        return self._compare(o, operator.ne, "!=")

    def __lt__(self, o: Any) -> Parameter:
        return self._compare(o, operator.lt, "<")

    def __le__(self, o: Any) -> Parameter:
        return self._compare(o, operator.le, "<=")

    def __gt__(self, o: Any) -> Parameter:
        return self._compare(o, operator.gt, ">")

    def __ge__(self, o: Any) -> Parameter:
        return self._compare(o, operator.ge, ">=")

    __hash__ = object.__hash__

    def _compare(self, o: Any, op: Callable[[Any, Any], Any], sym: str) -> Parameter:
        return self._combine(o, lambda a, b: op(a, b).astype(np.float64), sym)

    def __bool__(self) -> bool:
        raise TypeError(f"{self!r} has no truth value: it is drawn when used; compare "
                        "GetValue() or the values it set")

    def GetValue(self) -> float:
        """One value drawn from the kernel's construction stream (PyNEST's ``GetValue``)."""
        from spikesim.api.state import kernel

        return float(self.evaluate(kernel.construction_generator(), 1)[0])

    def clip(self, low: float = -np.inf, high: float = np.inf) -> Parameter:
        """The parameter with its values clipped to [low, high]."""
        return Parameter(lambda rng, n: np.clip(self.evaluate(rng, n), low, high),
                         f"clip({self.text}, {low}, {high})")


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise BadParameter(msg)


def uniform(min: float = 0.0, max: float = 1.0) -> Parameter:
    """Uniform on [min, max)."""
    _check(min < max, f"uniform: min ({min}) must be smaller than max ({max}).")
    return Parameter(lambda rng, n: rng.uniform(min, max, n), f"uniform({min}, {max})")


def uniform_int(max: int) -> Parameter:
    """Uniform integers in [0, max)."""
    _check(max >= 1, f"uniform_int: max must be >= 1, got {max}.")
    return Parameter(lambda rng, n: rng.integers(0, max, n).astype(float), f"uniform_int({max})")


def normal(mean: float = 0.0, std: float = 1.0) -> Parameter:
    """Normal with ``mean`` and standard deviation ``std``."""
    _check(std > 0, f"normal: std must be > 0, got {std}.")
    return Parameter(lambda rng, n: rng.normal(mean, std, n), f"normal({mean}, {std})")


def lognormal(mean: float = 0.0, std: float = 1.0) -> Parameter:
    """Log-normal: exp of a normal with ``mean`` and ``std``."""
    _check(std > 0, f"lognormal: std must be > 0, got {std}.")
    return Parameter(lambda rng, n: rng.lognormal(mean, std, n), f"lognormal({mean}, {std})")


def exponential(beta: float = 1.0) -> Parameter:
    """Exponential with scale ``beta``."""
    _check(beta > 0, f"exponential: beta must be > 0, got {beta}.")
    return Parameter(lambda rng, n: rng.exponential(beta, n), f"exponential({beta})")


def constant(value: float) -> Parameter:
    """The same ``value`` everywhere."""
    _check(isinstance(value, int | float | np.integer | np.floating) and np.isfinite(value),
           f"constant: value must be a finite number, got {value!r}.")
    return Parameter(lambda rng, n: np.full(n, float(value)), f"{value}", is_constant=True)


_SPATIAL = ("distance", "position", "gaussian", "gaussian2D", "gamma", "exp_distribution",
            "gabor", "spatial_distribution")


def CreateParameter(name: str, params: dict[str, Any] | None = None) -> Parameter:
    """PyNEST's ``CreateParameter``: a parameter by name (``constant``, ``uniform``,
    ``uniform_int``, ``normal``, ``lognormal``, ``exponential``) and its keyword dict."""
    makers: dict[str, Callable[..., Parameter]] = {
        "constant": constant, "uniform": uniform, "uniform_int": uniform_int,
        "normal": normal, "lognormal": lognormal, "exponential": exponential,
    }
    if name in _SPATIAL:
        raise NESTNotImplemented(f"CreateParameter: '{name}' is a spatial parameter; spikesim "
                                 "has no spatial networks (nest.spatial).")
    if name not in makers:
        raise UnknownParameter(f"CreateParameter: no parameter type '{name}'."
                               f"{did_you_mean(name, makers)} Types: {', '.join(makers)}.")
    params = dict(params or {})
    allowed = list(inspect.signature(makers[name]).parameters)
    unknown = [k for k in params if k not in allowed]
    if unknown:
        raise UnaccessedDictionaryEntry(
            f"CreateParameter('{name}'): unaccessed key '{unknown[0]}'."
            f"{did_you_mean(unknown[0], allowed)} Keys: {', '.join(allowed)}.")
    return makers[name](**params)


def evaluate(value: Any, rng_factory: Callable[[], np.random.Generator], n: int) -> Any:
    """Replace a :class:`Parameter` by ``n`` drawn values; other values pass unchanged."""
    if isinstance(value, Parameter):
        return value.evaluate(rng_factory(), n)
    return value


__all__ = ["CreateParameter", "Parameter", "constant", "exponential", "lognormal", "normal",
           "uniform", "uniform_int"]
