"""Common parameters of devices: the activity window ``origin``/``start``/``stop`` (ms), and
the ``label`` and ``stimulus_source`` of stimulators."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from spikesim.errors import BadProperty
from spikesim.params import Param, param

#: "never" as NEST stores and reports it: the largest double (``stop = inf`` is stored as it)
NEVER_MS = sys.float_info.max

WINDOW_PARAMS: dict[str, Param] = {
    "origin": param(0.0, "ms", "Origin of the device's time axis"),
    "start": param(0.0, "ms", "Activation time, relative to origin"),
    "stop": param(NEVER_MS, "ms", "Deactivation time, relative to origin (default: never)"),
}


#: what NEST's stimulators add: a label and the input backend (none: stimulators are driven
#: by their parameters only)
STIMULATOR_PARAMS: dict[str, Param] = {
    "label": param("", "", "A name for the device", kind="str"),
    "stimulus_source": param("", "", "Input backend ('' only: none)", kind="str"),
}


def grid_steps(grid: Any, t: float, round_up: bool, model: str) -> int:
    """The step of time ``t`` (ms) on ``grid``; an off-grid time is moved to the end of its
    step if ``round_up`` (NEST's ``allow_offgrid_times``), else refused."""
    tics = grid.ms_to_tics(t)
    if tics % grid.tics_per_step == 0:
        return tics // grid.tics_per_step
    if not round_up:
        raise BadProperty(f"{model}: Time point {t} is not representable in current resolution "
                          f"({grid.resolution} ms); use allow_offgrid_times=True to round it up.")
    return tics // grid.tics_per_step + 1


def check_stimulator(kind: Any, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
    """Window rule, and ``stimulus_source`` only '' (spikesim has no input backends)."""
    check_window(kind, idx, new, model)
    for source in new.get("stimulus_source", ()):
        if source:
            raise BadProperty(f"{model}: unknown input backend {source!r} for "
                              "stimulus_source; spikesim has none (allowed: '').")


def check_window(kind: Any, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
    """Raise unless ``origin``, ``start`` and ``stop`` lie on the time grid (or are
    infinite) and ``start <= stop``, as NEST does when they are set.

    Stored windows always passed this check, so a set of none of them needs none.
    """
    for name in ("origin", "start", "stop"):
        if name in new:
            values = np.atleast_1d(np.asarray(new[name], dtype=np.float64))
            try:
                kind.grid.time_steps_array(values, name)
            except BadProperty:
                off = values[[not kind.grid.is_on_grid(float(v)) for v in values]]
                raise BadProperty(
                    f"{model}: {name} must be a multiple of the simulation resolution "
                    f"({kind.grid.resolution} ms), got {off[0]} ms."
                ) from None
    if "start" not in new and "stop" not in new:
        return
    if "stop" in new:
        new["stop"] = np.minimum(new["stop"], NEVER_MS)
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
    key = (c["origin"].tobytes(), c["start"].tobytes(), c["stop"].tobytes(), grid.resolution)
    cached = getattr(kind, "_window_cache", None)
    if cached is not None and cached[0] == key:
        return cached[1], cached[2]
    origin = c["origin"]
    t_min = grid.time_steps_array(np.where(np.isfinite(c["start"]), origin + c["start"],
                                           c["start"]), f"{kind.nest_name} origin+start")
    t_max = grid.time_steps_array(np.where(np.isfinite(c["stop"]), origin + c["stop"],
                                           c["stop"]), f"{kind.nest_name} origin+stop")
    kind._window_cache = (key, t_min, t_max)
    return t_min, t_max
