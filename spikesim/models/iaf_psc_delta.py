"""Reimplements NEST 3.10 ``iaf_psc_delta``: leaky integrate-and-fire, delta-shaped PSCs.

Membrane: dV/dt = −(V − E_L)/τ_m + (I_e + I_0)/C_m; a spike of weight w (mV) makes V jump by
w in the step it arrives. Exact integration on the time grid. When V ≥ V_th the neuron spikes
at the end of the step, V is set to V_reset and held for t_ref (whole steps). Spikes arriving
meanwhile are lost, unless ``refractory_input``: then each is kept, decayed by
exp(−r·h/τ_m) with the r refractory steps still to go, and added when the neuron becomes
active again. V is bounded below by V_min. Potentials are stored relative to E_L, as in NEST.

With ``ignore_and_spike`` (NEST's IgnoreAndSpikeMechanism) the dynamics run as usual but the
neuron spikes only, and always, every ``ignore_and_spike_interval`` ms, the first time
``ignore_and_spike_offset`` ms after it was created or the offset was last set.

Receives: SpikeEvent (receptor 0), CurrentEvent (receptor 0). Sends: SpikeEvent.
Recordables: ``V_m`` (mV).
"""

from __future__ import annotations

import math
import sys
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.models.base import (
    IAF_MEMBRANE_PARAMS,
    NEURON_PARAMS,
    NeuronKind,
    RelativePotentials,
    check_reset_below_threshold,
    per_distinct,
)
from spikesim.params import Param, param

PARAMS: dict[str, Param] = {
    **IAF_MEMBRANE_PARAMS,
    "V_min": param(-sys.float_info.max, "mV", "Absolute lower bound of V_m"),
    "refractory_input": param(False, "", "Keep spikes arriving during the refractory period "
                              "(decayed) instead of dropping them", kind="bool"),
    "ignore_and_spike": param(False, "", "Spike at fixed intervals instead of at threshold",
                              kind="bool"),
    "ignore_and_spike_offset": param(1.0, "ms", "Time of the first forced spike after the "
                                     "offset is set", gt=0.0),
    "ignore_and_spike_interval": param(100.0, "ms", "Interval of the forced spikes", gt=0.0),
    **NEURON_PARAMS,
    "V_m": param(-70.0, "mV", "Membrane potential (state)"),
}

_REL_COLUMN = {"V_m": "y3", "V_th": "v_th_rel", "V_reset": "v_reset_rel", "V_min": "v_min_rel"}


class IafPscDelta(RelativePotentials, NeuronKind):
    """Storage and semantics of ``iaf_psc_delta`` nodes."""

    nest_name = "iaf_psc_delta"
    params: ClassVar[dict[str, Param]] = PARAMS
    recordables = ("V_m",)
    receives_current = True
    buffer_channels = 2  # BUF_SPIKES, BUF_CUR
    prepare_derived = ("propagators", "refractory_counts")
    relative: ClassVar[dict[str, str]] = _REL_COLUMN
    translated = frozenset((*_REL_COLUMN, "t_spike"))
    packed_columns = ("y3", "y0", "refr_spikes", "v_th_rel", "v_reset_rel", "v_min_rel", "I_e",
                      "E_L", "tau_m")
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {
        "y3": (np.float64, 0.0),
        "y0": (np.float64, 0.0),
        "refr_spikes": (np.float64, 0.0),
        "v_th_rel": (np.float64, 15.0),
        "v_reset_rel": (np.float64, 0.0),
        "v_min_rel": (np.float64, -sys.float_info.max),
        "refractory_steps_left": (np.int64, 0),
        "steps_until_spike": (np.int64, 0),  # ignore_and_spike: steps to the next spike
        "interval_steps": (np.int64, 0),
    }
    finite_columns = ("y3",)

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """V_reset must stay below V_th (absolute values after the update)."""
        check_reset_below_threshold(self, idx, new, model)

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        super()._store_values(idx, new, creating)
        c = self.cols
        # NEST counts the steps when the offset or interval is set (and on creation)
        for key, col in (("ignore_and_spike_offset", "steps_until_spike"),
                         ("ignore_and_spike_interval", "interval_steps")):
            if creating or key in new:
                c[col][idx] = [self.grid.duration_steps(float(t)) for t in c[key][idx]]

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """NEST's ``pre_run_hook``: P33 = exp(−h/τ_m), P30 = (1 − P33)·τ_m/C_m, and the
        refractory steps."""
        c = self.cols

        def row(tau_m: float, c_m: float) -> tuple[float, float, float]:
            p33 = math.exp(-h / tau_m)
            return p33, 1 / c_m * (1 - p33) * tau_m, h

        rows = per_distinct(row, c["tau_m"], c["C_m"])
        return {
            "propagators": np.ascontiguousarray(rows.reshape(self.n, N_PROPAGATORS)),
            "refractory_counts": per_distinct(grid.duration_steps, c["t_ref"]).astype(np.int64),
        }

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> IafDeltaArrays:
        """The arrays :func:`update` reads."""
        c = self.cols
        return IafDeltaArrays(self.gids, self.packed, derived["propagators"],
                              c["refractory_steps_left"], derived["refractory_counts"],
                              c["refractory_input"], c["ignore_and_spike"],
                              c["steps_until_spike"], c["interval_steps"], c["frozen"], buf)


