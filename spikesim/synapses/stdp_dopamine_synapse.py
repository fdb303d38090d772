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

Speed: every exponential of the model is a function of a time difference d between two
events (spikes, dopamine entries, triggers), and on the time grid few differences occur (the
grid steps within a trigger interval, each in a few roundings). The five factors of a d
(:data:`E_W` … :data:`F_N`) are kept in a small memo per synapse model, made by the very
expressions NEST evaluates, so the results are the same to the bit; a send of the R-STDP
controller's workload then computes about one exponential instead of seven. A trigger
computes the factors once per target for all connections it finds in the same state
(:func:`trigger_all`).

Compile time: :func:`send` is inlined into every assembled loop that has this synapse, and
Numba inlines ``inline="always"`` callees at the IR level, one call site at a time; with
:func:`_memo` and :func:`_weight_step` (about 30 call sites under :func:`send`) inlined too, a
network with this synapse took 4-6 minutes to compile on a cold cache (2 cores), so those two
are ordinary compiled functions (about 20 s). :func:`_memo` holds only the lookup, which LLVM
inlines into its callers (a miss calls :func:`_memo_fill`): a compiled call of it, with its
three arrays passed field by field, was a tenth of the R-STDP controller's control step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spikesim.kernel import archiving
from spikesim.kernel.jit import nrt_free
from spikesim.kernel.numerics import hash_slot, nest_expm1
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


#: log2 of the entries of the memo of decay factors per synapse model
MEMO_BITS = 8
#: entries of the memo of decay factors per synapse model
MEMO_LEN = 1 << MEMO_BITS
#: what the memo holds per time difference d (ms): the factors of :func:`_weight_step`,
#: the decay of c, K+ and n over d
E_W, E_B, F_C, F_PLUS, F_N = range(5)


