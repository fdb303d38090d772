"""Reimplements NEST 3.10 ``aeif_cond_alpha``: the adaptive exponential integrate-and-fire
neuron (Brette & Gerstner 2005) with alpha-shaped synaptic conductances, integrated by GSL's
adaptive RKF45 as in NEST.

C_m dV/dt = −g_L (V − E_L) + g_L Δ_T exp((V − V_th)/Δ_T) − g_ex (V − E_ex) − g_in (V − E_in)
− w + I_e + I_stim, τ_w dw/dt = a (V − E_L) − w; each conductance is an alpha function
(dg/dt = dg' − g/τ, d(dg')/dt = −dg'/τ), and a spike of weight w_s (nS) adds w_s·e/τ to dg'
of the excitatory (w_s > 0) or inhibitory (w_s ≤ 0, as −w_s) channel at the end of the step
it arrives in. Inside the integration V is capped at V_peak and held at V_reset while
refractory. After every accepted integration step (not only at the end of the step of h):
a refractory neuron is clamped to V_reset; otherwise V ≥ V_peak (V_th if Δ_T = 0) makes it
spike (V = V_reset, w += b, refractory for t_ref). With t_ref = 0 (the default) a neuron
may therefore spike several times in one step; they are one spike entry with that
multiplicity, delivered as that many events, as NEST sends them.

The integrator (:mod:`spikesim.models.gsl_odeiv`) keeps its step size between steps per
neuron; the control is GSL's ``control_yp_new(gsl_error_tol, gsl_error_tol)`` as in NEST.
V < −1000 mV or w beyond ±10⁶ pA ends the run with :class:`spikesim.errors.NumericalInstability`
(NEST's test); the neuron is not integrated any further.

Difference from NEST: NEST reads ``gsl_error_tol`` once, when a neuron is first simulated
(``init_buffers``); a later change takes effect here, not in NEST.

Receives: SpikeEvent (receptor 0), CurrentEvent (receptor 0). Sends: SpikeEvent.
Recordables: ``V_m`` (mV), ``g_ex``, ``g_in`` (nS), ``w`` (pA).
"""

from __future__ import annotations

import math
import sys
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.models import gsl_odeiv
from spikesim.models.base import NEURON_PARAMS, NeuronKind, per_distinct

# the input side is iaf_cond_alpha's: the same ring buffer channels and conductance jumps
from spikesim.models.iaf_cond_alpha import (  # noqa: F401 (receive_*: the loop's kernels)
    receive_current,
    receive_spike,
    take_step_input,
)
from spikesim.params import Param, param

PARAMS: dict[str, Param] = {
    "V_peak": param(0.0, "mV", "Spike detection threshold (Delta_T > 0)"),
    "V_reset": param(-60.0, "mV", "Reset potential"),
    "t_ref": param(0.0, "ms", "Duration of the refractory period", ge=0.0),
    "g_L": param(30.0, "nS", "Leak conductance"),
    "C_m": param(281.0, "pF", "Membrane capacitance", gt=0.0),
    "E_ex": param(0.0, "mV", "Excitatory reversal potential"),
    "E_in": param(-85.0, "mV", "Inhibitory reversal potential"),
    "E_L": param(-70.6, "mV", "Leak reversal potential"),
    "Delta_T": param(2.0, "mV", "Slope factor of the exponential term", ge=0.0),
    "tau_w": param(144.0, "ms", "Adaptation time constant", gt=0.0),
    "a": param(4.0, "nS", "Subthreshold adaptation"),
    "b": param(80.5, "pA", "Spike-triggered adaptation"),
    "V_th": param(-50.4, "mV", "Spike initiation threshold"),
    "tau_syn_ex": param(0.2, "ms", "Rise time of the excitatory conductance", gt=0.0),
    "tau_syn_in": param(2.0, "ms", "Rise time of the inhibitory conductance", gt=0.0),
    "I_e": param(0.0, "pA", "Constant input current"),
    "gsl_error_tol": param(1e-6, "", "Error tolerance of the integrator", gt=0.0),
    **NEURON_PARAMS,
    "V_m": param(-70.6, "mV", "Membrane potential (state)"),
    "g_ex": param(0.0, "nS", "Excitatory conductance (state)", ge=0.0),
    "dg_ex": param(0.0, "nS/ms", "Derivative of the excitatory conductance (state)"),
    "g_in": param(0.0, "nS", "Inhibitory conductance (state)", ge=0.0),
    "dg_in": param(0.0, "nS/ms", "Derivative of the inhibitory conductance (state)"),
    "w": param(0.0, "pA", "Adaptation current (state)"),
}
#: NEST's bound on (V_peak − V_th)/Delta_T: exp of it must stay far from overflow
MAX_EXP_ARG = math.log(sys.float_info.max / 1e20)
#: NEST's numerical-instability test after each integration step
V_MIN_STABLE, W_MAX_STABLE = -1e3, 1e6


