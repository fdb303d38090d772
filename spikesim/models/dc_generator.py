"""Reimplements NEST 3.10 ``dc_generator``: a constant current.

Update step k is active when t_min < k+2 ≤ t_max. An active step records I = amplitude for
stamp k+1 and sends a CurrentEvent (stamp k+1) to every target, which reads it at step
k+d and integrates it during step k+d+1: the current drives the membrane over
(origin+start+d, origin+stop+d] (from d+h when origin+start = 0). The connection weight
multiplies the current. Recordable: ``I`` (pA).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.kernel import kinds
from spikesim.models.base import NodeKind
from spikesim.models.device import (
    STIMULATOR_PARAMS,
    WINDOW_PARAMS,
    check_stimulator,
    window_steps,
)
from spikesim.params import Param, param


class DcGenerator(NodeKind):
    """Storage of ``dc_generator`` nodes."""

    nest_name = "dc_generator"
    kind = kinds.DC_GENERATOR
    element_type = "stimulator"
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
