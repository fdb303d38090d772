"""The ``output`` formats of ``get`` (PyNEST's ``""``, ``"json"``, ``"pandas"``; spikesim's
``"numpy"`` for connections) and the JSON encoding of results."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from spikesim.errors import BadParameter

__all__ = ["check_output", "pandas_frame", "serialize", "to_json"]

FORMATS = ("", "json", "pandas")


def check_output(output: str, allowed: tuple[str, ...] = FORMATS) -> None:
    """Refuse an ``output`` format that ``get`` does not know, naming the allowed ones."""
    if output not in allowed:
        names = ", ".join(repr(f) for f in allowed)
        raise BadParameter(f"get: output must be one of {names}, got {output!r}.")
    if output == "pandas":
        import importlib.util

        if importlib.util.find_spec("pandas") is None:
            raise ImportError("get(output='pandas') needs pandas, which is not installed: "
                              "pip install pandas")


def serialize(data: Any) -> Any:
    """``data`` with numpy values, arrays and collections as plain Python (for JSON)."""
    if isinstance(data, np.ndarray):
        return serialize(data.tolist())
    if isinstance(data, np.bool_):
        return bool(data)
    if isinstance(data, np.integer):
        return int(data)
    if isinstance(data, np.floating):
        return float(data)
    if isinstance(data, list | tuple):
        return [serialize(d) for d in data]
    if isinstance(data, dict):
        return {serialize(k): serialize(v) for k, v in data.items()}
    if hasattr(data, "tolist"):  # a NodeCollection
        return serialize(data.tolist())
    return data


def to_json(data: Any, **kwargs: Any) -> str:
    """``data`` as a JSON string (``kwargs`` go to :func:`json.dumps`), as PyNEST's."""
    return json.dumps(serialize(data), **kwargs)


def pandas_frame(result: Any, index: Any, key: str | None, n: int) -> Any:
    """The pandas output of ``get``: one column per key, one row per node or connection."""
    import pandas

    if key is not None:
        result = {key: result}
    if n == 1:
        index = [index]
        result = {k: [v] for k, v in result.items()}
    return pandas.DataFrame(result, index=index)
