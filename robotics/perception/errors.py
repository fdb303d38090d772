"""Exceptions raised by the perception package.

Each error subclasses the matching builtin so plain Python code can catch it
(``ValueError``, ``FileNotFoundError``, ``KeyError``), and every message names the
value received and what is allowed.
"""

from __future__ import annotations

__all__ = [
    "ModelFileError",
    "ModelNotFoundError",
    "PerceptionConfigError",
    "UnknownPerceptionError",
]


class PerceptionConfigError(ValueError):
    """A perception or image setting is outside its allowed range."""


class UnknownPerceptionError(KeyError, ValueError):
    """A perception name that is not registered (a lookup miss and a bad argument value)."""

    def __str__(self) -> str:  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class ModelFileError(ValueError):
    """A model file exists but cannot be used (wrong format, version or tensor shapes)."""


class ModelNotFoundError(FileNotFoundError):
    """A model file is missing; the message says how to build it."""
