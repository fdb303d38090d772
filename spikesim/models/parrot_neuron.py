"""Reimplements NEST 3.10 ``parrot_neuron``: repeats every incoming spike.

A spike arriving on receptor 0 at step k+1 is re-emitted with stamp k+1 and the same total
multiplicity (arrivals from several inputs in one step become one event of summed
multiplicity). Spikes on receptor 1 are ignored, so a parrot can be the target of a plastic
synapse without repeating what that synapse carries. No dynamics, no refractoriness.
For STDP the parrot archives its spikes like any neuron (``tau_minus``, ms).
A parrot can be ``frozen`` like any neuron.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.kernel import kinds
from spikesim.kernel.jit import nrt_free
from spikesim.models.base import NEURON_PARAMS, NeuronKind
from spikesim.params import Param


class ParrotNeuron(NeuronKind):
    """Storage of ``parrot_neuron`` nodes."""

    nest_name = "parrot_neuron"
    kind = kinds.PARROT_NEURON
    element_type = "neuron"
    params: ClassVar[dict[str, Param]] = NEURON_PARAMS
    translated = frozenset({"t_spike"})

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Parrots have no derived constants."""
        return {}


@nrt_free
def update(buf: np.ndarray, gid: np.ndarray, frozen: np.ndarray, slot: int,
           out_gid: np.ndarray, out_mult: np.ndarray, n_out: int) -> int:
    """Emit the spikes that arrive in slot ``slot`` of the ring buffer ``buf`` (ring, n):
    append node id and multiplicity of every parrot that fires to ``out_gid``/``out_mult``
    from index ``n_out`` on; return the new count. ``frozen`` parrots are skipped (their
    slot is not read, as in NEST)."""
    for i in range(buf.shape[1]):
        if frozen[i]:
            continue
        m = buf[slot, i]
        if m > 0:
            out_gid[n_out] = gid[i]
            out_mult[n_out] = m
            n_out += 1
            buf[slot, i] = 0
    return n_out
