"""Reimplements NEST 3.10 ``iaf_cond_alpha``: leaky integrate-and-fire with alpha-shaped
synaptic conductances, integrated by GSL's adaptive RKF45 as in NEST.

C_m dV/dt = −g_L (V − E_L) − g_ex (V − E_ex) − g_in (V − E_in) + I_stim + I_e, where each
conductance is an alpha function: dg/dt = dg' − g/τ, d(dg')/dt = −dg'/τ, and a spike of
weight w (nS) adds w·e/τ to dg' of the excitatory (w > 0) or inhibitory (w ≤ 0, as −w)
channel at the end of the step it arrives in. Inside the integration V is capped at V_th and
held at V_reset while refractory. After each step of h: a refractory neuron counts down and
is clamped to V_reset; otherwise V ≥ V_th makes it spike (V = V_reset, refractory for t_ref).
The integrator (:mod:`spikesim.models.gsl_odeiv`) keeps its step size between steps per
neuron (NEST's ``IntegrationStep_``), with absolute tolerance 1e-3 and no relative one.

Receives: SpikeEvent (receptor 0), CurrentEvent (receptor 0). Sends: SpikeEvent.
Recordables: ``V_m`` (mV), ``g_ex``, ``g_in`` (nS), ``t_ref_remaining`` (ms).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.models import gsl_odeiv
from spikesim.models.base import (
    NEURON_PARAMS,
    NeuronKind,
    check_reset_below_threshold,
    per_distinct,
)
from spikesim.params import Param, param

PARAMS: dict[str, Param] = {
    "V_th": param(-55.0, "mV", "Spike threshold"),
    "V_reset": param(-60.0, "mV", "Reset potential"),
    "t_ref": param(2.0, "ms", "Duration of the refractory period", ge=0.0),
    "g_L": param(16.6667, "nS", "Leak conductance"),
    "C_m": param(250.0, "pF", "Membrane capacitance", gt=0.0),
    "E_ex": param(0.0, "mV", "Excitatory reversal potential"),
    "E_in": param(-85.0, "mV", "Inhibitory reversal potential"),
    "E_L": param(-70.0, "mV", "Leak reversal potential"),
    "tau_syn_ex": param(0.2, "ms", "Rise time of the excitatory conductance", gt=0.0),
    "tau_syn_in": param(2.0, "ms", "Rise time of the inhibitory conductance", gt=0.0),
    "I_e": param(0.0, "pA", "Constant input current"),
    **NEURON_PARAMS,
    "V_m": param(-70.0, "mV", "Membrane potential (state)"),
    "g_ex": param(0.0, "nS", "Excitatory conductance (state)"),
    "dg_ex": param(0.0, "nS/ms", "Derivative of the excitatory conductance (state)"),
    "g_in": param(0.0, "nS", "Inhibitory conductance (state)"),
    "dg_in": param(0.0, "nS/ms", "Derivative of the inhibitory conductance (state)"),
}
#: GSL's tolerances and scaling as NEST sets them (gsl_odeiv_control_y_new(1e-3, 0.0))
EPS_ABS, EPS_REL, A_Y, A_DYDT = 1e-3, 0.0, 1.0, 0.0


class IafCondAlpha(NeuronKind):
    """Storage and semantics of ``iaf_cond_alpha`` nodes."""

    nest_name = "iaf_cond_alpha"
    params: ClassVar[dict[str, Param]] = PARAMS
    recordables = ("V_m", "g_ex", "g_in", "t_ref_remaining")
    receives_current = True
    buffer_channels = 3  # BUF_EX, BUF_IN, BUF_CUR
    prepare_derived = ("derived",)
    translated = frozenset({"t_spike"})
    # the ODE state first, in NEST's order (the integrator works on state[i, :5])
    packed_columns = ("V_m", "dg_ex", "g_ex", "dg_in", "g_in", "i_stim", "h_int", "V_th",
                      "V_reset", "g_L", "C_m", "E_ex", "E_in", "E_L", "tau_syn_ex",
                      "tau_syn_in", "I_e")
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {
        "i_stim": (np.float64, 0.0),
        "h_int": (np.float64, 0.0),  # 0: not yet integrated (NEST: init_buffers sets h)
        "refractory_steps_left": (np.int64, 0),
    }
    finite_columns = ("V_m", "g_ex", "g_in")

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """V_reset must stay below V_th."""
        check_reset_below_threshold(self, idx, new, model)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """NEST's ``pre_run_hook`` (PSC initial values e/τ, refractory steps) and, for neurons
        not integrated yet, ``init_buffers`` (the integration step starts at h)."""
        c = self.cols
        fresh = c["h_int"] == 0.0
        c["h_int"][fresh] = h
        derived = np.empty((self.n, 4))
        derived[:, PSC_EX] = 1.0 * math.e / c["tau_syn_ex"]
        derived[:, PSC_IN] = 1.0 * math.e / c["tau_syn_in"]
        derived[:, REFRACTORY_COUNTS] = per_distinct(grid.duration_steps, c["t_ref"])
        derived[:, H] = h
        return {"derived": derived}

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> CondArrays:
        """The arrays :func:`update` reads."""
        return CondArrays(self.gids, self.packed, derived["derived"],
                          self.cols["refractory_steps_left"], self.cols["frozen"], buf,
                          gsl_odeiv.new_work(self.parts, 5))


MODEL = IafCondAlpha
CondArrays = namedtuple(
    "CondArrays", ["gid", "state", "derived", "refractory_left", "frozen", "buf", "work"])
V_M, DG_EX, G_EX, DG_IN, G_IN, I_STIM, H_INT, V_TH, V_RESET, G_L, C_M, E_EX, E_IN, E_L, \
    TAU_EX, TAU_IN, I_E = range(17)
PSC_EX, PSC_IN, REFRACTORY_COUNTS, H = range(4)
BUF_EX, BUF_IN, BUF_CUR = range(3)


@nrt_free
def rhs(y: np.ndarray, f: np.ndarray, a: Any, i: int) -> None:
    """NEST's ``iaf_cond_alpha_dynamics`` for neuron ``i``."""
    s = a.state
    refractory = a.refractory_left[i] > 0
    v_th = s[i, V_TH]
    v = s[i, V_RESET] if refractory else (v_th if v_th < y[V_M] else y[V_M])  # std::min
    i_syn_exc = y[G_EX] * (v - s[i, E_EX])
    i_syn_inh = y[G_IN] * (v - s[i, E_IN])
    i_leak = s[i, G_L] * (v - s[i, E_L])
    f[V_M] = 0.0 if refractory else (
        -i_leak - i_syn_exc - i_syn_inh + s[i, I_STIM] + s[i, I_E]) / s[i, C_M]
    f[DG_EX] = -y[DG_EX] / s[i, TAU_EX]
    f[G_EX] = y[DG_EX] - (y[G_EX] / s[i, TAU_EX])
    f[DG_IN] = -y[DG_IN] / s[i, TAU_IN]
    f[G_IN] = y[DG_IN] - (y[G_IN] / s[i, TAU_IN])


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """Advance the ``iaf_cond_alpha`` neurons ``lo … hi-1`` by one step reading ring-buffer
    ``slot`` (NEST's ``iaf_cond_alpha::update``): integrate over h, then refractoriness and
    threshold, then the spikes and current of this step. Frozen neurons are skipped."""
    s, d = a.state, a.derived
    for i in range(lo, hi):
        if a.frozen[i]:
            continue
        y = s[i, 0:5]
        step = d[i, H]
        t = 0.0
        h_int = s[i, H_INT]
        while t < step:
            t, h_int = gsl_odeiv.evolve_apply(rhs, a, i, t, step, h_int, y, a.work[part],
                                              EPS_ABS, EPS_REL, A_Y, A_DYDT)
        s[i, H_INT] = h_int
        if a.refractory_left[i] > 0:
            a.refractory_left[i] -= 1
            s[i, V_M] = s[i, V_RESET]
        elif s[i, V_M] >= s[i, V_TH]:
            a.refractory_left[i] = np.int64(d[i, REFRACTORY_COUNTS])
            s[i, V_M] = s[i, V_RESET]
            out_gid[n_out] = a.gid[i]
            out_mult[n_out] = 1
            n_out += 1
        take_step_input(a, slot, i, DG_EX, DG_IN, I_STIM, PSC_EX, PSC_IN)
    return n_out


