"""The compiled run loop: slices of min_delay steps, device and neuron updates, spike delivery.

Invariants (NEST 3.10, spec §1):

* time is an integer step counter; the update of step k takes the state from k·h to (k+1)·h
  and every event it creates carries the stamp k+1;
* an event with stamp s sent through delay d is read by its target in step s+d−1 from ring
  slot ``(s+d−1) mod ring_len``; ``ring_len = min_delay + max_delay`` steps;
* devices hand events to their targets at once; neurons put their spikes into the slice
  register, which is delivered to synapses at the start of the next slice (so plastic
  updates and weight-recorder rows lag by up to one slice); spike recorders see neuron
  spikes at once;
* a run may stop inside a slice; the next run continues the same slice, so splitting a
  simulation into many runs is bit-identical to one run.

All per-kind arrays arrive as named tuples of numpy arrays; event buffers grow inside the
loop and are returned.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np
from numba import njit

from spikesim.kernel import archiving, kinds
from spikesim.kernel.rng import geometric_steps, poisson, poisson_nonzero
from spikesim.models import iaf_psc_alpha, parrot_neuron
from spikesim.models.iaf_psc_alpha import BUF_CUR, BUF_EX, BUF_IN
from spikesim.synapses import stdp_dopamine_synapse, stdp_synapse

# indices into the int64 kernel-scalar array ``ks``
K_STEP = 0
K_MIN_DELAY = 1
K_RING = 2
K_PENDING = 3
K_MM_VISIBLE = 4
K_N_REG = 5
K_N_SR = 6
K_N_MM = 7
K_N_WR = 8
K_SR_CAPACITY = 9
K_MM_CAPACITY = 10
K_STIM_UNTIL = 11  # stimulator events are generated up to this step
K_HIST_FULL = 12  # set when a spike history row is full: the run stops to let it grow
K_TICS_PER_STEP = 13
K_SIZE = 14

IafArrays = namedtuple(
    "IafArrays", ["gid", "state", "propagators", "refractory_left", "refractory_counts", "buf"]
)
ParrotArrays = namedtuple("ParrotArrays", ["gid", "buf"])
PoissonArrays = namedtuple(
    "PoissonArrays",
    [
        "gid", "lam", "exp_neg_lam", "t_min", "t_max",
        # per generator→target connection: owner (local generator index), table row,
        # stream key and draw counter, next non-empty step
        "conn_owner", "conn_rows", "keys", "counters", "next_step",
    ],
)
#: up to this mean per step a generator draws the gap to each target's next non-empty step
#: (one draw per event instead of one per step); above it, one Poisson draw per step
POISSON_SKIP_MAX_LAMBDA = 0.5
SpikeGenArrays = namedtuple(
    "SpikeGenArrays", ["gid", "ptr", "stamps", "factors", "mults", "position", "t_min", "t_max"]
)
DcArrays = namedtuple("DcArrays", ["gid", "amplitude", "t_min", "t_max"])
RecorderArrays = namedtuple("RecorderArrays", ["t_min", "t_max", "n_events"])
MultimeterArrays = namedtuple(
    "MultimeterArrays", ["interval", "offset", "t_min", "t_max", "tgt_ptr", "tgt_gid"]
)
StaticConns = namedtuple(
    "StaticConns",
    # tgt_kind/tgt_local: the target's kind and local index per row, read in row order
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "conn_id", "tgt_kind",
     "tgt_local"],
)
StdpConns = namedtuple(
    "StdpConns",
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "conn_id", "Kplus",
     "t_lastspike", "tau_plus", "lam", "alpha", "mu_plus", "mu_minus", "Wmax"],
)
DopaConns = namedtuple(
    "DopaConns",
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "conn_id", "c", "n", "Kplus",
     "t_last_update", "dopa_index", "common", "vt_of_model"],
)
VtArrays = namedtuple(
    "VtArrays",
    ["gid", "deliver_interval", "buf", "dopa_t", "dopa_m", "dopa_count", "syn_ptr", "syn_rows"],
)
WrArrays = namedtuple("WrArrays", ["of_model", "t_min", "t_max", "sender_ok", "target_ok"])
#: incoming plastic connections per node (CSR): table (0 stdp, 1 dopa) and row, for pruning
PlasticIn = namedtuple("PlasticIn", ["ptr", "table", "row"])
RecorderLinks = namedtuple("RecorderLinks", ["ptr", "rec"])
Register = namedtuple("Register", ["gid", "stamp", "mult"])
# Event buffers live in two numba typed Lists (int64 columns and float64 columns), so a
# buffer can grow inside the compiled loop without loop-carried array variables (which cost
# reference counting in every step). Rows: spike recorder (rec, sender, stamp); multimeter
# (rec, sender, stamp) with 3 values per row in EVF_MM_VALS.
EV_SR_REC = 0
EV_SR_SENDER = 1
EV_SR_STAMP = 2
EV_MM_REC = 3
EV_MM_SENDER = 4
EV_MM_STAMP = 5
EV_WR_REC = 6
EV_WR_SENDER = 7
EV_WR_TARGET = 8
EV_WR_STAMP = 9
EV_WR_RECEPTOR = 10
EV_WR_PORT = 11
N_EV_INT = 12
EVF_MM_VALS = 0
EVF_WR_WEIGHT = 1
N_EV_FLOAT = 2
MM_VALUES_PER_ROW = 3


def new_event_buffers() -> tuple[Any, Any]:
    """Empty event buffers (typed Lists of int64 and float64 arrays)."""
    from numba import typed

    ints = typed.List([np.zeros(1024, np.int64) for _ in range(N_EV_INT)])
    floats = typed.List([np.zeros(1024 * MM_VALUES_PER_ROW, np.float64),
                         np.zeros(1024, np.float64)])
    return ints, floats


@njit(cache=True)
def event_column(holder: Any, i: int) -> np.ndarray:
    """Column ``i`` of an event holder, for Python (the typed List's own ``__getitem__``
    compiles on first use in every process)."""
    return holder[i]


@njit(cache=True)
def _column(holder: Any, i: int, need: int) -> np.ndarray:
    """Column ``i`` of an event holder with room for ``need`` entries (grown if needed)."""
    arr = holder[i]
    if need > arr.shape[0]:
        out = np.empty(max(need, 2 * arr.shape[0]), dtype=arr.dtype)
        out[: arr.shape[0]] = arr
        holder[i] = out
        arr = out
    return arr


@njit(cache=True)
def record_spikes(ev_i: Any, n: int, rec: int, sender: int, stamp: int, m: int) -> int:
    """Append ``m`` spike-recorder rows; return the new row count."""
    need = n + m
    recs = _column(ev_i, EV_SR_REC, need)
    senders = _column(ev_i, EV_SR_SENDER, need)
    stamps = _column(ev_i, EV_SR_STAMP, need)
    for r in range(n, need):
        recs[r] = rec
        senders[r] = sender
        stamps[r] = stamp
    return need


@njit(cache=True)
def record_weight(ev_i: Any, ev_f: Any, n: int, rec: int, sender: int, target: int,
                  stamp: int, receptor: int, port: int, weight: float) -> int:
    """Append one weight-recorder row; return the new row count."""
    need = n + 1
    _column(ev_i, EV_WR_REC, need)[n] = rec
    _column(ev_i, EV_WR_SENDER, need)[n] = sender
    _column(ev_i, EV_WR_TARGET, need)[n] = target
    _column(ev_i, EV_WR_STAMP, need)[n] = stamp
    _column(ev_i, EV_WR_RECEPTOR, need)[n] = receptor
    _column(ev_i, EV_WR_PORT, need)[n] = port
    _column(ev_f, EVF_WR_WEIGHT, need)[n] = weight
    return need


@njit(cache=True)
def record_sample(ev_i: Any, ev_f: Any, n: int, rec: int, sender: int, stamp: int,
                  values: np.ndarray) -> int:
    """Append one multimeter row; return the new row count."""
    need = n + 1
    _column(ev_i, EV_MM_REC, need)[n] = rec
    _column(ev_i, EV_MM_SENDER, need)[n] = sender
    _column(ev_i, EV_MM_STAMP, need)[n] = stamp
    vals = _column(ev_f, EVF_MM_VALS, need * MM_VALUES_PER_ROW)
    for c in range(MM_VALUES_PER_ROW):
        vals[n * MM_VALUES_PER_ROW + c] = values[c]
    return need


@njit(cache=True)
def _device_event(
    tgt_kind: int, li: int, slot: int, value: float, mult: int, receptor: int,
    iaf_buf: np.ndarray, parrot_buf: np.ndarray,
) -> None:
    """Write a stimulator's spike event into a neuron's ring buffer.

    Helpers take plain arrays, not the per-kind tuples: passing a tuple of many arrays into
    a helper costs reference counting and alias checks at every call.
    """
    if tgt_kind == kinds.IAF_PSC_ALPHA:
        if value > 0.0:
            iaf_buf[slot, li, BUF_EX] += value
        else:
            iaf_buf[slot, li, BUF_IN] += value
    elif tgt_kind == kinds.PARROT_NEURON and receptor == 0:
        parrot_buf[slot, li] += mult


@njit(cache=True)
def _to_target(kind: int, li: int, slot: int, w: float, receptor: int, iaf_buf: np.ndarray,
               parrot_buf: np.ndarray, vt_buf: np.ndarray) -> None:
    """Write one neuron-emitted event of multiplicity 1 and weight ``w`` into a target."""
    if kind == kinds.IAF_PSC_ALPHA:
        iaf_buf[slot, li, BUF_EX if w > 0.0 else BUF_IN] += w
    elif kind == kinds.PARROT_NEURON:
        if receptor == 0:
            parrot_buf[slot, li] += 1
    elif kind == kinds.VOLUME_TRANSMITTER:
        vt_buf[slot, li] += 1


@njit(cache=True)
def _wr_row(ev_i: Any, ev_f: Any, n_wr: int, wr: Any, synapse_id: int, src: int, tgt: int,
            stamp: int, receptor: int, port: int, w: float) -> int:
    """Weight-recorder row for a transmitted spike, if the synapse model has a recorder."""
    rec = wr.of_model[synapse_id]
    if rec >= 0 and wr.t_min[rec] < stamp <= wr.t_max[rec] and wr.sender_ok[rec, src] \
            and wr.target_ok[rec, tgt]:
        n_wr = record_weight(ev_i, ev_f, n_wr, rec, src, tgt, stamp, receptor, port, w)
    return n_wr


@njit(cache=True)
def deliver_register(
    ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray, node_local: np.ndarray,
    reg: Any, conns: Any, stdp: Any, dopa: Any, vt: Any, hist: Any, wr: Any,
    iaf_buf: np.ndarray, parrot_buf: np.ndarray, ev_i: Any, ev_f: Any,
) -> None:
    """Deliver the neuron spikes of the last full slice, in time order, through every
    connection of their sources (static, stdp_synapse, stdp_dopamine_synapse).

    Multiplicity m is unrolled into m events of multiplicity 1 (NEST's kernel does so for
    neuron-emitted spikes); plastic synapses update their weight for each.
    """
    ring = ks[K_RING]
    tics = ks[K_TICS_PER_STEP]
    n_wr = ks[K_N_WR]
    any_wr = wr.t_min.shape[0] > 0
    for r in range(ks[K_N_REG]):
        src = reg.gid[r]
        stamp = reg.stamp[r]
        m = reg.mult[r]
        t_spike = stamp * tics * ms_per_tic
        base = (stamp - 1) % ring  # every delay is shorter than the ring
        for _ in range(m):
            for j in range(conns.ptr[src], conns.ptr[src + 1]):
                kind = conns.tgt_kind[j]
                w = conns.weight[j]
                slot = base + conns.delay[j]
                if slot >= ring:
                    slot -= ring
                if kind == kinds.IAF_PSC_ALPHA:  # the hot case, written out
                    iaf_buf[slot, conns.tgt_local[j], BUF_EX if w > 0.0 else BUF_IN] += w
                elif kind == kinds.SPIKE_RECORDER:
                    continue  # recorders saw the spike when it was emitted
                else:
                    _to_target(kind, conns.tgt_local[j], slot, w, conns.receptor[j], iaf_buf,
                               parrot_buf, vt.buf)
                if any_wr and wr.of_model[conns.synapse_id[j]] >= 0:
                    n_wr = _wr_row(ev_i, ev_f, n_wr, wr, conns.synapse_id[j], src,
                                   conns.tgt[j], stamp, conns.receptor[j], conns.conn_id[j], w)
            for j in range(stdp.ptr[src], stdp.ptr[src + 1]):
                t = stdp.tgt[j]
                d_ms = stdp.delay[j] * tics * ms_per_tic
                w = stdp_synapse.send(
                    j, t_spike, d_ms, t, stdp.weight, stdp.Kplus, stdp.t_lastspike,
                    stdp.tau_plus, stdp.lam, stdp.alpha, stdp.mu_plus, stdp.mu_minus,
                    stdp.Wmax, hist.t, hist.k, hist.m, hist.count, hist.tau_minus,
                )
                slot = (stamp + stdp.delay[j] - 1) % ring
                if node_kind[t] == kinds.IAF_PSC_ALPHA:
                    iaf_buf[slot, node_local[t], BUF_EX if w > 0.0 else BUF_IN] += w
                else:
                    _to_target(node_kind[t], node_local[t], slot, w, stdp.receptor[j], iaf_buf,
                               parrot_buf, vt.buf)
                if wr.of_model[stdp.synapse_id[j]] >= 0:
                    n_wr = _wr_row(ev_i, ev_f, n_wr, wr, stdp.synapse_id[j], src, t, stamp,
                                   stdp.receptor[j], stdp.conn_id[j], w)
            for j in range(dopa.ptr[src], dopa.ptr[src + 1]):
                t = dopa.tgt[j]
                model = dopa.synapse_id[j]
                v = dopa.vt_of_model[model]
                d_ms = dopa.delay[j] * tics * ms_per_tic
                w = stdp_dopamine_synapse.send(
                    j, t_spike, d_ms, t, dopa.weight, dopa.c, dopa.n, dopa.Kplus,
                    dopa.t_last_update, dopa.dopa_index, dopa.common[model], vt.dopa_t[v],
                    vt.dopa_m[v], vt.dopa_count[v], hist.t, hist.k, hist.m, hist.count,
                    hist.tau_minus,
                )
                slot = (stamp + dopa.delay[j] - 1) % ring
                if node_kind[t] == kinds.IAF_PSC_ALPHA:
                    iaf_buf[slot, node_local[t], BUF_EX if w > 0.0 else BUF_IN] += w
                else:
                    _to_target(node_kind[t], node_local[t], slot, w, dopa.receptor[j], iaf_buf,
                               parrot_buf, vt.buf)
                if wr.of_model[model] >= 0:
                    n_wr = _wr_row(ev_i, ev_f, n_wr, wr, model, src, t, stamp,
                                   dopa.receptor[j], dopa.conn_id[j], w)
    ks[K_N_REG] = 0
    ks[K_N_WR] = n_wr


@njit(cache=True)
def trigger_volume_transmitters(ks: np.ndarray, ms_per_tic: float, step: int, dopa: Any,
                                vt: Any, hist: Any) -> None:
    """At the end of a full slice: every transmitter whose deliver_interval·min_delay
    divides the time updates all its synapses and restarts its dopamine list."""
    md = ks[K_MIN_DELAY]
    tics = ks[K_TICS_PER_STEP]
    t_trig = step * tics * ms_per_tic
    for v in range(vt.gid.shape[0]):
        if step % (vt.deliver_interval[v] * md) != 0:
            continue
        stdp_dopamine_synapse.trigger_all(
            vt.syn_rows[vt.syn_ptr[v]:vt.syn_ptr[v + 1]], t_trig, tics, ms_per_tic,
            dopa.tgt, dopa.delay, dopa.synapse_id, dopa.common, dopa.weight, dopa.c, dopa.n,
            dopa.Kplus, dopa.t_last_update, dopa.dopa_index, vt.dopa_t[v], vt.dopa_m[v],
            vt.dopa_count[v], hist.t, hist.m, hist.count,
        )
        vt.dopa_t[v, 0] = t_trig
        vt.dopa_m[v, 0] = 0.0
        vt.dopa_count[v] = 1


@njit(cache=True)
def _history_needed_from(gid: int, plastic_in: Any, stdp: Any, dopa: Any, tics: int,
                         ms_per_tic: float) -> float:
    """Earliest time (ms) any incoming plastic connection of ``gid`` may still read."""
    needed = np.inf
    for q in range(plastic_in.ptr[gid], plastic_in.ptr[gid + 1]):
        j = plastic_in.row[q]
        if plastic_in.table[q] == 0:
            t = stdp.t_lastspike[j] - stdp.delay[j] * tics * ms_per_tic
        else:
            t = dopa.t_last_update[j] - dopa.delay[j] * tics * ms_per_tic
        needed = min(needed, t)
    return needed


@njit(cache=True)
def _emit(ks: np.ndarray, gid: int, stamp: int, m: int, reg_gid: np.ndarray,
          reg_stamp: np.ndarray, reg_mult: np.ndarray, rec_ptr: np.ndarray,
          rec_of_link: np.ndarray, sr_t_min: np.ndarray, sr_t_max: np.ndarray,
          sr_n_events: np.ndarray, ev_i: Any, n_sr: int) -> int:
    """A neuron spike: into the slice register and to its spike recorders.

    Takes plain arrays: every array in a call's arguments costs at each call.
    """
    r = ks[K_N_REG]
    reg_gid[r] = gid
    reg_stamp[r] = stamp
    reg_mult[r] = m
    ks[K_N_REG] = r + 1
    for q in range(rec_ptr[gid], rec_ptr[gid + 1]):
        rec = rec_of_link[q]
        if sr_t_min[rec] < stamp <= sr_t_max[rec]:
            n_sr = record_spikes(ev_i, n_sr, rec, gid, stamp, m)
            sr_n_events[rec] += m
    return n_sr


@njit(cache=True)
def _archive(ks: np.ndarray, ms_per_tic: float, gid: int, stamp: int, m: int, hist: Any,
             plastic_in: Any, stdp: Any, dopa: Any) -> None:
    """Archive a spike of a plastic target; prune its history when the row is full."""
    tics = ks[K_TICS_PER_STEP]
    full = archiving.archive(hist.t, hist.k, hist.m, hist.count, hist.last_spike, hist.k_minus,
                             hist.tau_minus, gid, stamp * tics * ms_per_tic, m)
    if full:
        archiving.prune(hist.t, hist.k, hist.m, hist.count, gid,
                        _history_needed_from(gid, plastic_in, stdp, dopa, tics, ms_per_tic))
        if hist.count[gid] >= hist.t.shape[1]:
            ks[K_HIST_FULL] = 1


@njit(cache=True)
def _deliver_device_spike(
    stamp: int, j: int, k: float, mult: int, src: int, conns: Any, node_kind: np.ndarray,
    node_local: np.ndarray, ring: int, iaf_buf: np.ndarray, parrot_buf: np.ndarray, sr: Any,
    ev_i: Any, n_sr: int,
) -> int:
    """Hand a stimulator's spike (stamp, multiplicity ``mult``, weight factor ``k``) through
    connection row ``j``; return the new spike-recorder row count."""
    t = conns.tgt[j]
    kind = node_kind[t]
    li = node_local[t]
    if kind == kinds.SPIKE_RECORDER:
        if sr.t_min[li] < stamp <= sr.t_max[li]:
            n_sr = record_spikes(ev_i, n_sr, li, src, stamp, mult)
            sr.n_events[li] += mult
    else:
        _device_event(kind, li, (stamp + conns.delay[j] - 1) % ring, conns.weight[j] * k,
                      mult, conns.receptor[j], iaf_buf, parrot_buf)
    return n_sr


@njit(cache=True)
def stimulate(
    first: int, last: int, ring: int, node_kind: np.ndarray, node_local: np.ndarray,
    iaf_buf: np.ndarray, parrot_buf: np.ndarray, pg: Any, sg: Any, dc: Any, sr: Any,
    conns: Any, ev_i: Any, n_sr: int,
) -> int:
    """Events of all stimulators for update steps ``first … last-1`` (within one slice).

    Devices hand their events to the targets at once; since every delay is at least one
    slice long, writing a whole slice's device events at its start fills only ring slots
    that no target has read yet. Returns the new spike-recorder row count.
    """
    # poisson_generator: an independent train per connection, one stream per connection
    for q in range(pg.conn_rows.shape[0]):
        g = pg.conn_owner[q]
        lam = pg.lam[g]
        if lam <= 0.0:
            continue
        lo = max(first, pg.t_min[g] + 1)  # active update steps: t_min < k <= t_max
        hi = min(last, pg.t_max[g] + 1)
        j = pg.conn_rows[q]
        src = pg.gid[g]
        t = conns.tgt[j]
        tgt_kind = node_kind[t]
        li = node_local[t]
        delay = conns.delay[j]
        weight = conns.weight[j]
        receptor = conns.receptor[j]
        channel = BUF_EX if weight > 0.0 else BUF_IN
        if lam <= POISSON_SKIP_MAX_LAMBDA:
            nxt = pg.next_step[q]
            if nxt < lo:  # not drawn yet, or drawn for an inactive stretch
                nxt = lo + geometric_steps(pg.keys, pg.counters, q, lam) - 1
            while nxt < hi:
                m = poisson_nonzero(pg.keys, pg.counters, q, lam, pg.exp_neg_lam[g])
                if tgt_kind == kinds.IAF_PSC_ALPHA:  # hot cases written out (calls cost)
                    iaf_buf[(nxt + delay) % ring, li, channel] += weight * m
                elif tgt_kind == kinds.PARROT_NEURON:
                    if receptor == 0:
                        parrot_buf[(nxt + delay) % ring, li] += m
                else:
                    n_sr = _deliver_device_spike(nxt + 1, j, float(m), m, src, conns,
                                                 node_kind, node_local, ring, iaf_buf,
                                                 parrot_buf, sr, ev_i, n_sr)
                nxt += geometric_steps(pg.keys, pg.counters, q, lam)
            pg.next_step[q] = nxt
        else:
            for step in range(lo, hi):
                m = poisson(pg.keys, pg.counters, q, lam, pg.exp_neg_lam[g])
                if m == 0:
                    continue
                if tgt_kind == kinds.IAF_PSC_ALPHA:
                    iaf_buf[(step + delay) % ring, li, channel] += weight * m
                elif tgt_kind == kinds.PARROT_NEURON:
                    if receptor == 0:
                        parrot_buf[(step + delay) % ring, li] += m
                else:
                    n_sr = _deliver_device_spike(step + 1, j, float(m), m, src, conns,
                                                 node_kind, node_local, ring, iaf_buf,
                                                 parrot_buf, sr, ev_i, n_sr)
    # spike_generator: spikes with stamps first+1 … last, earlier ones are dropped
    for g in range(sg.gid.shape[0]):
        base = sg.ptr[g]
        end = sg.ptr[g + 1]
        p = base + sg.position[g]
        while p < end and sg.stamps[p] <= first:
            p += 1  # at or before the current time: dropped
        src = sg.gid[g]
        while p < end and sg.stamps[p] <= last:
            stamp = sg.stamps[p]
            m = sg.mults[p]
            if m > 0 and sg.t_min[g] < stamp <= sg.t_max[g]:
                for j in range(conns.ptr[src], conns.ptr[src + 1]):
                    n_sr = _deliver_device_spike(stamp, j, sg.factors[p] * m, m, src, conns,
                                                 node_kind, node_local, ring, iaf_buf,
                                                 parrot_buf, sr, ev_i, n_sr)
            p += 1
        sg.position[g] = p - base
    # dc_generator: update step k is active when t_min < k+2 <= t_max
    for g in range(dc.gid.shape[0]):
        lo = max(first, dc.t_min[g] - 1)
        hi = min(last, dc.t_max[g] - 1)
        src = dc.gid[g]
        for j in range(conns.ptr[src], conns.ptr[src + 1]):
            t = conns.tgt[j]
            if node_kind[t] != kinds.IAF_PSC_ALPHA:
                continue
            li = node_local[t]
            current = conns.weight[j] * dc.amplitude[g]
            for step in range(lo, hi):
                iaf_buf[(step + conns.delay[j]) % ring, li, BUF_CUR] += current
    return n_sr


@njit(cache=True)
def run(
    ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray, node_local: np.ndarray,
    iaf: Any, parrot: Any, pg: Any, sg: Any, dc: Any, sr: Any, mm: Any, vt: Any,
    conns: Any, stdp: Any, dopa: Any, wr: Any, hist: Any, plastic_in: Any,
    rec_links: Any, reg: Any, ev_i: Any, ev_f: Any, n_steps: int,
) -> None:
    """Advance the network by up to ``n_steps`` steps from ``ks[K_STEP]``.

    Returns early (after a whole step) when a spike history row needs to grow
    (``ks[K_HIST_FULL]``); the caller grows it and calls again for the remaining steps.
    """
    md = ks[K_MIN_DELAY]
    ring = ks[K_RING]
    tics = ks[K_TICS_PER_STEP]
    step = ks[K_STEP]
    end = step + n_steps
    n_iaf = iaf.state.shape[0]
    n_parrot = parrot.buf.shape[1]
    spiked = np.empty(max(n_iaf, n_parrot, 1), dtype=np.int64)
    spiked_mult = np.empty(max(n_parrot, 1), dtype=np.int64)
    values = np.zeros(MM_VALUES_PER_ROW)
    n_sr = ks[K_N_SR]
    n_mm = ks[K_N_MM]

    while step < end and not ks[K_HIST_FULL]:
        if step % md == 0:
            if ks[K_PENDING]:
                if ks[K_N_REG] > 0:  # (a call with this many arrays is not free)
                    deliver_register(ks, ms_per_tic, node_kind, node_local, reg, conns, stdp,
                                     dopa, vt, hist, wr, iaf.buf, parrot.buf, ev_i, ev_f)
                ks[K_PENDING] = 0
            ks[K_MM_VISIBLE] = step
        chunk_end = min(end, (step // md + 1) * md)
        if ks[K_STIM_UNTIL] < chunk_end:
            n_sr = stimulate(max(step, ks[K_STIM_UNTIL]), chunk_end, ring, node_kind,
                             node_local, iaf.buf, parrot.buf, pg, sg, dc, sr, conns, ev_i, n_sr)
            ks[K_STIM_UNTIL] = chunk_end
        while step < chunk_end:
            slot = step % ring
            stamp = step + 1
            # ---- neurons
            n_spiked = iaf_psc_alpha.update(iaf.state, iaf.propagators, iaf.refractory_left,
                                            iaf.refractory_counts, iaf.buf, slot, spiked)
            for s in range(n_spiked):
                gid = iaf.gid[spiked[s]]
                n_sr = _emit(ks, gid, stamp, 1, reg.gid, reg.stamp, reg.mult, rec_links.ptr,
                             rec_links.rec, sr.t_min, sr.t_max, sr.n_events, ev_i, n_sr)
                if hist.archiving[gid]:
                    _archive(ks, ms_per_tic, gid, stamp, 1, hist, plastic_in, stdp, dopa)
            n_spiked = parrot_neuron.update(parrot, slot, spiked, spiked_mult)
            for s in range(n_spiked):
                gid = parrot.gid[spiked[s]]
                m = spiked_mult[s]
                n_sr = _emit(ks, gid, stamp, m, reg.gid, reg.stamp, reg.mult, rec_links.ptr,
                             rec_links.rec, sr.t_min, sr.t_max, sr.n_events, ev_i, n_sr)
                if hist.archiving[gid]:
                    _archive(ks, ms_per_tic, gid, stamp, m, hist, plastic_in, stdp, dopa)
            # ---- volume transmitters: dopamine arriving in this step
            for v in range(vt.gid.shape[0]):
                arrived = vt.buf[slot, v]
                if arrived > 0:
                    c = vt.dopa_count[v]
                    vt.dopa_t[v, c] = stamp * tics * ms_per_tic
                    vt.dopa_m[v, c] = float(arrived)
                    vt.dopa_count[v] = c + 1
                    vt.buf[slot, v] = 0
            # ---- multimeters: state at the end of this step, stamp step+1
            for g in range(mm.interval.shape[0]):
                if stamp < mm.offset[g] or (stamp - mm.offset[g]) % mm.interval[g] != 0:
                    continue
                if not (mm.t_min[g] < stamp <= mm.t_max[g]):
                    continue
                for q in range(mm.tgt_ptr[g], mm.tgt_ptr[g + 1]):
                    t = mm.tgt_gid[q]
                    kind = node_kind[t]
                    li = node_local[t]
                    if kind == kinds.IAF_PSC_ALPHA:
                        iaf_psc_alpha.sample(iaf.state, li, values)
                    elif kind == kinds.DC_GENERATOR:
                        active = dc.t_min[li] < stamp + 1 <= dc.t_max[li]
                        values[0] = dc.amplitude[li] if active else 0.0
                        values[1] = 0.0
                        values[2] = 0.0
                    else:
                        continue
                    n_mm = record_sample(ev_i, ev_f, n_mm, g, t, stamp, values)
            step += 1
            if step % md == 0:
                ks[K_PENDING] = 1
                if vt.gid.shape[0] > 0:
                    trigger_volume_transmitters(ks, ms_per_tic, step, dopa, vt, hist)
            if ks[K_HIST_FULL]:
                break

    ks[K_STEP] = step
    ks[K_N_SR] = n_sr
    ks[K_N_MM] = n_mm
    ks[K_SR_CAPACITY] = ev_i[EV_SR_REC].shape[0]
    ks[K_MM_CAPACITY] = ev_i[EV_MM_REC].shape[0]