def new_memo(n_models: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty memo (keys NaN: no entry) for ``n_models`` synapse model ids."""
    return np.full((n_models, MEMO_LEN), np.nan), np.zeros((n_models, MEMO_LEN, 5))


@nrt_free
def _memo(mk: np.ndarray, mv: np.ndarray, cp: np.ndarray, model: int, d: float) -> int:
    """Slot of ``mv[model]`` that holds the factors of the time difference ``d`` (made by
    :func:`_memo_fill` on a miss). In a simulation on the time grid few differences occur
    (those of the grid steps in a trigger interval, each in a few roundings), so most are
    hits: this part is small enough for LLVM to inline it into its callers."""
    slot = hash_slot(d, MEMO_BITS)
    if mk[model, slot] != d:
        _memo_fill(mk, mv, cp, model, slot, d)
    return slot


@nrt_free
def _memo_fill(mk: np.ndarray, mv: np.ndarray, cp: np.ndarray, model: int, slot: int,
               d: float) -> None:
    """Compute the factors of ``d`` into ``mv[model, slot]``, by the same expressions as
    without the memo, so the results do not change."""
    tau_c = cp[model, TAU_C]
    tau_n = cp[model, TAU_N]
    taus = (tau_c + tau_n) / (tau_c * tau_n)
    mv[model, slot, E_W] = nest_expm1(taus * d)
    mv[model, slot, E_B] = nest_expm1(d / tau_c)
    mv[model, slot, F_C] = math.exp(d / tau_c)
    mv[model, slot, F_PLUS] = math.exp(d / cp[model, TAU_PLUS])
    mv[model, slot, F_N] = math.exp(d / tau_n)
    mk[model, slot] = d


@nrt_free
def _weight_step(w: float, c0: float, n0: float, e: np.ndarray, cp: np.ndarray,
                 model: int) -> float:
    """Closed-form weight change over an interval of length −d (may run backwards), from the
    memo entry ``e`` of d; ``cp[model]`` holds the common properties."""
    tau_c = cp[model, TAU_C]
    tau_n = cp[model, TAU_N]
    taus = (tau_c + tau_n) / (tau_c * tau_n)
    w = w - c0 * (n0 / taus * e[E_W] - cp[model, B] * tau_c * e[E_B])
    if w < cp[model, W_MIN]:
        w = cp[model, W_MIN]
    if w > cp[model, W_MAX]:
        w = cp[model, W_MAX]
    return w


@njit(cache=True, inline="always")
def _process(j: int, t0: float, t1: float, weight: np.ndarray, c: np.ndarray,
             n: np.ndarray, idx: np.ndarray, cp: np.ndarray, model: int, dopa_t: np.ndarray,
             dopa_m: np.ndarray, v: int, n_dopa: int, mk: np.ndarray, mv: np.ndarray) -> None:
    """Bring weight and c of connection ``j`` from t0 to t1 through the dopamine entries
    ``dopa_t[v, :n_dopa]``, ``dopa_m[v, :n_dopa]`` of its transmitter ``v``."""
    eps = archiving.STDP_EPS
    tau_n = cp[model, TAU_N]
    memo = mv[model]
    i = idx[j]
    w = weight[j]
    if i + 1 < n_dopa and dopa_t[v, i + 1] <= t1 + eps:
        n0 = n[j] * memo[_memo(mk, mv, cp, model, dopa_t[v, i] - t0), F_N]
        w = _weight_step(w, c[j], n0, memo[_memo(mk, mv, cp, model, t0 - dopa_t[v, i + 1])],
                         cp, model)
        e = memo[_memo(mk, mv, cp, model, dopa_t[v, i] - dopa_t[v, i + 1])]
        n[j] = n[j] * e[F_N] + dopa_m[v, i + 1] / tau_n
        i += 1
        while i + 1 < n_dopa and dopa_t[v, i + 1] <= t1 + eps:
            cd = c[j] * memo[_memo(mk, mv, cp, model, t0 - dopa_t[v, i]), F_C]
            e = memo[_memo(mk, mv, cp, model, dopa_t[v, i] - dopa_t[v, i + 1])]
            w = _weight_step(w, cd, n[j], e, cp, model)
            n[j] = n[j] * e[F_N] + dopa_m[v, i + 1] / tau_n
            i += 1
        cd = c[j] * memo[_memo(mk, mv, cp, model, t0 - dopa_t[v, i]), F_C]
        w = _weight_step(w, cd, n[j], memo[_memo(mk, mv, cp, model, dopa_t[v, i] - t1)], cp,
                         model)
        e = memo[_memo(mk, mv, cp, model, t0 - t1)]
    else:
        n0 = n[j] * memo[_memo(mk, mv, cp, model, dopa_t[v, i] - t0), F_N]
        e = memo[_memo(mk, mv, cp, model, t0 - t1)]
        w = _weight_step(w, c[j], n0, e, cp, model)
    c[j] = c[j] * e[F_C]
    weight[j] = w
    idx[j] = i


@njit(cache=True, inline="always")
def _facilitate_through(j: int, first: int, t_end: float, d_ms: float, post: int,
                        strict: bool, weight: np.ndarray, c: np.ndarray, n: np.ndarray,
                        kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray, cp: np.ndarray,
                        model: int, dopa_t: np.ndarray, dopa_m: np.ndarray, v: int,
                        n_dopa: int, ht: np.ndarray, hm: np.ndarray, hcount: np.ndarray,
                        mk: np.ndarray, mv: np.ndarray) -> float:
    """Process every post spike t_p in (t_last − d, t_end − d], the first of which is entry
    ``first`` of the history row (``archiving.window_start`` of t_last − d); return the
    time reached."""
    eps = archiving.STDP_EPS
    t0 = t_last[j]
    i = first
    while i < hcount[post] and ht[post, i] < t_end - d_ms + eps:
        t_arrive = ht[post, i] + d_ms
        _process(j, t0, t_arrive, weight, c, n, idx, cp, model, dopa_t, dopa_m, v, n_dopa, mk,
                 mv)
        t0 = t_arrive
        if not strict or t_end - ht[post, i] > eps:
            inc = cp[model, A_PLUS] * kplus[j] * mv[model, _memo(mk, mv, cp, model,
                                                                 t_last[j] - t0), F_PLUS]
            for _ in range(hm[post, i]):
                c[j] += inc
        i += 1
    return t0


@njit(cache=True, inline="always")
def send(j: int, t_spike: float, d_ms: float, post: int, weight: np.ndarray, c: np.ndarray,
         n: np.ndarray, kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray,
         cp: np.ndarray, model: int, dopa_t: np.ndarray, dopa_m: np.ndarray, v: int,
         n_dopa: int, hist: archiving.History, mk: np.ndarray, mv: np.ndarray,
         memo: np.ndarray) -> float:
    """Deliver one pre spike at ``t_spike`` (ms) through connection ``j`` of synapse model
    ``model`` and transmitter ``v``; return the weight. ``hist``: the spike histories;
    ``mk``, ``mv``: the memo of decay factors (:func:`new_memo`); ``memo``: an exponential
    memo (K−, :func:`~spikesim.kernel.numerics.memo_exp`)."""
    first = archiving.window_start_in(hist, post, t_last[j] - d_ms)
    t0 = _facilitate_through(j, first, t_spike, d_ms, post, True, weight, c, n, kplus, t_last,
                             idx, cp, model, dopa_t, dopa_m, v, n_dopa, hist.t, hist.m,
                             hist.count, mk, mv)
    _process(j, t0, t_spike, weight, c, n, idx, cp, model, dopa_t, dopa_m, v, n_dopa, mk, mv)
    c[j] -= cp[model, A_MINUS] * archiving.k_minus_in(hist, post, t_spike - d_ms, memo)
    kplus[j] = kplus[j] * mv[model, _memo(mk, mv, cp, model, t_last[j] - t_spike), F_PLUS] \
        + 1.0
    t_last[j] = t_spike
    return weight[j]


@nrt_free
def trigger(j: int, t_trig: float, d_ms: float, post: int, weight: np.ndarray, c: np.ndarray,
            n: np.ndarray, kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray,
            cp: np.ndarray, model: int, dopa_t: np.ndarray, dopa_m: np.ndarray, v: int,
            n_dopa: int, ht: np.ndarray, hm: np.ndarray, hcount: np.ndarray, mk: np.ndarray,
            mv: np.ndarray) -> None:
    """The volume transmitter's periodic update of connection ``j`` at ``t_trig`` (ms)."""
    first = archiving.window_start(ht, hcount, post, t_last[j] - d_ms)
    t0 = _facilitate_through(j, first, t_trig, d_ms, post, False, weight, c, n, kplus, t_last,
                             idx, cp, model, dopa_t, dopa_m, v, n_dopa, ht, hm, hcount, mk, mv)
    _process(j, t0, t_trig, weight, c, n, idx, cp, model, dopa_t, dopa_m, v, n_dopa, mk, mv)
    n[j] = n[j] * mv[model, _memo(mk, mv, cp, model, dopa_t[v, idx[j]] - t_trig), F_N]
    kplus[j] = kplus[j] * mv[model, _memo(mk, mv, cp, model, t_last[j] - t_trig), F_PLUS]
    t_last[j] = t_trig
    idx[j] = 0


@njit(cache=True, inline="always")
def _plan(t0: float, anchor: float, t_trig: float, d_ms: float, post: int, model: int,
          common: np.ndarray, ht: np.ndarray, hm: np.ndarray, hcount: np.ndarray,
          scratch: np.ndarray, mult: np.ndarray, mk: np.ndarray, mv: np.ndarray) -> int:
    """The pieces of a trigger at ``t_trig`` (ms) for connections last updated at ``t0``,
    whose dopamine trace was last stored at ``anchor``, of delay ``d_ms`` onto ``post``: one
    piece per post spike in the window and the last one up to ``t_trig``. Writes into
    ``scratch`` (n decay to the piece start, the two weight factors and the c decay of each
    piece, the K+ decay to its end) and ``mult`` (the post spike's multiplicity); returns
    the number of pieces."""
    eps = archiving.STDP_EPS
    f_n0, e_w, e_b, f_c, f_fac = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4]
    first = archiving.window_start(ht, hcount, post, t0 - d_ms)
    last = first
    while last < hcount[post] and ht[post, last] < t_trig - d_ms + eps:
        last += 1
    start = t0
    n_pieces = 0
    memo = mv[model]
    for e in range(first, last + 1):
        end = ht[post, e] + d_ms if e < last else t_trig
        f_n0[n_pieces] = memo[_memo(mk, mv, common, model, anchor - start), F_N]
        piece = memo[_memo(mk, mv, common, model, start - end)]
        e_w[n_pieces] = piece[E_W]
        e_b[n_pieces] = piece[E_B]
        f_c[n_pieces] = piece[F_C]
        if e < last:
            f_fac[n_pieces] = memo[_memo(mk, mv, common, model, t0 - end), F_PLUS]
            mult[n_pieces] = hm[post, e]
        n_pieces += 1
        start = end
    return n_pieces


