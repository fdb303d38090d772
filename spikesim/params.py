"""Parameter declarations with units, defaults and bounds, and the uniform error messages."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from spikesim.errors import BadProperty, TypeMismatch

_LONG_MIN, _LONG_MAX = -(2**63), 2**63 - 1


@dataclass(frozen=True)
class Param:
    """One model parameter or state variable.

    Parameters
    ----------
    default
        Default value in the unit below.
    unit
        Unit string (``"ms"``, ``"mV"``, ``"pF"``, ``"pA"``, ``"Hz"``, ``""``).
    doc
        One-line description.
    gt, ge
        Strict and non-strict lower bounds, checked on every set.
    kind
        ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"floats"`` (array of float),
        ``"ints"`` (array of int) or ``"strs"`` (list of str).
    readonly
        True for values that can be read but not set.
    """

    default: Any
    unit: str = ""
    doc: str = ""
    gt: float | None = None
    ge: float | None = None
    kind: str = "float"
    readonly: bool = False

    def convert(self, model: str, name: str, value: Any) -> Any:
        """Return ``value`` converted to this parameter's type, or raise with a clear message."""
        unit = f" {self.unit}" if self.unit else ""
        if isinstance(value, int) and not isinstance(value, bool) and not (
                _LONG_MIN <= value <= _LONG_MAX):
            # PyNEST passes Python integers to the kernel as C long
            raise OverflowError(f"{model}: {name} = {value} does not fit a 64-bit integer.")
        if self.kind == "float":
            if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, (int, float, np.integer, np.floating)
            ):
                raise TypeMismatch(
                    f"{model}: {name} must be a number ({self.unit or 'dimensionless'}), "
                    f"got {value!r}."
                )
            value = float(value)
            if math.isnan(value):
                raise BadProperty(f"{model}: {name} must be a number{unit}, got nan.")
        elif self.kind == "int":
            if isinstance(value, (float, np.floating)) and float(value).is_integer():
                value = int(value)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise TypeMismatch(f"{model}: {name} must be an integer, got {value!r}.")
            value = int(value)
        elif self.kind == "bool":
            if not isinstance(value, (bool, np.bool_, int, np.integer)) or value not in (0, 1):
                raise TypeMismatch(f"{model}: {name} must be True or False, got {value!r}.")
            value = bool(value)
        elif self.kind == "str":
            if not isinstance(value, str):
                raise TypeMismatch(f"{model}: {name} must be a string, got {value!r}.")
        elif self.kind in ("floats", "ints"):
            arr = np.asarray(value, dtype=np.float64).ravel() if np.ndim(value) else None
            if arr is None:
                raise TypeMismatch(f"{model}: {name} must be a list of numbers, got {value!r}.")
            if np.isnan(arr).any():
                raise BadProperty(f"{model}: {name} must not contain nan, got {value!r}.")
            if self.kind == "ints":
                if not np.all(arr == np.round(arr)):
                    raise TypeMismatch(
                        f"{model}: {name} must be a list of integers, got {value!r}."
                    )
                arr = arr.astype(np.int64)
            value = arr
        elif self.kind == "strs":
            if isinstance(value, str) or not all(isinstance(v, str) for v in value):
                raise TypeMismatch(f"{model}: {name} must be a list of strings, got {value!r}.")
            value = list(value)
        if self.gt is not None and not value > self.gt:
            raise BadProperty(f"{model}: {name} must be > {self.gt:g}{unit}, got {value}.")
        if self.ge is not None and not value >= self.ge:
            raise BadProperty(f"{model}: {name} must be >= {self.ge:g}{unit}, got {value}.")
        return value


def param(default: Any, unit: str = "", doc: str = "", **kwargs: Any) -> Param:
    """Shorthand constructor used in the model files."""
    return Param(default, unit, doc, **kwargs)
