"""Reimplements NEST 3.10 ``iaf_psc_exp``: leaky integrate-and-fire, exponential PSCs.

Membrane: dV/dt = −(V − E_L)/τ_m + (I_syn_ex + I_syn_in + I_e + I_0)/C_m; each spike of
weight w (pA) steps the excitatory (w > 0) or inhibitory (w ≤ 0) current by w, which then
decays with τ_syn_ex or τ_syn_in. Exact integration on the time grid with NEST's
propagators (``IAFPropagatorExp``: the limit for τ_m ≈ τ_syn). When V ≥ V_th the neuron
spikes at the end of the step, V is set to V_reset and held for t_ref (whole steps); the
currents keep decaying meanwhile. Potentials are stored relative to E_L, as in NEST.

A current on receptor 0 (dc_generator) adds to I_0 directly; one on receptor 1 is filtered
through the excitatory synapse (it adds (1 − exp(−h/τ_syn_ex))·I_1 to I_syn_ex each step).
NEST's stochastic threshold (``delta`` > 0, escape rate ``rho``) draws from NEST's
per-thread generators and is not implemented: ``delta`` must stay 0.

Receives: SpikeEvent (receptor 0), CurrentEvent (receptor 0 or 1). Sends: SpikeEvent.
Recordables: ``V_m`` (mV), ``I_syn_ex`` (pA), ``I_syn_in`` (pA).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.models.base import (
    IAF_MEMBRANE_PARAMS,
    NEURON_PARAMS,
    NeuronKind,
    RelativePotentials,
    check_reset_below_threshold,
    per_distinct,
)
from spikesim.models.iaf_propagator import IafPropagator
from spikesim.params import Param, param

PARAMS: dict[str, Param] = {
    **IAF_MEMBRANE_PARAMS,
    "tau_syn_ex": param(2.0, "ms", "Decay time of the excitatory PSC", gt=0.0),
    "tau_syn_in": param(2.0, "ms", "Decay time of the inhibitory PSC", gt=0.0),
    "rho": param(0.01, "1/s", "Escape rate of the stochastic threshold (unused: delta = 0)",
                 ge=0.0),
    "delta": param(0.0, "mV", "Width of the stochastic threshold region (only 0 is "
                   "implemented)", ge=0.0),
    **NEURON_PARAMS,
    "V_m": param(-70.0, "mV", "Membrane potential (state)"),
}

_REL_COLUMN = {"V_m": "v_rel", "V_th": "v_th_rel", "V_reset": "v_reset_rel"}


class IafPscExp(RelativePotentials, NeuronKind):
    """Storage and semantics of ``iaf_psc_exp`` nodes."""

    nest_name = "iaf_psc_exp"
    params: ClassVar[dict[str, Param]] = PARAMS
    recordables = ("V_m", "I_syn_ex", "I_syn_in")
    receives_current = True
    current_receptor_types = (0, 1)
    buffer_channels = 4  # BUF_EX, BUF_IN, BUF_I0, BUF_I1
    prepare_derived = ("propagators", "refractory_counts")
    relative: ClassVar[dict[str, str]] = _REL_COLUMN
    translated = frozenset((*_REL_COLUMN, "t_spike"))
    packed_columns = ("v_rel", "i_ex", "i_in", "i_0", "i_1", "v_th_rel", "v_reset_rel", "I_e",
                      "E_L")
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {
        "v_rel": (np.float64, 0.0),
        "v_th_rel": (np.float64, 15.0),
        "v_reset_rel": (np.float64, 0.0),
        "i_ex": (np.float64, 0.0),
        "i_in": (np.float64, 0.0),
        "i_0": (np.float64, 0.0),
        "i_1": (np.float64, 0.0),
        "refractory_steps_left": (np.int64, 0),
    }
    finite_columns = ("v_rel", "i_ex", "i_in")

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """V_reset must stay below V_th; the stochastic threshold is not implemented."""
        check_reset_below_threshold(self, idx, new, model)
        if "delta" in new and np.any(np.asarray(new["delta"]) != 0.0):
            raise BadProperty(f"{model}: delta = {float(np.max(new['delta']))} mV asks for "
                              "NEST's stochastic threshold, which spikesim does not implement "
                              "(allowed: 0).")

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """NEST's ``pre_run_hook``: propagators (one row per neuron) and refractory steps."""
        c = self.cols

        def row(tau_m: float, c_m: float, tau_ex: float, tau_in: float) -> tuple[float, ...]:
            p22 = math.exp(-h / tau_m)
            p11_ex = math.exp(-h / tau_ex)
            return (p11_ex, math.exp(-h / tau_in), p22,
                    IafPropagator(tau_ex, tau_m, c_m).exp(h),
                    IafPropagator(tau_in, tau_m, c_m).exp(h),
                    tau_m / c_m * (1.0 - p22), 1.0 - p11_ex)

        rows = per_distinct(row, c["tau_m"], c["C_m"], c["tau_syn_ex"], c["tau_syn_in"])
        return {
            "propagators": np.ascontiguousarray(rows.reshape(self.n, N_PROPAGATORS)),
            "refractory_counts": per_distinct(grid.duration_steps, c["t_ref"]).astype(np.int64),
        }

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> IafExpArrays:
        """The arrays :func:`update` reads."""
        return IafExpArrays(self.gids, self.packed, derived["propagators"],
                            self.cols["refractory_steps_left"], derived["refractory_counts"],
                            self.cols["frozen"], buf)


