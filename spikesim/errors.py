"""NEST-named exceptions.

Every class is reachable as ``spikesim.NESTErrors.<Name>`` (as in PyNEST) and also
subclasses the Python builtin that matches its meaning, so plain Python code can catch
``ValueError`` or ``KeyError`` without knowing spikesim.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class NESTError(Exception):
    """Base class of every spikesim error (PyNEST: ``nest.NESTError``)."""

    def __str__(self) -> str:  # KeyError quotes its message; keep messages readable
        return str(self.args[0]) if self.args else ""


class KernelException(NESTError, RuntimeError):
    """The kernel cannot do what was asked in its current state."""


class KernelStateError(KernelException):
    """A call is not allowed in the current phase (e.g. Connect inside a RunManager)."""


class InexistentConnection(KernelException):
    """A connection to delete does not exist (``Disconnect``)."""


class UnknownNode(KernelException, IndexError):
    """No node with that id exists."""


class BadProperty(NESTError, ValueError):
    """A parameter value is outside what the model allows."""


class BadParameter(NESTError, ValueError):
    """An argument of an API call is invalid."""


class BadDelay(BadProperty):
    """A synaptic delay is below the resolution or outside min_delay/max_delay."""


class UnknownModelName(NESTError, KeyError):
    """No node or synapse model of that name exists."""


class UnknownParameter(NESTError, KeyError, ValueError):
    """A key names no parameter or property (a KeyError when reading; PyNEST raises a
    ValueError for an unknown kernel property)."""


class UnaccessedDictionaryEntry(UnknownParameter):
    """A key given to set, Create, SetDefaults or Connect that nothing consumed (NEST's
    error for an unknown parameter there)."""


class DimensionMismatch(BadProperty, IndexError):
    """A list of per-node or per-connection values has the wrong length (PyNEST raises an
    IndexError)."""


class IllegalConnection(NESTError, ValueError):
    """The connection is not allowed between these models."""


class UnknownReceptorType(IllegalConnection):
    """The target has no receptor with that number."""


class NotImplemented(NESTError, NotImplementedError):
    """The feature exists in NEST's interface but not for this case."""


class NumericalInstability(NESTError, FloatingPointError):
    """A state variable became non-finite during a run."""


class TypeMismatch(NESTError, TypeError):
    """A value has the wrong type for the parameter."""


class DependencyNotInstalled(NESTError, ImportError):
    """An optional dependency is needed for this call."""


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """Return a ``" Did you mean 'x'?"`` hint for a misspelt name, or an empty string."""
    close = difflib.get_close_matches(name, list(choices), n=2, cutoff=0.6)
    if not close:
        return ""
    if len(close) == 1:
        return f" Did you mean '{close[0]}'?"
    return f" Did you mean '{close[0]}' or '{close[1]}'?"


class _NESTErrorsNamespace:
    """Attribute access to every error class, as ``nest.NESTErrors``."""

    NESTError = NESTError
    KernelException = KernelException
    KernelStateError = KernelStateError
    InexistentConnection = InexistentConnection
    UnknownNode = UnknownNode
    BadProperty = BadProperty
    BadParameter = BadParameter
    BadDelay = BadDelay
    UnknownModelName = UnknownModelName
    UnknownParameter = UnknownParameter
    UnaccessedDictionaryEntry = UnaccessedDictionaryEntry
    DimensionMismatch = DimensionMismatch
    IllegalConnection = IllegalConnection
    UnknownReceptorType = UnknownReceptorType
    NotImplemented = NotImplemented
    NumericalInstability = NumericalInstability
    TypeMismatch = TypeMismatch
    DependencyNotInstalled = DependencyNotInstalled


NESTErrors = _NESTErrorsNamespace()
