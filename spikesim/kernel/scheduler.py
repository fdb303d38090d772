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
from spikesim.kernel.rng import poisson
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
K_SIZE = 9

IafArrays = namedtuple(
    "IafArrays", ["gid", "state", "propagators", "refractory_left", "refractory_counts", "buf"]
)
ParrotArrays = namedtuple("ParrotArrays", ["gid", "buf"])
PoissonArrays = namedtuple("PoissonArrays", ["gid", "lam", "exp_neg_lam", "t_min", "t_max"])
SpikeGenArrays = namedtuple(
    "SpikeGenArrays", ["gid", "ptr", "stamps", "factors", "mults", "position", "t_min", "t_max"]
)
DcArrays = namedtuple("DcArrays", ["gid", "amplitude", "I", "t_min", "t_max"])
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


@njit(cache=True, inline="always")
def _device_event(
    tgt_kind: int, li: int, slot: int, value: float, mult: int, receptor: int,
    iaf: Any, parrot: Any,
) -> None:
    """Write a stimulator's spike event into a neuron's ring buffer."""
    if tgt_kind == kinds.IAF_PSC_ALPHA:
        if value > 0.0:
            iaf.buf[slot, li, BUF_EX] += value
        else:
            iaf.buf[slot, li, BUF_IN] += value
    elif tgt_kind == kinds.PARROT_NEURON:
        if receptor == 0:
            parrot.buf[slot, li] += mult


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
def run(
    ks: np.ndarray, rng: np.ndarray, node_kind: np.ndarray, node_local: np.ndarray,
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
    values = np.zeros(3)

    n_sr = ks[K_N_SR]
    n_mm = ks[K_N_MM]

    while step < end:
        slot = step % ring
        stamp = step + 1
        if step % md == 0:
            if ks[K_PENDING]:
                deliver_register(ks, node_kind, node_local, reg, conns, iaf, parrot)
                ks[K_PENDING] = 0
            ks[K_MM_VISIBLE] = step

        # ---- stimulators: events go straight to their targets
        for g in range(pg.gid.shape[0]):
            if pg.lam[g] <= 0.0 or not (pg.t_min[g] < step <= pg.t_max[g]):
                continue
            src = pg.gid[g]
            for j in range(conns.ptr[src], conns.ptr[src + 1]):
                k = poisson(rng, pg.lam[g], pg.exp_neg_lam[g])
                if k == 0:
                    continue
                t = conns.tgt[j]
                kind = node_kind[t]
                if kind == kinds.SPIKE_RECORDER:
                    rec = node_local[t]
                    if sr.t_min[rec] < stamp <= sr.t_max[rec]:
                        n_sr = record_spikes(ev_i, n_sr, rec, src, stamp, k)
                        sr.n_events[rec] += k
                else:
                    _device_event(kind, node_local[t], (stamp + conns.delay[j] - 1) % ring,
                                  conns.weight[j] * k, k, conns.receptor[j], iaf, parrot)
        for g in range(sg.gid.shape[0]):
            p = sg.position[g]
            last = sg.ptr[g + 1]
            base = sg.ptr[g]
            while base + p < last and sg.stamps[base + p] <= step:
                p += 1  # spikes at or before the current time are dropped
            src = sg.gid[g]
            while base + p < last and sg.stamps[base + p] == stamp:
                if sg.t_min[g] < stamp <= sg.t_max[g]:
                    m = sg.mults[base + p]
                    factor = sg.factors[base + p]
                    for j in range(conns.ptr[src], conns.ptr[src + 1]):
                        t = conns.tgt[j]
                        kind = node_kind[t]
                        if kind == kinds.SPIKE_RECORDER:
                            rec = node_local[t]
                            if sr.t_min[rec] < stamp <= sr.t_max[rec] and m > 0:
                                n_sr = record_spikes(ev_i, n_sr, rec, src, stamp, m)
                                sr.n_events[rec] += m
                        elif m > 0:
                            _device_event(kind, node_local[t],
                                          (stamp + conns.delay[j] - 1) % ring,
                                          conns.weight[j] * factor * m, m, conns.receptor[j],
                                          iaf, parrot)
                p += 1
            sg.position[g] = p
        for g in range(dc.gid.shape[0]):
            active = dc.t_min[g] < step + 2 <= dc.t_max[g]
            dc.I[g] = dc.amplitude[g] if active else 0.0
            if not active:
                continue
            src = dc.gid[g]
            for j in range(conns.ptr[src], conns.ptr[src + 1]):
                t = conns.tgt[j]
                if node_kind[t] == kinds.IAF_PSC_ALPHA:
                    iaf.buf[(stamp + conns.delay[j] - 1) % ring, node_local[t], BUF_CUR] += (
                        conns.weight[j] * dc.amplitude[g]
                    )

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
                    values[0] = dc.I[li]
                    values[1] = 0.0
                    values[2] = 0.0
                else:
                    continue
                n_mm = record_sample(ev_i, ev_f, n_mm, g, t, stamp, values)

        step += 1
        if step % md == 0:
            ks[K_PENDING] = 1

    ks[K_STEP] = step
    ks[K_N_SR] = n_sr
    ks[K_N_MM] = n_mm
