"""Reimplements NEST 3.10 ``iaf_psc_alpha``: leaky integrate-and-fire, alpha-shaped PSCs.

Membrane: dV/dt = −(V − E_L)/τ_m + (I_ex + I_in + I_e + I_ext)/C_m. Each spike of weight w
(pA) starts an alpha current w·e/τ_s·t·exp(−t/τ_s) on the excitatory channel (w > 0) or the
inhibitory channel (w ≤ 0; I_syn_in stays ≤ 0). Integration is exact on the time grid
(Rotter & Diesmann 1999) with NEST's propagators, including the fallbacks for τ_m ≈ τ_s.
When V ≥ V_th the neuron spikes at the end of the step, V is set to V_reset and held for
t_ref (rounded up to whole steps); the synaptic currents keep evolving meanwhile.
Potentials are stored relative to E_L, as in NEST: changing E_L keeps the absolute V_m,
V_th, V_reset and V_min unless they are given in the same call.

Receives: SpikeEvent (receptor 0), CurrentEvent (dc_generator). Sends: SpikeEvent.
Recordables: ``V_m`` (mV), ``I_syn_ex`` (pA), ``I_syn_in`` (pA).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel import kinds
from spikesim.kernel.jit import nrt_free
from spikesim.kernel.numerics import nest_expm1, nest_expm1_array
from spikesim.models.base import NEURON_PARAMS, NeuronKind
from spikesim.params import Param, param

PARAMS: dict[str, Param] = {
    "E_L": param(-70.0, "mV", "Resting membrane potential"),
    "C_m": param(250.0, "pF", "Membrane capacitance", gt=0.0),
    "tau_m": param(10.0, "ms", "Membrane time constant", gt=0.0),
    "t_ref": param(2.0, "ms", "Duration of the refractory period", ge=0.0),
    "V_th": param(-55.0, "mV", "Spike threshold"),
    "V_reset": param(-70.0, "mV", "Reset potential"),
    "tau_syn_ex": param(2.0, "ms", "Rise time of the excitatory alpha PSC", gt=0.0),
    "tau_syn_in": param(2.0, "ms", "Rise time of the inhibitory alpha PSC", gt=0.0),
    "I_e": param(0.0, "pA", "Constant input current"),
    "V_min": param(-math.inf, "mV", "Absolute lower bound of V_m"),
    **NEURON_PARAMS,
    "V_m": param(-70.0, "mV", "Membrane potential (state)"),
    "I_syn_ex": param(0.0, "pA", "Excitatory synaptic current (state)", readonly=True),
    "I_syn_in": param(0.0, "pA", "Inhibitory synaptic current (state)", readonly=True),
}

_RELATIVE = ("V_m", "V_th", "V_reset", "V_min")
_REL_COLUMN = {"V_m": "y3", "V_th": "v_th_rel", "V_reset": "v_reset_rel", "V_min": "v_min_rel"}


def propagators(
    tau_m: np.ndarray, tau_s: np.ndarray, c_m: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return NEST's exact-integration propagators ``(P11, P21, P22, P31, P32)`` for one channel.

    P11 = P22 = exp(−h/τ_s), P21 = h·exp(−h/τ_s). P32 (V ← I) and P31 (V ← dI) use the
    regular formulas unless they are singular; then the limits for τ_m = τ_s are used
    (P32: when the regular value is not a normal positive double; P31: when
    h ≤ 1e−7·τ_m²/``|τ_m − τ_s|``).
    """
    n = len(tau_m)
    p11 = np.exp(-h / tau_s)
    p21 = h * p11
    p31 = np.empty(n)
    p32 = np.empty(n)
    tiny = np.finfo(np.float64).tiny
    for i in range(n):
        tm, ts, c = float(tau_m[i]), float(tau_s[i]), float(c_m[i])
        e = math.exp(-h / ts)
        if tm == ts:
            beta = math.inf
            inv_beta = 0.0
        else:
            beta = ts * tm / (tm - ts)
            inv_beta = (tm - ts) / (ts * tm)
        gamma = beta / c
        m = nest_expm1(h * inv_beta)
        with np.errstate(all="ignore"):
            reg32 = gamma * e * m if math.isfinite(beta) else math.nan
        if math.isfinite(reg32) and reg32 >= tiny:
            p32[i] = reg32
        else:
            p32[i] = h / c * math.exp(-h / tm)
        h_min = 1e-7 * tm * tm / abs(tm - ts) if tm != ts else math.inf
        if h > h_min:
            p31[i] = gamma * e * (beta * m - h)
        else:
            p31[i] = h * h / (2.0 * c) * math.exp(-h / tm)
    return p11, p21, p11.copy(), p31, p32


