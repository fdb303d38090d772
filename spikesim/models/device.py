"""Common parameters of devices: the activity window ``origin``/``start``/``stop`` (ms)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from spikesim.errors import BadProperty
from spikesim.params import Param, param

WINDOW_PARAMS: dict[str, Param] = {
    "origin": param(0.0, "ms", "Origin of the device's time axis"),
    "start": param(0.0, "ms", "Activation time, relative to origin"),
    "stop": param(math.inf, "ms", "Deactivation time, relative to origin"),
}


def check_window(kind: Any, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
    """Raise unless ``start <= stop`` and both lie on the time grid (checked in prepare)."""
    start = np.broadcast_to(kind.current(idx, "start", new), idx.shape)
    stop = np.broadcast_to(kind.current(idx, "stop", new), idx.shape)
    bad = ~(start <= stop)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise BadProperty(
            f"{model}: stop ({stop[i]} ms) must be greater than or equal to start ({start[i]} ms)."
        )


def window_steps(kind: Any, grid: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(t_min, t_max)`` step arrays of every device of ``kind``."""
    c = kind.cols
    pairs = [
        grid.window_steps(float(o), float(s), float(e))
        for o, s, e in zip(c["origin"], c["start"], c["stop"], strict=True)
    ]
    arr = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    return arr[:, 0].copy(), arr[:, 1].copy()
