"""Reimplements NEST 3.10 ``stdp_dopamine_synapse``: dopamine-modulated STDP (Izhikevich
2007, Potjans et al. 2010) with NEST's delivery and trigger schedule.

Eligibility c, dopamine trace n and pre trace K+ decay with τc, τn, τ+; the weight follows
dw/dt = c(t)·(n(t) − b), clipped to [Wmin, Wmax] at the end of every integrated piece.
Post spikes arriving at the synapse add A_plus·K+ to c, pre spikes subtract
A_minus·K−(t − d) from c and add 1 to K+, each dopamine spike of the volume transmitter adds
1/τn to n. NEST's schedule is reproduced exactly (docs/engine.md, "Plastic synapses and
NEST's schedule"): pre spikes are processed at the start of the slice after their emission
(so a trigger at the slice end may already have moved the synapse past them: the
integration then runs backwards), and every
deliver_interval·min_delay the volume transmitter triggers all its synapses, even without
dopamine. Stored values: weight, c and K+ at ``t_last_update``; n at the time of the last
processed dopamine entry (the trigger time right after a trigger), so ``n`` set between runs
is the dopamine level at the end of the last run.

Common properties (``SetDefaults``/``CopyModel`` only): volume_transmitter, A_plus, A_minus,
tau_plus, tau_c, tau_n, b, Wmin, Wmax, weight_recorder.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spikesim.kernel import archiving
from spikesim.kernel.numerics import nest_expm1
from spikesim.params import Param, param

KIND = "dopa"

PARAMS: dict[str, Param] = {
    "weight": param(1.0, "pA", "Synaptic weight"),
    "delay": param(1.0, "ms", "Synaptic (dendritic) delay", gt=0.0),
    "receptor_type": param(0, "", "Receptor port of the target", kind="int", ge=0),
    "c": param(0.0, "", "Eligibility trace"),
    "n": param(0.0, "", "Dopamine trace"),
    "Kplus": param(0.0, "", "Pre-synaptic trace", ge=0.0),
}

COMMON: dict[str, Param] = {
    "A_plus": param(1.0, "", "Facilitation amplitude"),
    "A_minus": param(1.5, "", "Depression amplitude"),
    "tau_plus": param(20.0, "ms", "Time constant of the pre-synaptic trace", gt=0.0),
    "tau_c": param(1000.0, "ms", "Time constant of the eligibility trace", gt=0.0),
    "tau_n": param(200.0, "ms", "Time constant of the dopamine trace", gt=0.0),
    "b": param(0.0, "", "Dopaminergic baseline"),
    "Wmin": param(0.0, "pA", "Minimal weight"),
    "Wmax": param(200.0, "pA", "Maximal weight"),
}

COLUMNS = {"c": np.float64, "n": np.float64, "Kplus": np.float64,
           "t_last_update": np.float64, "dopa_index": np.int64}

# indices of the per-model common-property matrix (one row per synapse model id)
A_PLUS, A_MINUS, TAU_PLUS, TAU_C, TAU_N, B, W_MIN, W_MAX = range(8)


@njit(cache=True, inline="always")
def _weight_step(w: float, c0: float, n0: float, minus_dt: float, cp: np.ndarray,
                 model: int) -> float:
    """Closed-form weight change over an interval of length −minus_dt (may run backwards);
    ``cp[model]`` holds the common properties."""
    tau_c = cp[model, TAU_C]
    tau_n = cp[model, TAU_N]
    taus = (tau_c + tau_n) / (tau_c * tau_n)
    w = w - c0 * (n0 / taus * nest_expm1(taus * minus_dt)
                  - cp[model, B] * tau_c * nest_expm1(minus_dt / tau_c))
    if w < cp[model, W_MIN]:
        w = cp[model, W_MIN]
    if w > cp[model, W_MAX]:
        w = cp[model, W_MAX]
    return w


@njit(cache=True, inline="always")
def _process(j: int, t0: float, t1: float, weight: np.ndarray, c: np.ndarray,
             n: np.ndarray, idx: np.ndarray, cp: np.ndarray, model: int, dopa_t: np.ndarray,
             dopa_m: np.ndarray, v: int, n_dopa: int) -> None:
    """Bring weight and c of connection ``j`` from t0 to t1 through the dopamine entries
    ``dopa_t[v, :n_dopa]``, ``dopa_m[v, :n_dopa]`` of its transmitter ``v``."""
    eps = archiving.STDP_EPS
    tau_c = cp[model, TAU_C]
    tau_n = cp[model, TAU_N]
    i = idx[j]
    w = weight[j]
    if i + 1 < n_dopa and dopa_t[v, i + 1] <= t1 + eps:
        n0 = n[j] * math.exp((dopa_t[v, i] - t0) / tau_n)
        w = _weight_step(w, c[j], n0, t0 - dopa_t[v, i + 1], cp, model)
        n[j] = n[j] * math.exp((dopa_t[v, i] - dopa_t[v, i + 1]) / tau_n) \
            + dopa_m[v, i + 1] / tau_n
        i += 1
        while i + 1 < n_dopa and dopa_t[v, i + 1] <= t1 + eps:
            cd = c[j] * math.exp((t0 - dopa_t[v, i]) / tau_c)
            w = _weight_step(w, cd, n[j], dopa_t[v, i] - dopa_t[v, i + 1], cp, model)
            n[j] = (n[j] * math.exp((dopa_t[v, i] - dopa_t[v, i + 1]) / tau_n)
                    + dopa_m[v, i + 1] / tau_n)
            i += 1
        cd = c[j] * math.exp((t0 - dopa_t[v, i]) / tau_c)
        w = _weight_step(w, cd, n[j], dopa_t[v, i] - t1, cp, model)
    else:
        n0 = n[j] * math.exp((dopa_t[v, i] - t0) / tau_n)
        w = _weight_step(w, c[j], n0, t0 - t1, cp, model)
    c[j] = c[j] * math.exp((t0 - t1) / tau_c)
    weight[j] = w
    idx[j] = i


@njit(cache=True, inline="always")
def _facilitate_through(j: int, t_end: float, d_ms: float, post: int, strict: bool,
                        weight: np.ndarray, c: np.ndarray, n: np.ndarray, kplus: np.ndarray,
                        t_last: np.ndarray, idx: np.ndarray, cp: np.ndarray, model: int,
                        dopa_t: np.ndarray, dopa_m: np.ndarray, v: int, n_dopa: int,
                        ht: np.ndarray, hm: np.ndarray, hcount: np.ndarray) -> float:
    """Process every post spike t_p in (t_last − d, t_end − d]; return the time reached."""
    eps = archiving.STDP_EPS
    t0 = t_last[j]
    i = archiving.window_start(ht, hcount, post, t_last[j] - d_ms)
    while i < hcount[post] and ht[post, i] < t_end - d_ms + eps:
        t_arrive = ht[post, i] + d_ms
        _process(j, t0, t_arrive, weight, c, n, idx, cp, model, dopa_t, dopa_m, v, n_dopa)
        t0 = t_arrive
        if not strict or t_end - ht[post, i] > eps:
            inc = cp[model, A_PLUS] * kplus[j] * math.exp((t_last[j] - t0) / cp[model, TAU_PLUS])
            for _ in range(hm[post, i]):
                c[j] += inc
        i += 1
    return t0


@njit(cache=True, inline="always")
def send(j: int, t_spike: float, d_ms: float, post: int, weight: np.ndarray, c: np.ndarray,
         n: np.ndarray, kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray,
         cp: np.ndarray, model: int, dopa_t: np.ndarray, dopa_m: np.ndarray, v: int,
         n_dopa: int, ht: np.ndarray, hk: np.ndarray, hm: np.ndarray, hcount: np.ndarray,
         tau_minus: np.ndarray) -> float:
    """Deliver one pre spike at ``t_spike`` (ms) through connection ``j`` of synapse model
    ``model`` and transmitter ``v``; return the weight."""
    t0 = _facilitate_through(j, t_spike, d_ms, post, True, weight, c, n, kplus, t_last, idx,
                             cp, model, dopa_t, dopa_m, v, n_dopa, ht, hm, hcount)
    _process(j, t0, t_spike, weight, c, n, idx, cp, model, dopa_t, dopa_m, v, n_dopa)
    c[j] -= cp[model, A_MINUS] * archiving.k_minus_before(ht, hk, hcount, tau_minus, post,
                                                         t_spike - d_ms)
    kplus[j] = kplus[j] * math.exp((t_last[j] - t_spike) / cp[model, TAU_PLUS]) + 1.0
    t_last[j] = t_spike
    return weight[j]


@njit(cache=True)
def trigger(j: int, t_trig: float, d_ms: float, post: int, weight: np.ndarray, c: np.ndarray,
            n: np.ndarray, kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray,
            cp: np.ndarray, model: int, dopa_t: np.ndarray, dopa_m: np.ndarray, v: int,
            n_dopa: int, ht: np.ndarray, hm: np.ndarray, hcount: np.ndarray) -> None:
    """The volume transmitter's periodic update of connection ``j`` at ``t_trig`` (ms)."""
    t0 = _facilitate_through(j, t_trig, d_ms, post, False, weight, c, n, kplus, t_last, idx,
                             cp, model, dopa_t, dopa_m, v, n_dopa, ht, hm, hcount)
    _process(j, t0, t_trig, weight, c, n, idx, cp, model, dopa_t, dopa_m, v, n_dopa)
    n[j] = n[j] * math.exp((dopa_t[v, idx[j]] - t_trig) / cp[model, TAU_N])
    kplus[j] = kplus[j] * math.exp((t_last[j] - t_trig) / cp[model, TAU_PLUS])
    t_last[j] = t_trig
    idx[j] = 0