@nrt_free_inline
def take_step_input(a: Any, slot: int, i: int, dg_ex: int, dg_in: int, i_stim: int,
                    psc_ex: int, psc_in: int) -> None:
    """The end of NEST's update of the alpha-conductance models (also aeif_cond_alpha):
    this step's spikes jump the conductance derivatives (state columns ``dg_ex``, ``dg_in``;
    by weight·e/τ, derived columns ``psc_ex``, ``psc_in``), its current becomes ``i_stim``,
    and ring slot ``slot`` of neuron ``i`` is cleared."""
    s, d, buf = a.state, a.derived, a.buf
    s[i, dg_ex] += buf[slot, BUF_EX, i] * d[i, psc_ex]
    s[i, dg_in] += buf[slot, BUF_IN, i] * d[i, psc_in]
    s[i, i_stim] = buf[slot, BUF_CUR, i]
    buf[slot, BUF_EX, i] = 0.0
    buf[slot, BUF_IN, i] = 0.0
    buf[slot, BUF_CUR, i] = 0.0


@nrt_free_inline
def receive_spike(a: Any, slot: int, li: int, weight: float, mult: int, receptor: int) -> None:
    """A spike of total weight ``weight`` (nS): excitatory if positive, else inhibitory
    (stored positive)."""
    if weight > 0.0:
        a.buf[slot, BUF_EX, li] += weight
    else:
        a.buf[slot, BUF_IN, li] += -weight


@nrt_free_inline
def receive_current(a: Any, slot: int, li: int, current: float, receptor: int) -> None:
    """A current (pA) for the step reading ``slot``."""
    a.buf[slot, BUF_CUR, li] += current


@nrt_free_inline
def sample(a: Any, li: int, out: np.ndarray) -> bool:
    """V_m, g_ex, g_in and t_ref_remaining of neuron ``li`` (False if frozen)."""
    if a.frozen[li]:
        return False
    s = a.state
    out[0] = s[li, V_M]
    out[1] = s[li, G_EX]
    out[2] = s[li, G_IN]
    out[3] = a.derived[li, H] * a.refractory_left[li]
    return True
