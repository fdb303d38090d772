"""``ramp_current_generator``: a current that rises linearly while the device is active; a
current generator written outside spikesim, in one file.

The current sent during the update step that ends at time t (ms) is
``offset + slope · (t − t_on)``, with t_on the activation time origin + start; every target
gets it times its connection's weight, after the connection's delay. Recordable: ``I`` (pA).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free_inline
from spikesim.models.base import CurrentGeneratorKind
from spikesim.models.device import STIMULATOR_PARAMS, WINDOW_PARAMS, check_stimulator, window_steps
from spikesim.params import Param, param

RampArrays = namedtuple("RampArrays", ["gid", "t_min", "t_max", "offset", "slope", "h"])


class RampCurrentGenerator(CurrentGeneratorKind):
    """Storage and parameters of ``ramp_current_generator`` nodes."""

    nest_name = "ramp_current_generator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "offset": param(0.0, "pA", "Current at the activation time"),
        "slope": param(1.0, "pA/ms", "Rise of the current per ms"),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }
    recordables = ("I",)

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Window rule (start ≤ stop)."""
        check_stimulator(self, idx, new, model)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Activity window in steps, and the step length."""
        t_min, t_max = window_steps(self, grid)
        return {"t_min": t_min, "t_max": t_max, "h": np.array([h])}

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> RampArrays:
        """Node ids, window, the ramp's parameters and h."""
        return RampArrays(self.gids, derived["t_min"], derived["t_max"], self.cols["offset"],
                          self.cols["slope"], derived["h"])


@nrt_free_inline
def _at(a: Any, g: int, stamp: int) -> float:
    """The current of the step that ends at ``stamp``·h."""
    return a.offset[g] + a.slope[g] * (stamp - a.t_min[g]) * a.h[0]


@nrt_free_inline
def current(a: Any, g: int, step: int) -> float:
    """The current during update step ``step`` (which ends at (step+1)·h)."""
    return _at(a, g, step + 1)


@nrt_free_inline
def sample(a: Any, g: int, stamp: int, out: np.ndarray) -> bool:
    """``I`` at ``stamp``: the ramp while active, else 0."""
    out[0] = _at(a, g, stamp) if a.t_min[g] < stamp + 1 <= a.t_max[g] else 0.0
    return True