MODEL = IafPscExp
IafExpArrays = namedtuple(
    "IafExpArrays",
    ["gid", "state", "propagators", "refractory_left", "refractory_counts", "frozen", "buf"],
)
# columns of the packed state (IafPscExp.packed_columns), of the propagators (derive) and
# the channels of the ring buffer (ring, 4, n)
V, I_EX, I_IN, I_0, I_1, V_TH, V_RESET, I_E, E_L = range(9)
P11_EX, P11_IN, P22, P21_EX, P21_IN, P20, I1_GAIN = range(7)
N_PROPAGATORS = 7
BUF_EX, BUF_IN, BUF_I0, BUF_I1 = range(4)


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """Advance the ``iaf_psc_exp`` neurons ``lo … hi-1`` by one step reading ring-buffer
    ``slot`` (NEST's ``iaf_psc_exp::update``, operation for operation); append the node ids of
    those that spike to ``out_gid``/``out_mult`` from ``n_out`` on and return the new count.
    Frozen neurons are skipped (their buffer slot waits)."""
    s, p, buf = a.state, a.propagators, a.buf
    refractory_left = a.refractory_left
    for i in range(lo, hi):
        if a.frozen[i]:
            continue
        if refractory_left[i] == 0:
            s[i, V] = (s[i, V] * p[i, P22] + s[i, I_EX] * p[i, P21_EX]
                       + s[i, I_IN] * p[i, P21_IN] + (s[i, I_E] + s[i, I_0]) * p[i, P20])
        else:
            refractory_left[i] -= 1
        s[i, I_EX] *= p[i, P11_EX]
        s[i, I_IN] *= p[i, P11_IN]
        s[i, I_EX] += p[i, I1_GAIN] * s[i, I_1]
        s[i, I_EX] += buf[slot, BUF_EX, i]
        s[i, I_IN] += buf[slot, BUF_IN, i]
        if s[i, V] >= s[i, V_TH]:
            refractory_left[i] = a.refractory_counts[i]
            s[i, V] = s[i, V_RESET]
            out_gid[n_out] = a.gid[i]
            out_mult[n_out] = 1
            n_out += 1
        s[i, I_0] = buf[slot, BUF_I0, i]
        s[i, I_1] = buf[slot, BUF_I1, i]
        for ch in range(4):
            buf[slot, ch, i] = 0.0
    return n_out


@nrt_free_inline
def receive_spike(a: Any, slot: int, li: int, weight: float, mult: int, receptor: int) -> None:
    """A spike event of total weight ``weight`` (pA): excitatory channel if positive."""
    a.buf[slot, BUF_EX if weight > 0.0 else BUF_IN, li] += weight


@nrt_free_inline
def receive_current(a: Any, slot: int, li: int, current: float, receptor: int) -> None:
    """A current (pA): receptor 0 adds to I_0, receptor 1 goes through the excitatory
    synapse."""
    a.buf[slot, BUF_I1 if receptor == 1 else BUF_I0, li] += current


@nrt_free_inline
def sample(a: Any, li: int, out: np.ndarray) -> bool:
    """Write V_m, I_syn_ex, I_syn_in of neuron ``li`` into ``out[0:3]`` (False if frozen)."""
    if a.frozen[li]:
        return False
    s = a.state
    out[0] = s[li, V] + s[li, E_L]
    out[1] = s[li, I_EX]
    out[2] = s[li, I_IN]
    return True