class AeifCondAlpha(NeuronKind):
    """Storage and semantics of ``aeif_cond_alpha`` nodes."""

    nest_name = "aeif_cond_alpha"
    params: ClassVar[dict[str, Param]] = PARAMS
    recordables = ("V_m", "g_ex", "g_in", "w")
    receives_current = True
    buffer_channels = 3  # iaf_cond_alpha's BUF_EX, BUF_IN, BUF_CUR
    prepare_derived = ("derived",)
    translated = frozenset({"t_spike"})
    # the ODE state first, in NEST's order (the integrator works on state[i, :6])
    packed_columns = ("V_m", "dg_ex", "g_ex", "dg_in", "g_in", "w", "i_stim", "h_int",
                      "V_peak", "V_reset", "g_L", "C_m", "E_ex", "E_in", "E_L", "Delta_T",
                      "tau_w", "a", "b", "V_th", "tau_syn_ex", "tau_syn_in", "I_e",
                      "gsl_error_tol")
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {
        "i_stim": (np.float64, 0.0),
        "h_int": (np.float64, 0.0),  # 0: not yet integrated (NEST: init_buffers sets h)
        "refractory_steps_left": (np.int64, 0),
        "unstable": (np.bool_, False),
    }
    finite_columns = ("V_m", "g_ex", "g_in", "w")

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """NEST's rules: V_reset < V_peak, V_th ≤ V_peak, and exp((V_peak − V_th)/Delta_T)
        far from overflow."""
        shape = idx.shape
        v_peak = np.broadcast_to(self.current(idx, "V_peak", new), shape)
        v_reset = np.broadcast_to(self.current(idx, "V_reset", new), shape)
        v_th = np.broadcast_to(self.current(idx, "V_th", new), shape)
        delta_t = np.broadcast_to(self.current(idx, "Delta_T", new), shape)
        bad = ~(v_reset < v_peak)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise BadProperty(f"{model}: V_reset ({float(v_reset[i])} mV) must be smaller than "
                              f"V_peak ({float(v_peak[i])} mV).")
        bad = ~(v_th <= v_peak)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise BadProperty(f"{model}: V_peak ({float(v_peak[i])} mV) must be at least V_th "
                              f"({float(v_th[i])} mV).")
        positive = delta_t > 0.0
        ratio = np.divide(v_peak - v_th, delta_t, out=np.zeros(shape), where=positive)
        bad = positive & (ratio >= MAX_EXP_ARG)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise BadProperty(
                f"{model}: (V_peak - V_th) / Delta_T = {float(ratio[i])} would overflow "
                f"exp at spike time (allowed: below {MAX_EXP_ARG:.4f}); increase Delta_T or "
                "reduce V_peak.")

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """NEST's ``pre_run_hook`` (conductance jumps e/τ, refractory steps, the spike
        threshold V_peak or V_th if Delta_T = 0) and, for neurons not integrated yet,
        ``init_buffers`` (the integration step starts at h)."""
        c = self.cols
        fresh = c["h_int"] == 0.0
        c["h_int"][fresh] = h
        derived = np.empty((self.n, 5))
        derived[:, PSC_EX] = 1.0 * math.e / c["tau_syn_ex"]
        derived[:, PSC_IN] = 1.0 * math.e / c["tau_syn_in"]
        derived[:, REFRACTORY_COUNTS] = per_distinct(grid.duration_steps, c["t_ref"])
        derived[:, H] = h
        derived[:, SPIKE_AT] = np.where(c["Delta_T"] > 0.0, c["V_peak"], c["V_th"])
        return {"derived": derived}

    def non_finite(self) -> np.ndarray:
        """Neurons with a nan or inf, and those that failed NEST's stability test."""
        unstable = np.flatnonzero(self.cols["unstable"])
        if not len(unstable):
            return super().non_finite()
        return np.union1d(super().non_finite(), unstable)

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> AeifArrays:
        """The arrays :func:`update` reads."""
        return AeifArrays(self.gids, self.packed, derived["derived"],
                          self.cols["refractory_steps_left"], self.cols["unstable"],
                          self.cols["frozen"], buf, gsl_odeiv.new_work(self.parts, 6))