@njit(cache=True, inline="always")
def _apply_plan(j: int, n_pieces: int, t_trig: float, f_n: float, f_k: float, taus: float,
                tau_c: float, b: float, w_min: float, w_max: float, a_plus: float,
                weight: np.ndarray, c: np.ndarray, n: np.ndarray, kplus: np.ndarray,
                t_last: np.ndarray, scratch: np.ndarray, mult: np.ndarray) -> None:
    """Bring connection ``j`` to ``t_trig`` (ms) through the pieces of :func:`_plan`, by the
    expressions of :func:`trigger`; ``f_n``, ``f_k``: the decay of n and K+ to t_trig; the
    rest: the synapse model's constants (``taus`` = 1/τc + 1/τn)."""
    f_n0, e_w, e_b, f_c, f_fac = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4]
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


@nrt_free
def _trigger_rows(rows: np.ndarray, t_trig: float, tics: int, ms_per_tic: float,
                  tgt: np.ndarray, delay: np.ndarray, synapse_id: np.ndarray,
                  common: np.ndarray, weight: np.ndarray, c: np.ndarray, n: np.ndarray,
                  kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray, dopa_t: np.ndarray,
                  dopa_m: np.ndarray, v: int, n_dopa: int, ht: np.ndarray, hm: np.ndarray,
                  hcount: np.ndarray, scratch: np.ndarray, mult: np.ndarray, mk: np.ndarray,
                  mv: np.ndarray) -> None:
    """:func:`trigger` for the connection ``rows`` of transmitter ``v`` at ``t_trig`` (ms),
    in any state. Consecutive rows with the same target, delay, model, last update time and
    dopamine anchor share one :func:`_plan`; a row with a dopamine entry to process takes
    the general path."""
    eps = archiving.STDP_EPS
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
                    dopa_t, dopa_m, v, n_dopa, ht, hm, hcount, mk, mv)
            continue
        if not (post == key_post and delay[j] == key_delay and model == key_model
                and t0 == key_t0 and dopa_t[v, i] == key_anchor):
            key_post, key_delay, key_model, key_t0, key_anchor = (post, delay[j], model, t0,
                                                                   dopa_t[v, i])
            n_pieces = _plan(t0, dopa_t[v, i], t_trig, d_ms, post, model, common, ht, hm,
                             hcount, scratch, mult, mk, mv)
            f_n = mv[model, _memo(mk, mv, common, model, dopa_t[v, i] - t_trig), F_N]
            f_k = mv[model, _memo(mk, mv, common, model, t0 - t_trig), F_PLUS]
            taus = (common[model, TAU_C] + common[model, TAU_N]) / (common[model, TAU_C]
                                                                    * common[model, TAU_N])
        _apply_plan(j, n_pieces, t_trig, f_n, f_k, taus, common[model, TAU_C],
                    common[model, B], common[model, W_MIN], common[model, W_MAX],
                    common[model, A_PLUS], weight, c, n, kplus, t_last, scratch, mult)
        idx[j] = 0


