"""``lif_adaptive_threshold``: a leaky integrate-and-fire neuron whose threshold jumps at
every spike and relaxes back; a neuron model written outside spikesim, in one file.

Dynamics per step h (exact for piecewise constant input): v ← v·exp(−h/τ_m) + Σ w of the
spikes arriving (mV, delta synapses); θ ← θ·exp(−h/τ_θ). The neuron fires when
v ≥ V_th + θ; then v = V_reset and θ grows by Δθ. Potentials are relative to E_L = 0.
Recordables: ``V_m`` (mV), ``theta`` (mV, the threshold's excess over V_th).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.models.base import NEURON_PARAMS, NeuronKind
from spikesim.params import Param, param


class LifAdaptiveThreshold(NeuronKind):
    """Storage and parameters of ``lif_adaptive_threshold`` nodes."""

    nest_name = "lif_adaptive_threshold"
    params: ClassVar[dict[str, Param]] = {
        "tau_m": param(10.0, "ms", "Membrane time constant", gt=0.0),
        "V_th": param(15.0, "mV", "Threshold at rest"),
        "V_reset": param(0.0, "mV", "Reset potential"),
        "tau_theta": param(100.0, "ms", "Relaxation time of the threshold", gt=0.0),
        "delta_theta": param(2.0, "mV", "Threshold increase per spike", ge=0.0),
        **NEURON_PARAMS,
        "V_m": param(0.0, "mV", "Membrane potential (state)"),
        "theta": param(0.0, "mV", "Threshold excess over V_th (state)"),
    }
    recordables = ("V_m", "theta")

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Decay factors per step."""
        return {"decay_m": np.exp(-h / self.cols["tau_m"]),
                "decay_theta": np.exp(-h / self.cols["tau_theta"])}

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> Arrays:
        """What the kernels below read; ``buf`` is the ring buffer (ring, 1, n)."""
        c = self.cols
        return Arrays(self.gids, c["frozen"], buf, c["V_m"], c["theta"], c["V_th"],
                      c["V_reset"], c["delta_theta"], derived["decay_m"],
                      derived["decay_theta"])


Arrays = namedtuple("Arrays", ["gid", "frozen", "buf", "v", "theta", "v_th", "v_reset",
                               "delta_theta", "decay_m", "decay_theta"])


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """One step of every neuron; append the node ids of those that fire."""
    for i in range(lo, hi):
        if a.frozen[i]:
            continue
        a.v[i] = a.v[i] * a.decay_m[i] + a.buf[slot, 0, i]
        a.buf[slot, 0, i] = 0.0
        a.theta[i] *= a.decay_theta[i]
        if a.v[i] >= a.v_th[i] + a.theta[i]:
            a.v[i] = a.v_reset[i]
            a.theta[i] += a.delta_theta[i]
            out_gid[n_out] = a.gid[i]
            out_mult[n_out] = 1
            n_out += 1
    return n_out


@nrt_free_inline
def receive_spike(a: Any, slot: int, li: int, weight: float, mult: int, receptor: int) -> None:
    """A spike of total weight ``weight`` (mV) makes V jump."""
    a.buf[slot, 0, li] += weight


@nrt_free_inline
def sample(a: Any, li: int, out: np.ndarray) -> bool:
    """V_m and theta of neuron ``li`` (nothing while frozen)."""
    if a.frozen[li]:
        return False
    out[0] = a.v[li]
    out[1] = a.theta[li]
    return True



