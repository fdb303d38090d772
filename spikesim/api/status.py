"""``GetStatus`` and ``SetStatus``: NEST 3 keeps them (deprecated) for older scripts.

They are thin layers over ``get`` and ``set`` of a :class:`~spikesim.api.nodes.NodeCollection`
or :class:`~spikesim.api.connections.SynapseCollection`, with NEST 3.10's result shapes:
always a tuple with one entry per node or connection.
"""

from __future__ import annotations

import warnings
from typing import Any

from spikesim.api.output import check_output, to_json

__all__ = ["GetStatus", "SetStatus"]

_warned: set[str] = set()


def _deprecated(name: str, instead: str) -> None:
    if name not in _warned:
        _warned.add(name)
        warnings.warn(
            f"{name}() is deprecated and will be removed in a future version of NEST; "
            f"use {instead} instead.",
            UserWarning,  # the class NEST 3.10 warns with
            stacklevel=3,
        )


def GetStatus(nodes_or_conns: Any, keys: str | list[str] | None = None, output: str = "") -> Any:
    """Status of every node or connection as a tuple (NEST 3.10's ``GetStatus``).

    No key: a tuple of dicts; one key: a tuple of values; a list of keys: a tuple of tuples.
    """
    _deprecated("GetStatus", "nodes.get(...)")
    check_output(output, ("", "json"))
    result = _get_status(nodes_or_conns, keys)
    return to_json(result) if output == "json" else result


def _get_status(nodes_or_conns: Any, keys: str | list[str] | None) -> Any:
    n = len(nodes_or_conns)
    if n == 0:
        return ()
    if keys:
        result = nodes_or_conns.get(keys)
        if isinstance(keys, str):
            return (result,) if n == 1 else result
        values = list(result.values())
        return (tuple(values),) if n == 1 else tuple(zip(*values, strict=True))
    result = nodes_or_conns.get()
    if n == 1:
        return (result,)
    return tuple({k: v[j] for k, v in result.items()} for j in range(n))


def SetStatus(nodes_or_conns: Any, params: Any, val: Any = None) -> None:
    """Set parameters (NEST 3.10's ``SetStatus``): a dict, a list of dicts, or a key and
    ``val``."""
    _deprecated("SetStatus", "nodes.set(...)")
    nodes_or_conns.set(params if val is None else {params: val})
