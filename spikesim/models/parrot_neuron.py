"""Reimplements NEST 3.10 ``parrot_neuron``: repeats every incoming spike.

A spike arriving on receptor 0 at step k+1 is re-emitted with stamp k+1 and the same total
multiplicity (arrivals from several inputs in one step become one event of summed
multiplicity). Spikes on receptor 1 are ignored, so a parrot can be the target of a plastic
synapse without repeating what that synapse carries. No dynamics, no refractoriness.
For STDP the parrot archives its spikes like any neuron (``tau_minus``, ms).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numba import njit

from spikesim.kernel import kinds
from spikesim.models.base import NodeKind
from spikesim.params import Param, param


class ParrotNeuron(NodeKind):
    """Storage of ``parrot_neuron`` nodes."""

    nest_name = "parrot_neuron"
    kind = kinds.PARROT_NEURON
    element_type = "neuron"
    params: ClassVar[dict[str, Param]] = {
        "tau_minus": param(20.0, "ms", "Time constant of the post-synaptic STDP trace", gt=0.0),
    }

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Parrots have no derived constants."""
        return {}


@njit(cache=True, inline="always")
def update(a: Any, slot: int, spiked: np.ndarray, multiplicity: np.ndarray) -> int:
    """Emit the spikes that arrive in ring-buffer ``slot``; return how many parrots fired."""
    n_spiked = 0
    for i in range(a.buf.shape[1]):
        m = a.buf[slot, i]
        if m > 0:
            spiked[n_spiked] = i
            multiplicity[n_spiked] = m
            n_spiked += 1
            a.buf[slot, i] = 0
    return n_spiked