@njit(cache=True)
def trigger_all(rows: np.ndarray, t_trig: float, tics: int, ms_per_tic: float,
                tgt: np.ndarray, delay: np.ndarray, synapse_id: np.ndarray,
                common: np.ndarray, weight: np.ndarray, c: np.ndarray, n: np.ndarray,
                kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray, dopa_t: np.ndarray,
                dopa_m: np.ndarray, v: int, n_dopa: int, ht: np.ndarray, hm: np.ndarray,
                hcount: np.ndarray, scratch: np.ndarray, mult: np.ndarray) -> None:
    """:func:`trigger` for all connection ``rows`` of transmitter ``v`` at ``t_trig`` (ms).

    Connections that have no dopamine entry to process share their decay factors: for
    consecutive rows with the same target, delay, model and last update time the pieces
    (post spikes in the window, the decay factors of every piece) are computed once as a
    "plan" and applied to each row with the very same expressions as :func:`trigger`.
    ``rows`` should be sorted by target so that such rows follow each other. ``scratch``
    (5, history capacity + 1) and ``mult`` (history capacity + 1) hold the plan.
    """
    eps = archiving.STDP_EPS
    f_n0, e_w, e_b, f_c, f_fac = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4]
    n_pieces = 0
    f_n = f_k = taus = 0.0
    key_post = -1
    key_delay = -1
    key_model = -1
    key_t0 = np.nan
    key_anchor = np.nan
    for q in range(rows.shape[0]):
        j = rows[q]
        post = tgt[j]
        d_ms = delay[j] * tics * ms_per_tic
        t0 = t_last[j]
        i = idx[j]
        model = synapse_id[j]
        # a dopamine entry would be reached inside one of the pieces: general path
        if i + 1 < n_dopa and dopa_t[v, i + 1] <= t_trig + eps:
            trigger(j, t_trig, d_ms, post, weight, c, n, kplus, t_last, idx, common, model,
                    dopa_t, dopa_m, v, n_dopa, ht, hm, hcount)
            continue
        tau_c = common[model, TAU_C]
        tau_n = common[model, TAU_N]
        tau_plus = common[model, TAU_PLUS]
        if not (post == key_post and delay[j] == key_delay and model == key_model
                and t0 == key_t0 and dopa_t[v, i] == key_anchor):
            key_post, key_delay, key_model, key_t0, key_anchor = (post, delay[j], model, t0,
                                                                   dopa_t[v, i])
            first = archiving.window_start(ht, hcount, post, t0 - d_ms)
            last = first
            while last < hcount[post] and ht[post, last] < t_trig - d_ms + eps:
                last += 1
            taus = (tau_c + tau_n) / (tau_c * tau_n)
            start = t0
            n_pieces = 0
            for e in range(first, last + 1):
                end = ht[post, e] + d_ms if e < last else t_trig
                minus_dt = start - end
                f_n0[n_pieces] = math.exp((dopa_t[v, i] - start) / tau_n)
                e_w[n_pieces] = nest_expm1(taus * minus_dt)
                e_b[n_pieces] = nest_expm1(minus_dt / tau_c)
                f_c[n_pieces] = math.exp((start - end) / tau_c)
                if e < last:
                    f_fac[n_pieces] = math.exp((t0 - end) / tau_plus)
                    mult[n_pieces] = hm[post, e]
                n_pieces += 1
                start = end
            f_n = math.exp((dopa_t[v, i] - t_trig) / tau_n)
            f_k = math.exp((t0 - t_trig) / tau_plus)
        b = common[model, B]
        w_min = common[model, W_MIN]
        w_max = common[model, W_MAX]
        a_plus = common[model, A_PLUS]
        w = weight[j]
        cj = c[j]
        for p in range(n_pieces):
            n0 = n[j] * f_n0[p]
            w = w - cj * (n0 / taus * e_w[p] - b * tau_c * e_b[p])
            if w < w_min:
                w = w_min
            if w > w_max:
                w = w_max
            cj = cj * f_c[p]
            if p < n_pieces - 1:
                inc = a_plus * kplus[j] * f_fac[p]
                for _ in range(mult[p]):
                    cj += inc
        weight[j] = w
        c[j] = cj
        n[j] = n[j] * f_n
        kplus[j] = kplus[j] * f_k
        t_last[j] = t_trig
        idx[j] = 0