class IafPscAlpha(NeuronKind):
    """Storage and semantics of ``iaf_psc_alpha`` nodes."""

    nest_name = "iaf_psc_alpha"
    kind = kinds.IAF_PSC_ALPHA
    element_type = "neuron"
    params: ClassVar[dict[str, Param]] = PARAMS
    recordables = ("V_m", "I_syn_ex", "I_syn_in")
    prepare_derived = ("propagators", "refractory_counts")
    translated = frozenset((*_RELATIVE, "I_syn_ex", "I_syn_in", "t_spike"))
    packed_columns = (
        "y3", "i_ex", "di_ex", "i_in", "di_in", "y0", "v_th_rel", "v_reset_rel", "v_min_rel",
        "I_e", "E_L",
    )
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {
        "y3": (np.float64, 0.0),
        "v_th_rel": (np.float64, 15.0),
        "v_reset_rel": (np.float64, 0.0),
        "v_min_rel": (np.float64, -math.inf),
        "i_ex": (np.float64, 0.0),
        "di_ex": (np.float64, 0.0),
        "i_in": (np.float64, 0.0),
        "di_in": (np.float64, 0.0),
        "y0": (np.float64, 0.0),
        "refractory_steps_left": (np.int64, 0),
        "frozen_at": (np.int64, -1),  # step at which it was frozen (-1: not since Prepare)
    }

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """V_reset must stay below V_th (absolute values after the update)."""
        v_th = self.current(idx, "V_th", new)
        v_reset = self.current(idx, "V_reset", new)
        bad = ~(v_reset < v_th)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise BadProperty(
                f"{model}: V_reset ({float(np.broadcast_to(v_reset, bad.shape)[i])} mV) must be "
                f"smaller than V_th ({float(np.broadcast_to(v_th, bad.shape)[i])} mV)."
            )

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        e_l_old = self.cols["E_L"][idx].copy()
        plain = {k: v for k, v in new.items() if k not in _RELATIVE}
        super()._store_values(idx, plain, creating)
        e_l = self.cols["E_L"][idx]
        delta = e_l - e_l_old
        for key in _RELATIVE:
            col = self.cols[_REL_COLUMN[key]]
            if key in new:
                col[idx] = new[key] - e_l
            elif not creating:
                col[idx] -= delta

    def read(self, idx: np.ndarray, key: str) -> Any:
        """User values: potentials are reported absolute (relative + E_L)."""
        if key in _REL_COLUMN:
            return self.cols[_REL_COLUMN[key]][idx] + self.cols["E_L"][idx]
        if key == "I_syn_ex":
            return self.cols["i_ex"][idx].copy()
        if key == "I_syn_in":
            return self.cols["i_in"][idx].copy()
        return super().read(idx, key)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """NEST's ``pre_run_hook``: propagators (one row per neuron) and refractory steps."""
        c = self.cols
        tau_m, c_m = c["tau_m"], c["C_m"]
        ex = propagators(tau_m, c["tau_syn_ex"], c_m, h)
        inh = propagators(tau_m, c["tau_syn_in"], c_m, h)
        columns = [
            *ex, *inh,
            -tau_m / c_m * nest_expm1_array(-h / tau_m),
            nest_expm1_array(-h / tau_m),
            math.e / c["tau_syn_ex"],
            math.e / c["tau_syn_in"],
        ]
        return {
            "propagators": np.ascontiguousarray(np.stack(columns, axis=1).reshape(self.n, 14)),
            "refractory_counts": np.array(
                [grid.duration_steps(float(t)) for t in c["t_ref"]], dtype=np.int64
            ),
        }