MODEL = IafPscDelta
IafDeltaArrays = namedtuple(
    "IafDeltaArrays",
    ["gid", "state", "propagators", "refractory_left", "refractory_counts", "refractory_input",
     "ignore_and_spike", "steps_until_spike", "interval_steps", "frozen", "buf"],
)
# columns of the packed state, of the propagators and the ring-buffer channels (ring, 2, n)
Y3, Y0, REFR_SPIKES, V_TH, V_RESET, V_MIN, I_E, E_L, TAU_M = range(9)
P33, P30, H = range(3)
N_PROPAGATORS = 3
BUF_SPIKES, BUF_CUR = range(2)


@nrt_free
def update(a: Any, slot: int, lo: int, hi: int, part: int, out_gid: np.ndarray,
           out_mult: np.ndarray, n_out: int) -> int:
    """Advance the ``iaf_psc_delta`` neurons ``lo … hi-1`` by one step reading ring-buffer
    ``slot`` (NEST's ``iaf_psc_delta::update``); append the node ids of those that spike to
    ``out_gid``/``out_mult`` from ``n_out`` on and return the new count. Frozen neurons are
    skipped (their buffer slot waits)."""
    s, p, buf = a.state, a.propagators, a.buf
    refractory_left = a.refractory_left
    for i in range(lo, hi):
        if a.frozen[i]:
            continue
        spikes = buf[slot, BUF_SPIKES, i]
        r = refractory_left[i]
        if r == 0:
            y3 = p[i, P30] * (s[i, Y0] + s[i, I_E]) + p[i, P33] * s[i, Y3] + spikes
            if a.refractory_input[i] and s[i, REFR_SPIKES] != 0.0:
                y3 += s[i, REFR_SPIKES]
                s[i, REFR_SPIKES] = 0.0
            s[i, Y3] = s[i, V_MIN] if y3 < s[i, V_MIN] else y3
        else:
            if a.refractory_input[i]:
                s[i, REFR_SPIKES] += spikes * math.exp(-r * p[i, H] / s[i, TAU_M])
            refractory_left[i] = r - 1
        if spike_event_is_due(a, i, s[i, Y3] >= s[i, V_TH]):
            refractory_left[i] = a.refractory_counts[i]
            s[i, Y3] = s[i, V_RESET]
            out_gid[n_out] = a.gid[i]
            out_mult[n_out] = 1
            n_out += 1
        s[i, Y0] = buf[slot, BUF_CUR, i]
        buf[slot, BUF_SPIKES, i] = 0.0
        buf[slot, BUF_CUR, i] = 0.0
    return n_out


@nrt_free_inline
def spike_event_is_due(a: Any, i: int, threshold_crossed: bool) -> bool:
    """NEST's ``IgnoreAndSpikeMechanism::spike_event_is_due``: the threshold decides, or,
    with ``ignore_and_spike``, the count-down to the next forced spike."""
    if not a.ignore_and_spike[i]:
        return threshold_crossed
    a.steps_until_spike[i] -= 1
    if a.steps_until_spike[i] == 0:
        a.steps_until_spike[i] = a.interval_steps[i]
        return True
    return False


@nrt_free_inline
def receive_spike(a: Any, slot: int, li: int, weight: float, mult: int, receptor: int) -> None:
    """A spike event of total weight ``weight`` (mV, either sign)."""
    a.buf[slot, BUF_SPIKES, li] += weight


@nrt_free_inline
def receive_current(a: Any, slot: int, li: int, current: float, receptor: int) -> None:
    """A current (pA) for the step reading ``slot``."""
    a.buf[slot, BUF_CUR, li] += current


@nrt_free_inline
def sample(a: Any, li: int, out: np.ndarray) -> bool:
    """Write V_m of neuron ``li`` into ``out[0]`` (False if frozen)."""
    if a.frozen[li]:
        return False
    out[0] = a.state[li, Y3] + a.state[li, E_L]
    return True
