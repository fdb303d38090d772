"""Reimplements NEST 3.10 ``dc_generator``: a constant current.

Update step k is active when t_min < k+2 ≤ t_max. An active step records I = amplitude for
stamp k+1 and sends a CurrentEvent (stamp k+1) to every target, which reads it at step
k+d and integrates it during step k+d+1: the current drives the membrane over
(origin+start+d, origin+stop+d] (from d+h when origin+start = 0). The connection weight
multiplies the current. Recordable: ``I`` (pA).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free_inline
from spikesim.models.base import CurrentGeneratorKind
from spikesim.models.device import (
    STIMULATOR_PARAMS,
    WINDOW_PARAMS,
    check_stimulator,
    window_steps,
)
from spikesim.params import Param, param

DcGeneratorArrays = namedtuple("DcGeneratorArrays", ["gid", "t_min", "t_max", "amplitude"])


class DcGenerator(CurrentGeneratorKind):
    """Storage of ``dc_generator`` nodes."""

    nest_name = "dc_generator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "amplitude": param(0.0, "pA", "Amplitude of the current"),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }
    recordables = ("I",)

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Window rule (start ≤ stop)."""
        check_stimulator(self, idx, new, model)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Activity window in steps."""
        t_min, t_max = window_steps(self, grid)
        return {"t_min": t_min, "t_max": t_max}

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> DcGeneratorArrays:
        """Node ids, activity window and amplitudes."""
        return DcGeneratorArrays(self.gids, derived["t_min"], derived["t_max"],
                                 self.cols["amplitude"])


@nrt_free_inline
def current(a: Any, g: int, step: int) -> float:
    """The amplitude, in every active step."""
    return a.amplitude[g]


@nrt_free_inline
def sample(a: Any, g: int, stamp: int, out: np.ndarray) -> bool:
    """``I`` at ``stamp``: the amplitude while active, else 0."""
    out[0] = a.amplitude[g] if a.t_min[g] < stamp + 1 <= a.t_max[g] else 0.0
    return True


MODEL = DcGenerator