MODEL = AeifCondAlpha
AeifArrays = namedtuple(
    "AeifArrays",
    ["gid", "state", "derived", "refractory_left", "unstable", "frozen", "buf", "work"])
V_M, DG_EX, G_EX, DG_IN, G_IN, W, I_STIM, H_INT, V_PEAK, V_RESET, G_L, C_M, E_EX, E_IN, E_L, \
    DELTA_T, TAU_W, A, B, V_TH, TAU_EX, TAU_IN, I_E, GSL_ERROR_TOL = range(24)
PSC_EX, PSC_IN, REFRACTORY_COUNTS, H, SPIKE_AT = range(5)
#: GSL's scaling of control_yp_new: the error is measured against h times the size of dy/dt
A_Y, A_DYDT = 0.0, 1.0


@nrt_free
def rhs(y: np.ndarray, f: np.ndarray, a: Any, i: int) -> None:
    """NEST's ``aeif_cond_alpha_dynamics`` for neuron ``i``."""
    s = a.state
    refractory = a.refractory_left[i] > 0
    v_peak = s[i, V_PEAK]
    v = s[i, V_RESET] if refractory else (v_peak if v_peak < y[V_M] else y[V_M])  # std::min
    i_syn_exc = y[G_EX] * (v - s[i, E_EX])
    i_syn_inh = y[G_IN] * (v - s[i, E_IN])
    delta_t = s[i, DELTA_T]
    i_spike = 0.0 if delta_t == 0.0 else (
        s[i, G_L] * delta_t * math.exp((v - s[i, V_TH]) / delta_t))
    f[V_M] = 0.0 if refractory else (
        -s[i, G_L] * (v - s[i, E_L]) + i_spike - i_syn_exc - i_syn_inh - y[W] + s[i, I_E]
        + s[i, I_STIM]) / s[i, C_M]
    f[DG_EX] = -y[DG_EX] / s[i, TAU_EX]
    f[G_EX] = y[DG_EX] - y[G_EX] / s[i, TAU_EX]
    f[DG_IN] = -y[DG_IN] / s[i, TAU_IN]
    f[G_IN] = y[DG_IN] - y[G_IN] / s[i, TAU_IN]
    f[W] = (s[i, A] * (v - s[i, E_L]) - y[W]) / s[i, TAU_W]


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """Advance the ``aeif_cond_alpha`` neurons ``lo … hi-1`` by one step reading ring-buffer
    ``slot`` (NEST's ``aeif_cond_alpha::update``): integrate over h with the reset and threshold
    after every accepted integration step, count down the refractory period, then add the spikes
    and current of this step. Frozen and unstable neurons are not integrated."""
    s, d = a.state, a.derived
    for i in range(lo, hi):
        if a.frozen[i]:
            continue
        if not a.unstable[i]:
            y = s[i, 0:6]
            step = d[i, H]
            tol = s[i, GSL_ERROR_TOL]
            t = 0.0
            h_int = s[i, H_INT]
            spikes = 0
            while t < step:
                t, h_int = gsl_odeiv.evolve_apply(rhs, a, i, t, step, h_int, y, a.work[part],
                                                  tol, tol, A_Y, A_DYDT)
                if y[V_M] < V_MIN_STABLE or y[W] < -W_MAX_STABLE or y[W] > W_MAX_STABLE:
                    a.unstable[i] = True  # the engine raises NumericalInstability
                    break
                if a.refractory_left[i] > 0:
                    y[V_M] = s[i, V_RESET]
                elif y[V_M] >= d[i, SPIKE_AT]:
                    y[V_M] = s[i, V_RESET]
                    y[W] += s[i, B]
                    # +1: the count-down after the integration comes in this step too
                    counts = np.int64(d[i, REFRACTORY_COUNTS])
                    a.refractory_left[i] = counts + 1 if counts > 0 else 0
                    spikes += 1
            s[i, H_INT] = h_int
            if a.refractory_left[i] > 0:
                a.refractory_left[i] -= 1
            if spikes > 0:
                out_gid[n_out] = a.gid[i]
                out_mult[n_out] = spikes
                n_out += 1
        take_step_input(a, slot, i, DG_EX, DG_IN, I_STIM, PSC_EX, PSC_IN)
    return n_out


@nrt_free_inline
def sample(a: Any, li: int, out: np.ndarray) -> bool:
    """V_m, g_ex, g_in and w of neuron ``li`` (False if frozen)."""
    if a.frozen[li]:
        return False
    s = a.state
    out[0] = s[li, V_M]
    out[1] = s[li, G_EX]
    out[2] = s[li, G_IN]
    out[3] = s[li, W]
    return True