# column indices of the packed state matrix (IafPscAlpha.packed_columns) ...
Y3, I_EX, DI_EX, I_IN, DI_IN, Y0, V_TH, V_RESET, V_MIN, I_E, E_L = range(11)
# ... of the propagator matrix (IafPscAlpha.derive) ...
P11_EX, P21_EX, P22_EX, P31_EX, P32_EX = range(5)
P11_IN, P21_IN, P22_IN, P31_IN, P32_IN = range(5, 10)
P30, EXPM1_TAU_M, EPSC_EX, EPSC_IN = range(10, 14)
# ... and of the input ring buffer (ring, 3, n): one row per channel
BUF_EX, BUF_IN, BUF_CUR = range(3)


@nrt_free
def update(
    s: np.ndarray, p: np.ndarray, refractory_left: np.ndarray, refractory_counts: np.ndarray,
    frozen: np.ndarray, buf: np.ndarray, slot: int, spiked: np.ndarray,
) -> int:
    """Advance every ``iaf_psc_alpha`` by one step reading ring-buffer ``slot``.

    ``s`` is the packed state (n, 11), ``p`` the propagators (n, 14), ``buf`` the input ring
    buffer (ring, 3, n). Writes the local indices of the neurons that spiked into
    ``spiked`` and returns their number. Order of operations as NEST's ``iaf_psc_alpha::update``.
    A ``frozen`` neuron is skipped as in NEST: its state stays and its buffer slot is not
    read, so input arriving meanwhile adds up there and is read when the slot comes round
    after the neuron thaws.
    """
    n_spiked = 0
    for i in range(s.shape[0]):
        if frozen[i]:
            continue
        if refractory_left[i] == 0:
            y3 = (
                p[i, P30] * (s[i, Y0] + s[i, I_E])
                + p[i, P31_EX] * s[i, DI_EX]
                + p[i, P32_EX] * s[i, I_EX]
                + p[i, P31_IN] * s[i, DI_IN]
                + p[i, P32_IN] * s[i, I_IN]
                + p[i, EXPM1_TAU_M] * s[i, Y3]
                + s[i, Y3]
            )
            if y3 < s[i, V_MIN]:
                y3 = s[i, V_MIN]
            s[i, Y3] = y3
        else:
            refractory_left[i] -= 1
        s[i, I_EX] = p[i, P21_EX] * s[i, DI_EX] + p[i, P22_EX] * s[i, I_EX]
        s[i, DI_EX] = p[i, P11_EX] * s[i, DI_EX]
        s[i, DI_EX] += p[i, EPSC_EX] * buf[slot, BUF_EX, i]
        s[i, I_IN] = p[i, P21_IN] * s[i, DI_IN] + p[i, P22_IN] * s[i, I_IN]
        s[i, DI_IN] = p[i, P11_IN] * s[i, DI_IN]
        s[i, DI_IN] += p[i, EPSC_IN] * buf[slot, BUF_IN, i]
        if s[i, Y3] >= s[i, V_TH]:
            refractory_left[i] = refractory_counts[i]
            s[i, Y3] = s[i, V_RESET]
            spiked[n_spiked] = i
            n_spiked += 1
        s[i, Y0] = buf[slot, BUF_CUR, i]
        buf[slot, BUF_EX, i] = 0.0
        buf[slot, BUF_IN, i] = 0.0
        buf[slot, BUF_CUR, i] = 0.0
    return n_spiked


@nrt_free
def sample(s: np.ndarray, i: int, out: np.ndarray) -> None:
    """Write V_m, I_syn_ex, I_syn_in of neuron ``i`` into ``out[0:3]``."""
    out[0] = s[i, Y3] + s[i, E_L]
    out[1] = s[i, I_EX]
    out[2] = s[i, I_IN]
