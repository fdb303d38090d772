"""Reimplements NEST 3.10 ``parrot_neuron``: repeats every incoming spike.

A spike arriving on receptor 0 at step k+1 is re-emitted with stamp k+1 and the same total
multiplicity (arrivals from several inputs in one step become one event of summed
multiplicity). Spikes on receptor 1 are ignored, so a parrot can be the target of a plastic
synapse without repeating what that synapse carries. No dynamics, no refractoriness.
For STDP the parrot archives its spikes like any neuron (``tau_minus``, ms).
A parrot can be ``frozen`` like any neuron.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.models.base import NEURON_PARAMS, NeuronKind
from spikesim.params import Param


class ParrotNeuron(NeuronKind):
    """Storage of ``parrot_neuron`` nodes."""

    nest_name = "parrot_neuron"
    params: ClassVar[dict[str, Param]] = NEURON_PARAMS
    translated = frozenset({"t_spike"})
    receptor_types = (0, 1)
    buffer_dtype = np.int64  # multiplicities

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Parrots have no derived constants."""
        return {}

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> ParrotArrays:
        """The arrays :func:`update` reads."""
        return ParrotArrays(self.gids, self.cols["frozen"], buf)


MODEL = ParrotNeuron
#: what the loop passes to the kernels below; ``buf`` is (ring, 1, n)
ParrotArrays = namedtuple("ParrotArrays", ["gid", "frozen", "buf"])


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """Emit the spikes that arrive in slot ``slot`` of the ring buffer: append node id and
    multiplicity of every parrot that fires to ``out_gid``/``out_mult`` from index ``n_out``
    on; return the new count. ``frozen`` parrots are skipped (their slot is not cleared, as
    in NEST)."""
    buf = a.buf
    for i in range(lo, hi):
        m = buf[slot, 0, i]  # read first: most parrots get no spike in a step
        if m > 0 and not a.frozen[i]:
            out_gid[n_out] = a.gid[i]
            out_mult[n_out] = m
            n_out += 1
            buf[slot, 0, i] = 0
    return n_out


@nrt_free_inline
def receive_spike(a: Any, slot: int, li: int, weight: float, mult: int, receptor: int) -> None:
    """Repeat ``mult`` spikes on receptor 0; receptor 1 is ignored."""
    if receptor == 0:
        a.buf[slot, 0, li] += mult
