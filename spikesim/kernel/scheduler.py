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

from spikesim.kernel import kinds
from spikesim.kernel.rng import geometric_steps, poisson, poisson_nonzero
from spikesim.models import iaf_psc_alpha, parrot_neuron
from spikesim.models.iaf_psc_alpha import BUF_CUR, BUF_EX, BUF_IN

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
K_SIZE = 11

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
StaticConns = namedtuple("StaticConns", ["ptr", "tgt", "weight", "delay", "receptor"])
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
N_EV_INT = 6
EVF_MM_VALS = 0
N_EV_FLOAT = 1
MM_VALUES_PER_ROW = 3


def new_event_buffers() -> tuple[Any, Any]:
    """Empty event buffers (typed Lists of int64 and float64 arrays)."""
    from numba import typed

    ints = typed.List([np.zeros(1024, np.int64) for _ in range(N_EV_INT)])
    floats = typed.List([np.zeros(1024 * MM_VALUES_PER_ROW, np.float64)
                         for _ in range(N_EV_FLOAT)])
    return ints, floats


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
    elif tgt_kind == kinds.PARROT_NEURON:
        if receptor == 0:
            parrot_buf[slot, li] += mult


@njit(cache=True, inline="always")
def deliver_register(
    ks: np.ndarray, node_kind: np.ndarray, node_local: np.ndarray, reg: Any, conns: Any,
    iaf: Any, parrot: Any,
) -> None:
    """Deliver the neuron spikes of the last full slice through the static connections.

    Multiplicity m is unrolled into m events of multiplicity 1 (NEST's kernel does so for
    neuron-emitted spikes).
    """
    ring = ks[K_RING]
    for r in range(ks[K_N_REG]):
        src = reg.gid[r]
        stamp = reg.stamp[r]
        m = reg.mult[r]
        for j in range(conns.ptr[src], conns.ptr[src + 1]):
            t = conns.tgt[j]
            kind = node_kind[t]
            li = node_local[t]
            slot = (stamp + conns.delay[j] - 1) % ring
            if kind == kinds.IAF_PSC_ALPHA:
                w = conns.weight[j]
                channel = BUF_EX if w > 0.0 else BUF_IN
                for _ in range(m):
                    iaf.buf[slot, li, channel] += w
            elif kind == kinds.PARROT_NEURON:
                if conns.receptor[j] == 0:
                    parrot.buf[slot, li] += m
    ks[K_N_REG] = 0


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
        if lam <= POISSON_SKIP_MAX_LAMBDA:
            nxt = pg.next_step[q]
            if nxt < lo:  # not drawn yet, or drawn for an inactive stretch
                nxt = lo + geometric_steps(pg.keys, pg.counters, q, lam) - 1
            while nxt < hi:
                m = poisson_nonzero(pg.keys, pg.counters, q, lam, pg.exp_neg_lam[g])
                n_sr = _deliver_device_spike(nxt + 1, j, float(m), m, src, conns, node_kind,
                                             node_local, ring, iaf_buf, parrot_buf, sr, ev_i,
                                             n_sr)
                nxt += geometric_steps(pg.keys, pg.counters, q, lam)
            pg.next_step[q] = nxt
        else:
            for step in range(lo, hi):
                m = poisson(pg.keys, pg.counters, q, lam, pg.exp_neg_lam[g])
                if m > 0:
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
    ks: np.ndarray, node_kind: np.ndarray, node_local: np.ndarray,
    iaf: Any, parrot: Any, pg: Any, sg: Any, dc: Any, sr: Any, mm: Any,
    conns: Any, rec_links: Any, reg: Any, ev_i: Any, ev_f: Any, n_steps: int,
) -> None:
    """Advance the network by ``n_steps`` steps from ``ks[K_STEP]``."""
    md = ks[K_MIN_DELAY]
    ring = ks[K_RING]
    step = ks[K_STEP]
    end = step + n_steps
    n_iaf = iaf.state.shape[0]
    n_parrot = parrot.buf.shape[1]
    spiked = np.empty(max(n_iaf, n_parrot, 1), dtype=np.int64)
    spiked_mult = np.empty(max(n_parrot, 1), dtype=np.int64)
    values = np.zeros(MM_VALUES_PER_ROW)
    n_sr = ks[K_N_SR]
    n_mm = ks[K_N_MM]

    while step < end:
        if step % md == 0:
            if ks[K_PENDING]:
                deliver_register(ks, node_kind, node_local, reg, conns, iaf, parrot)
                ks[K_PENDING] = 0
            ks[K_MM_VISIBLE] = step
        chunk_end = min(end, (step // md + 1) * md)
        n_sr = stimulate(step, chunk_end, ring, node_kind, node_local, iaf.buf, parrot.buf,
                         pg, sg, dc, sr, conns, ev_i, n_sr)
        for step in range(step, chunk_end):  # noqa: B020 - the loop continues from step
            slot = step % ring
            stamp = step + 1
            # ---- neurons
            n_spiked = iaf_psc_alpha.update(iaf.state, iaf.propagators, iaf.refractory_left,
                                            iaf.refractory_counts, iaf.buf, slot, spiked)
            for s in range(n_spiked):
                gid = iaf.gid[spiked[s]]
                r = ks[K_N_REG]
                reg.gid[r] = gid
                reg.stamp[r] = stamp
                reg.mult[r] = 1
                ks[K_N_REG] = r + 1
                for q in range(rec_links.ptr[gid], rec_links.ptr[gid + 1]):
                    rec = rec_links.rec[q]
                    if sr.t_min[rec] < stamp <= sr.t_max[rec]:
                        n_sr = record_spikes(ev_i, n_sr, rec, gid, stamp, 1)
                        sr.n_events[rec] += 1
            n_spiked = parrot_neuron.update(parrot, slot, spiked, spiked_mult)
            for s in range(n_spiked):
                gid = parrot.gid[spiked[s]]
                m = spiked_mult[s]
                r = ks[K_N_REG]
                reg.gid[r] = gid
                reg.stamp[r] = stamp
                reg.mult[r] = m
                ks[K_N_REG] = r + 1
                for q in range(rec_links.ptr[gid], rec_links.ptr[gid + 1]):
                    rec = rec_links.rec[q]
                    if sr.t_min[rec] < stamp <= sr.t_max[rec]:
                        n_sr = record_spikes(ev_i, n_sr, rec, gid, stamp, m)
                        sr.n_events[rec] += m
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
        step = chunk_end
        if step % md == 0:
            ks[K_PENDING] = 1

    ks[K_STEP] = step
    ks[K_N_SR] = n_sr
    ks[K_N_MM] = n_mm
    ks[K_SR_CAPACITY] = ev_i[EV_SR_REC].shape[0]
    ks[K_MM_CAPACITY] = ev_i[EV_MM_REC].shape[0]
