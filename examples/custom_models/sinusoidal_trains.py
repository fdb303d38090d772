"""``sine_poisson_generator``: Poisson trains whose rate follows a sine; a train generator
written outside spikesim, in one file.

Each target gets a train of its own: in every active update step k (origin + start < (k+1)·h
≤ origin + stop) the connection draws n ~ Poisson(λ_k) from its own stream and sends one
event of multiplicity n if n > 0, with λ_k = max(0, r(k·h))·h·1e-3 and
r(t) = rate + amplitude·sin(2π·frequency·t·1e-3 + phase) (Hz, t in ms, phase in rad): the
rate at the start of the step. With amplitude 0 the trains are poisson_generator's for the
same rate, connection ids and seed, to the bit (for λ below 10 both draw one count per step
by inversion from one uniform number). A simplified example, not NEST's
``sinusoidal_poisson_generator`` (which integrates its rate as a rotation, per step).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free_inline
from spikesim.kernel.rng import poisson
from spikesim.models.base import TrainGeneratorKind
from spikesim.models.device import STIMULATOR_PARAMS, WINDOW_PARAMS, check_stimulator, window_steps
from spikesim.params import Param, param

SineArrays = namedtuple("SineArrays", ["gid", "t_min", "t_max", "rate", "amplitude",
                                       "omega", "phase", "h"])


class SinePoissonGenerator(TrainGeneratorKind):
    """Storage and parameters of ``sine_poisson_generator`` nodes."""

    nest_name = "sine_poisson_generator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "rate": param(0.0, "Hz", "Mean rate"),
        "amplitude": param(0.0, "Hz", "Amplitude of the rate's modulation"),
        "frequency": param(0.0, "Hz", "Frequency of the modulation", ge=0.0),
        "phase": param(0.0, "rad", "Phase of the modulation at t = 0"),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Window rule (start ≤ stop)."""
        check_stimulator(self, idx, new, model)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Activity window in steps, angular frequency (rad/ms) and the step (ms)."""
        t_min, t_max = window_steps(self, grid)
        return {"t_min": t_min, "t_max": t_max,
                "omega": 2.0 * math.pi * 1e-3 * self.cols["frequency"],
                "h": np.array([h])}

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> SineArrays:
        """Node ids, window, the parameters and the step."""
        c = self.cols
        return SineArrays(self.gids, derived["t_min"], derived["t_max"], c["rate"],
                          c["amplitude"], derived["omega"], c["phase"], derived["h"])


@nrt_free_inline
def draw(a: Any, g: int, streams: Any, q: int, lo: int, hi: int, steps: np.ndarray,
         mults: np.ndarray) -> int:
    """One Poisson count per step ``lo … hi-1`` at the rate of the step's start."""
    h = a.h[0]
    n = 0
    for step in range(lo, hi):
        rate = a.rate[g] + a.amplitude[g] * math.sin(a.omega[g] * (step * h) + a.phase[g])
        lam = max(rate, 0.0) * h * 1e-3
        m = poisson(streams.keys, streams.counters, q, lam, math.exp(-lam))
        if m > 0:
            steps[n] = step
            mults[n] = m
            n += 1
    return n
