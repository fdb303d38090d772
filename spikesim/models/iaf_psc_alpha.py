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
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.kernel.numerics import nest_expm1_array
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
    "tau_syn_ex": param(2.0, "ms", "Rise time of the excitatory alpha PSC", gt=0.0),
    "tau_syn_in": param(2.0, "ms", "Rise time of the inhibitory alpha PSC", gt=0.0),
    "V_min": param(-math.inf, "mV", "Absolute lower bound of V_m"),
    **NEURON_PARAMS,
    "V_m": param(-70.0, "mV", "Membrane potential (state)"),
    "I_syn_ex": param(0.0, "pA", "Excitatory synaptic current (state)", readonly=True),
    "I_syn_in": param(0.0, "pA", "Inhibitory synaptic current (state)", readonly=True),
}

_REL_COLUMN = {"V_m": "y3", "V_th": "v_th_rel", "V_reset": "v_reset_rel", "V_min": "v_min_rel"}


def propagators(
    tau_m: np.ndarray, tau_s: np.ndarray, c_m: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return NEST's exact-integration propagators ``(P11, P21, P22, P31, P32)`` for one channel.

    P11 = P22 = exp(−h/τ_s), P21 = h·exp(−h/τ_s); P31 (V ← dI) and P32 (V ← I) as NEST's
    ``IAFPropagatorAlpha`` (:mod:`spikesim.models.iaf_propagator`), with its limits where the
    regular formulas are singular (τ_m ≈ τ_s). ``math.exp`` is the C library's, as NEST's.
    """
    rows = per_distinct(
        lambda ts, tm, c: (math.exp(-h / ts), *IafPropagator(ts, tm, c).alpha(h)),
        tau_s, tau_m, c_m).reshape(-1, 3)
    p11 = np.ascontiguousarray(rows[:, 0])
    return p11, h * p11, p11.copy(), np.ascontiguousarray(rows[:, 1]), \
        np.ascontiguousarray(rows[:, 2])


class IafPscAlpha(RelativePotentials, NeuronKind):
    """Storage and semantics of ``iaf_psc_alpha`` nodes."""

    nest_name = "iaf_psc_alpha"
    params: ClassVar[dict[str, Param]] = PARAMS
    recordables = ("V_m", "I_syn_ex", "I_syn_in")
    receives_current = True
    buffer_channels = 3  # BUF_EX, BUF_IN, BUF_CUR
    prepare_derived = ("propagators", "refractory_counts")
    relative: ClassVar[dict[str, str]] = _REL_COLUMN
    translated = frozenset((*_REL_COLUMN, "I_syn_ex", "I_syn_in", "t_spike"))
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
    }

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """V_reset must stay below V_th (absolute values after the update)."""
        check_reset_below_threshold(self, idx, new, model)

    def read(self, idx: np.ndarray, key: str) -> Any:
        """The synaptic currents from their state columns; potentials via the mixin."""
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
            "refractory_counts": per_distinct(grid.duration_steps, c["t_ref"]).astype(np.int64),
        }

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> IafArrays:
        """The arrays :func:`update` reads."""
        return IafArrays(self.gids, self.packed, derived["propagators"],
                         self.cols["refractory_steps_left"], derived["refractory_counts"],
                         self.cols["frozen"], buf)

    def non_finite(self) -> np.ndarray:
        """Neurons with a non-finite V_m, I_syn_ex or I_syn_in. The usual case (all finite)
        is one sum over the packed columns y3 … i_in: it is finite unless a value is not (or
        the sum overflows: then the columns are checked one by one)."""
        if math.isfinite(self.packed[:, Y3:I_IN + 1].sum()):
            return np.zeros(0, np.int64)
        c = self.cols
        return np.flatnonzero(~(np.isfinite(c["y3"]) & np.isfinite(c["i_ex"])
                                & np.isfinite(c["i_in"])))


MODEL = IafPscAlpha
#: what the loop passes to the kernels below
IafArrays = namedtuple(
    "IafArrays",
    ["gid", "state", "propagators", "refractory_left", "refractory_counts", "frozen", "buf"],
)


# column indices of the packed state matrix (IafPscAlpha.packed_columns) ...
Y3, I_EX, DI_EX, I_IN, DI_IN, Y0, V_TH, V_RESET, V_MIN, I_E, E_L = range(11)
# ... of the propagator matrix (IafPscAlpha.derive) ...
P11_EX, P21_EX, P22_EX, P31_EX, P32_EX = range(5)
P11_IN, P21_IN, P22_IN, P31_IN, P32_IN = range(5, 10)
P30, EXPM1_TAU_M, EPSC_EX, EPSC_IN = range(10, 14)
# ... and of the input ring buffer (ring, 3, n): one row per channel
BUF_EX, BUF_IN, BUF_CUR = range(3)


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """Advance the ``iaf_psc_alpha`` neurons ``lo … hi-1`` by one step (ring slot ``slot``).

    ``a.state`` is the packed state (n, 11), ``a.propagators`` (n, 14), ``a.buf`` the input
    ring buffer (ring, 3, n). Appends the node ids of the neurons that spiked (multiplicity
    1) to ``out_gid``/``out_mult`` from ``n_out`` on and returns the new count. Order of
    operations as NEST's ``iaf_psc_alpha::update``. A ``frozen`` neuron is skipped as in
    NEST: its state stays and its buffer slot is not read, so input arriving meanwhile adds
    up there and is read when the slot comes round after the neuron thaws.
    """
    s, p, buf = a.state, a.propagators, a.buf
    refractory_left = a.refractory_left
    for i in range(lo, hi):
        if a.frozen[i]:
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
            refractory_left[i] = a.refractory_counts[i]
            s[i, Y3] = s[i, V_RESET]
            out_gid[n_out] = a.gid[i]
            out_mult[n_out] = 1
            n_out += 1
        s[i, Y0] = buf[slot, BUF_CUR, i]
        buf[slot, BUF_EX, i] = 0.0
        buf[slot, BUF_IN, i] = 0.0
        buf[slot, BUF_CUR, i] = 0.0
    return n_out


@nrt_free_inline
def receive_spike(a: Any, slot: int, li: int, weight: float, mult: int, receptor: int) -> None:
    """A spike event of total weight ``weight`` (pA): excitatory channel if positive."""
    a.buf[slot, BUF_EX if weight > 0.0 else BUF_IN, li] += weight


@nrt_free_inline
def receive_current(a: Any, slot: int, li: int, current: float, receptor: int) -> None:
    """A current (pA) for the step reading ``slot``."""
    a.buf[slot, BUF_CUR, li] += current


@nrt_free_inline
def sample(a: Any, li: int, out: np.ndarray) -> bool:
    """Write V_m, I_syn_ex, I_syn_in of neuron ``li`` into ``out[0:3]`` (False if frozen:
    a frozen neuron is not updated, so it logs nothing)."""
    if a.frozen[li]:
        return False
    s = a.state
    out[0] = s[li, Y3] + s[li, E_L]
    out[1] = s[li, I_EX]
    out[2] = s[li, I_IN]
    return True