@njit(cache=True, inline="always")
def _in_group_state(j: int, t_prev: float, group_delay: int, model: int, t_last: np.ndarray,
                    idx: np.ndarray, delay: np.ndarray, synapse_id: np.ndarray) -> bool:
    """Connection ``j`` was last updated at the previous trigger ``t_prev`` (ms), has
    processed no dopamine entry since, and has the group's delay (steps) and model."""
    return (t_last[j] == t_prev and idx[j] == 0 and delay[j] == group_delay
            and synapse_id[j] == model)


@nrt_free
def trigger_all(rows: np.ndarray, t_trig: float, tics: int, ms_per_tic: float,
                tgt: np.ndarray, delay: np.ndarray, synapse_id: np.ndarray,
                common: np.ndarray, weight: np.ndarray, c: np.ndarray, n: np.ndarray,
                kplus: np.ndarray, t_last: np.ndarray, idx: np.ndarray, dopa_t: np.ndarray,
                dopa_m: np.ndarray, v: int, n_dopa: int, ht: np.ndarray, hm: np.ndarray,
                hcount: np.ndarray, scratch: np.ndarray, mult: np.ndarray, mk: np.ndarray,
                mv: np.ndarray, others: np.ndarray) -> None:
    """:func:`trigger` for all connection ``rows`` of transmitter ``v`` at ``t_trig`` (ms),
    with NEST's results to the bit.

    ``rows`` are sorted by target. Most connections were last updated at the previous
    trigger (``dopa_t[v, 0]``) and have no dopamine entry to process: per target, one plan
    of decay factors serves those with the delay and model of the target's first row; with
    no post spike in the window (one piece) it is applied with scalar factors. The other
    rows are collected in ``others`` (at least len(rows) integers) and go through
    :func:`_trigger_rows`, as do all rows when a dopamine entry falls before ``t_trig``.
    ``scratch`` (5, history capacity + 1) and ``mult`` (history capacity + 1) hold a plan.
    """
    eps = archiving.STDP_EPS
    t_prev = dopa_t[v, 0]
    if n_dopa > 1 and dopa_t[v, 1] <= t_trig + eps:
        _trigger_rows(rows, t_trig, tics, ms_per_tic, tgt, delay, synapse_id, common, weight, c,
                      n, kplus, t_last, idx, dopa_t, dopa_m, v, n_dopa, ht, hm, hcount, scratch,
                      mult, mk, mv)
        return
    n_rows = rows.shape[0]
    n_others = 0
    q = 0
    while q < n_rows:  # one target per pass
        j = rows[q]
        post = tgt[j]
        group_delay = delay[j]
        model = synapse_id[j]
        slot = _memo(mk, mv, common, model, t_prev - t_trig)
        f_n = mv[model, slot, F_N]
        f_k = mv[model, slot, F_PLUS]
        n_pieces = _plan(t_prev, t_prev, t_trig, group_delay * tics * ms_per_tic, post, model,
                         common, ht, hm, hcount, scratch, mult, mk, mv)
        tau_c = common[model, TAU_C]
        tau_n = common[model, TAU_N]
        taus = (tau_c + tau_n) / (tau_c * tau_n)
        b = common[model, B]
        w_min = common[model, W_MIN]
        w_max = common[model, W_MAX]
        if n_pieces > 1:  # post spikes in the window
            a_plus = common[model, A_PLUS]
            while q < n_rows:
                j = rows[q]
                if tgt[j] != post:
                    break
                if _in_group_state(j, t_prev, group_delay, model, t_last, idx, delay,
                                   synapse_id):
                    _apply_plan(j, n_pieces, t_trig, f_n, f_k, taus, tau_c, b, w_min, w_max,
                                a_plus, weight, c, n, kplus, t_last, scratch, mult)
                else:
                    others[n_others] = j
                    n_others += 1
                q += 1
            continue
        f_n0, e_w, e_b, f_c = scratch[0, 0], scratch[1, 0], scratch[2, 0], scratch[3, 0]
        while q < n_rows:
            j = rows[q]
            if tgt[j] != post:
                break
            if _in_group_state(j, t_prev, group_delay, model, t_last, idx, delay, synapse_id):
                w = weight[j] - c[j] * (n[j] * f_n0 / taus * e_w - b * tau_c * e_b)
                if w < w_min:
                    w = w_min
                if w > w_max:
                    w = w_max
                weight[j] = w
                c[j] = c[j] * f_c
                n[j] = n[j] * f_n
                kplus[j] = kplus[j] * f_k
                t_last[j] = t_trig
            else:
                others[n_others] = j
                n_others += 1
            q += 1
    _trigger_rows(others[:n_others], t_trig, tics, ms_per_tic, tgt, delay, synapse_id, common,
                  weight, c, n, kplus, t_last, idx, dopa_t, dopa_m, v, n_dopa, ht, hm, hcount,
                  scratch, mult, mk, mv)
