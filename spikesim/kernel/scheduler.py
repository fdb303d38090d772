"""The compiled run loop: slices of min_delay steps, device and neuron updates, spike delivery.

Invariants (NEST 3.10; docs/engine.md, "Time", "Slices and runs", "Delivery"):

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

All per-kind arrays arrive as named tuples of numpy arrays. The step loop (:func:`_advance`)
is compiled without reference counting (see :mod:`spikesim.kernel.jit`); :func:`run` around
it makes room in the event buffers.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np
from numba import njit, uint64
from numba.typed import List

from spikesim.kernel import archiving, kinds
from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.kernel.rng import (
    INVERSION_MAX_LAMBDA,
    geometric_steps,
    inversion_in_table,
    inversion_table,
    poisson,
    poisson_nonzero,
    uniform_at,
)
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
K_SPIKES = 14  # spikes (with multiplicity) the neurons emitted in this Run (NEST's counter)
K_SIZE = 15

IafArrays = namedtuple(
    "IafArrays",
    ["gid", "state", "propagators", "refractory_left", "refractory_counts", "frozen", "buf"],
)
ParrotArrays = namedtuple("ParrotArrays", ["gid", "frozen", "buf"])
PoissonArrays = namedtuple(
    "PoissonArrays",
    [
        "gid", "lam", "exp_neg_lam", "t_min", "t_max",
        # per generator→target connection: owner (local generator index), table row,
        # stream key and draw counter, next non-empty step
        "conn_owner", "conn_rows", "keys", "counters", "next_step",
        # per generator: CDF table of its per-step count and the λ it was made for
        "cdf", "cdf_lam",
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
    "MultimeterArrays",
    ["interval", "offset", "skip", "t_min", "t_max", "tgt_ptr", "tgt_gid"]
)
StaticConns = namedtuple(
    "StaticConns",
    # tgt_kind/tgt_local: the target's kind and local index per row, read in row order
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "tgt_kind",
     "tgt_local"],
)
StdpConns = namedtuple(
    "StdpConns",
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "Kplus",
     "t_lastspike", "tau_plus", "lam", "alpha", "mu_plus", "mu_minus", "Wmax"],
)
DopaConns = namedtuple(
    "DopaConns",
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "c", "n", "Kplus",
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
# Event buffers live in two numba typed Lists (int64 columns and float64 columns) that
# ``run`` grows between pieces of the step loop; the loop writes into the columns as they
# are (EventColumns). Rows: spike recorder (rec, sender, stamp); multimeter (rec, sender,
# stamp) with 3 values per row in EVF_MM_VALS; weight recorder (rec, sender, target, stamp,
# receptor, port) with the weight in EVF_WR_WEIGHT.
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
#: the event columns as one tuple, for the loop compiled without reference counting
EventColumns = namedtuple(
    "EventColumns",
    ["sr_rec", "sr_sender", "sr_stamp", "mm_rec", "mm_sender", "mm_stamp", "mm_vals",
     "wr_rec", "wr_sender", "wr_target", "wr_stamp", "wr_receptor", "wr_port", "wr_weight"],
)
#: work arrays of one ``run`` call: spikes of one step (local index, node id, multiplicity),
#: one slice of poisson events (steps, multiplicities), the dopamine trigger's plan, a
#: multimeter sample, the parrots that spike recorders listen to
Scratch = namedtuple(
    "Scratch",
    ["spiked", "spiked_gid", "spiked_mult", "ev_steps", "ev_mults", "trig", "trig_mult",
     "values", "parrot_linked"],
)


def new_event_buffers() -> tuple[Any, Any]:
    """Empty event buffers (typed Lists of int64 and float64 arrays)."""
    return _new_event_buffers(N_EV_INT, 1024, MM_VALUES_PER_ROW)


@njit(cache=True)
def _new_event_buffers(n_int: int, rows: int, values_per_row: int) -> tuple[Any, Any]:
    """The typed Lists, made in compiled code: building them from Python would compile
    the typed List's own methods again in every process (about half a second)."""
    ints = List()
    for _ in range(n_int):
        ints.append(np.zeros(rows, np.int64))
    floats = List()
    floats.append(np.zeros(rows * values_per_row, np.float64))
    floats.append(np.zeros(rows, np.float64))
    return ints, floats


@njit(cache=True)
def event_column(holder: Any, i: int) -> np.ndarray:
    """Column ``i`` of an event holder, for Python (the typed List's own ``__getitem__``
    compiles on first use in every process)."""
    return holder[i]


@njit(cache=True)
def _column(holder: Any, i: int, need: int) -> np.ndarray:
    """Column ``i`` of an event holder with room for ``need`` entries (grown if needed).
    Callers pass ``i`` as ``np.int64``: a constant would make Numba compile one version per
    literal column number."""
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
    recs = _column(ev_i, np.int64(EV_SR_REC), need)
    senders = _column(ev_i, np.int64(EV_SR_SENDER), need)
    stamps = _column(ev_i, np.int64(EV_SR_STAMP), need)
    for r in range(n, need):
        recs[r] = rec
        senders[r] = sender
        stamps[r] = stamp
    return need


@njit(cache=True)
def reserve_weight_rows(ev_i: Any, ev_f: Any, need: int) -> None:
    """Make room for ``need`` rows in every weight-recorder column."""
    for c in (EV_WR_REC, EV_WR_SENDER, EV_WR_TARGET, EV_WR_STAMP, EV_WR_RECEPTOR, EV_WR_PORT):
        _column(ev_i, np.int64(c), need)
    _column(ev_f, np.int64(EVF_WR_WEIGHT), need)


@njit(cache=True)
def reserve_spike_rows(ev_i: Any, need: int) -> None:
    """Make room for ``need`` rows in every spike-recorder column."""
    for c in (EV_SR_REC, EV_SR_SENDER, EV_SR_STAMP):
        _column(ev_i, np.int64(c), need)


@njit(cache=True)
def reserve_sample_rows(ev_i: Any, ev_f: Any, need: int) -> None:
    """Make room for ``need`` rows in every multimeter column."""
    for c in (EV_MM_REC, EV_MM_SENDER, EV_MM_STAMP):
        _column(ev_i, np.int64(c), need)
    _column(ev_f, np.int64(EVF_MM_VALS), need * MM_VALUES_PER_ROW)


@njit(cache=True)
def event_columns(ev_i: Any, ev_f: Any) -> EventColumns:
    """The current event columns, for the ``nrt_free`` loop."""
    return EventColumns(ev_i[EV_SR_REC], ev_i[EV_SR_SENDER], ev_i[EV_SR_STAMP],
                        ev_i[EV_MM_REC], ev_i[EV_MM_SENDER], ev_i[EV_MM_STAMP],
                        ev_f[EVF_MM_VALS], ev_i[EV_WR_REC], ev_i[EV_WR_SENDER],
                        ev_i[EV_WR_TARGET], ev_i[EV_WR_STAMP], ev_i[EV_WR_RECEPTOR],
                        ev_i[EV_WR_PORT], ev_f[EVF_WR_WEIGHT])


@nrt_free
def _device_event(tgt_kind: int, li: int, slot: int, value: float, mult: int, receptor: int,
                  iaf_buf: np.ndarray, parrot_buf: np.ndarray) -> None:
    """Write a stimulator's spike event (weight·factor ``value``, multiplicity ``mult``) into
    a neuron's ring buffer; other targets ignore it."""
    if tgt_kind == kinds.IAF_PSC_ALPHA:
        if value > 0.0:
            iaf_buf[slot, BUF_EX, li] += value
        else:
            iaf_buf[slot, BUF_IN, li] += value
    elif tgt_kind == kinds.PARROT_NEURON and receptor == 0:
        parrot_buf[slot, li] += mult


@nrt_free
def _to_target(kind: int, li: int, slot: int, w: float, receptor: int, iaf_buf: np.ndarray,
               parrot_buf: np.ndarray, vt_buf: np.ndarray) -> None:
    """Write one neuron-emitted event of multiplicity 1 and weight ``w`` into a target."""
    if kind == kinds.IAF_PSC_ALPHA:
        iaf_buf[slot, BUF_EX if w > 0.0 else BUF_IN, li] += w
    elif kind == kinds.PARROT_NEURON:
        if receptor == 0:
            parrot_buf[slot, li] += 1
    elif kind == kinds.VOLUME_TRANSMITTER:
        vt_buf[slot, li] += 1


@nrt_free_inline
def draw_poisson(pg: Any, q: int, g: int, lo: int, hi: int, steps: np.ndarray,
                 mults: np.ndarray) -> int:
    """Events of poisson connection ``q`` (generator ``g``) in update steps ``lo … hi-1``:
    writes their steps and multiplicities, returns how many.

    Up to ``POISSON_SKIP_MAX_LAMBDA`` events per step the gap to the next non-empty step is
    drawn (one draw per event; ``next_step[q]`` keeps a gap drawn beyond ``hi``), above it
    one count per step (searched in the generator's CDF table below
    ``INVERSION_MAX_LAMBDA``: the counts of the sequential search, without its divisions).
    """
    lam = pg.lam[g]
    n = 0
    if lam <= POISSON_SKIP_MAX_LAMBDA:
        nxt = pg.next_step[q]
        if nxt < lo:  # not drawn yet, or drawn for an inactive stretch
            nxt = lo + geometric_steps(pg.keys, pg.counters, q, lam) - 1
        while nxt < hi:
            steps[n] = nxt
            mults[n] = poisson_nonzero(pg.keys, pg.counters, q, lam, pg.exp_neg_lam[g])
            n += 1
            nxt += geometric_steps(pg.keys, pg.counters, q, lam)
        pg.next_step[q] = nxt
    elif lam < INVERSION_MAX_LAMBDA:
        key = pg.keys[q]
        c = pg.counters[q]
        for step in range(lo, hi):
            c += uint64(1)
            m = inversion_in_table(uniform_at(key, c), pg.cdf, g, lam, pg.exp_neg_lam[g])
            if m > 0:
                steps[n] = step
                mults[n] = m
                n += 1
        pg.counters[q] = c
    else:
        for step in range(lo, hi):
            m = poisson(pg.keys, pg.counters, q, lam, pg.exp_neg_lam[g])
            if m > 0:
                steps[n] = step
                mults[n] = m
                n += 1
    return n


@njit(cache=True)
def refresh_inversion_tables(pg: Any) -> None:
    """Make the CDF table of every generator drawing one count per step by inversion whose
    λ changed since its table was made."""
    for g in range(pg.lam.shape[0]):
        lam = pg.lam[g]
        if POISSON_SKIP_MAX_LAMBDA < lam < INVERSION_MAX_LAMBDA and pg.cdf_lam[g] != lam:
            inversion_table(lam, pg.exp_neg_lam[g], pg.cdf[g])
            pg.cdf_lam[g] = lam


@nrt_free_inline
def stimulate_neurons(first: int, last: int, ring: int, node_kind: np.ndarray,
                      node_local: np.ndarray, iaf_buf: np.ndarray, parrot_buf: np.ndarray,
                      pg: Any, sg: Any, dc: Any, conns: Any, scratch: Any) -> None:
    """Events of all stimulators to neurons for update steps ``first … last-1`` (within one
    slice); events to spike recorders are :func:`stimulate_recorders`' job.

    Devices hand their events to the targets at once; since every delay is at least one
    slice long, writing a whole slice's device events at its start fills only ring slots
    that no target has read yet.
    """
    ev_steps, ev_mults = scratch.ev_steps, scratch.ev_mults
    # poisson_generator: an independent train per connection, one stream per connection
    for q in range(pg.conn_rows.shape[0]):
        g = pg.conn_owner[q]
        lam = pg.lam[g]
        if lam <= 0.0:
            continue
        lo = max(first, pg.t_min[g] + 1)  # active update steps: t_min < k <= t_max
        nxt = pg.next_step[q]
        if lam <= POISSON_SKIP_MAX_LAMBDA and nxt >= lo and nxt >= last:
            continue  # the next event lies beyond this slice (what draw_poisson would find)
        j = pg.conn_rows[q]
        t = conns.tgt[j]
        kind = node_kind[t]
        if kind == kinds.SPIKE_RECORDER:
            continue
        hi = min(last, pg.t_max[g] + 1)
        n = draw_poisson(pg, q, g, lo, hi, ev_steps, ev_mults)
        li = node_local[t]
        delay = conns.delay[j]
        weight = conns.weight[j]
        if kind == kinds.IAF_PSC_ALPHA:  # the hot case, written out
            channel = BUF_EX if weight > 0.0 else BUF_IN
            for e in range(n):
                iaf_buf[(ev_steps[e] + delay) % ring, channel, li] += weight * ev_mults[e]
        else:
            for e in range(n):
                m = ev_mults[e]
                _device_event(kind, li, (ev_steps[e] + delay) % ring, weight * m, m,
                              conns.receptor[j], iaf_buf, parrot_buf)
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
                    t = conns.tgt[j]
                    _device_event(node_kind[t], node_local[t],
                                  (stamp + conns.delay[j] - 1) % ring,
                                  conns.weight[j] * (sg.factors[p] * m), m, conns.receptor[j],
                                  iaf_buf, parrot_buf)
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
            delay = conns.delay[j]
            for step in range(lo, hi):
                iaf_buf[(step + delay) % ring, BUF_CUR, li] += current


@njit(cache=True)
def stimulate_recorders(first: int, last: int, node_kind: np.ndarray, node_local: np.ndarray,
                        pg: Any, sg: Any, sr: Any, conns: Any, ev_i: Any, n_sr: int,
                        scratch: Any) -> int:
    """Events of stimulators connected straight to spike recorders, for update steps
    ``first … last-1``; runs before :func:`stimulate_neurons` of the same steps (which
    moves the spike generators on). Returns the new spike-recorder row count."""
    for q in range(pg.conn_rows.shape[0]):
        g = pg.conn_owner[q]
        j = pg.conn_rows[q]
        t = conns.tgt[j]
        if pg.lam[g] <= 0.0 or node_kind[t] != kinds.SPIKE_RECORDER:
            continue
        lo = max(first, pg.t_min[g] + 1)
        hi = min(last, pg.t_max[g] + 1)
        n = draw_poisson(pg, q, g, lo, hi, scratch.ev_steps, scratch.ev_mults)
        li = node_local[t]
        for e in range(n):
            stamp = scratch.ev_steps[e] + 1
            m = scratch.ev_mults[e]
            if sr.t_min[li] < stamp <= sr.t_max[li]:
                n_sr = record_spikes(ev_i, n_sr, li, pg.gid[g], stamp, m)
                sr.n_events[li] += m
    for g in range(sg.gid.shape[0]):
        p = sg.ptr[g] + sg.position[g]
        src = sg.gid[g]
        while p < sg.ptr[g + 1] and sg.stamps[p] <= last:
            stamp = sg.stamps[p]
            m = sg.mults[p]
            if stamp > first and m > 0 and sg.t_min[g] < stamp <= sg.t_max[g]:
                for j in range(conns.ptr[src], conns.ptr[src + 1]):
                    t = conns.tgt[j]
                    li = node_local[t]
                    if node_kind[t] != kinds.SPIKE_RECORDER:
                        continue
                    if sr.t_min[li] < stamp <= sr.t_max[li]:
                        n_sr = record_spikes(ev_i, n_sr, li, src, stamp, m)
                        sr.n_events[li] += m
            p += 1
    return n_sr


@njit(cache=True)
def devices_feed_recorders(node_kind: np.ndarray, pg: Any, sg: Any, conns: Any) -> bool:
    """Whether any poisson or spike generator is connected to a spike recorder."""
    for q in range(pg.conn_rows.shape[0]):
        if node_kind[conns.tgt[pg.conn_rows[q]]] == kinds.SPIKE_RECORDER:
            return True
    for g in range(sg.gid.shape[0]):
        src = sg.gid[g]
        for j in range(conns.ptr[src], conns.ptr[src + 1]):
            if node_kind[conns.tgt[j]] == kinds.SPIKE_RECORDER:
                return True
    return False


@nrt_free
def _weight_row(cols: Any, n_wr: int, wr: Any, model: int, src: int, tgt: int, stamp: int,
                receptor: int, port: int, w: float) -> int:
    """Weight-recorder row for a transmitted spike, if the synapse model has a recorder
    whose window and filters accept it; returns the new row count. ``port`` is the
    connection's row in its table, the ``port`` GetConnections reports (as NEST)."""
    rec = wr.of_model[model]
    if rec >= 0 and wr.t_min[rec] < stamp <= wr.t_max[rec] and wr.sender_ok[rec, src] \
            and wr.target_ok[rec, tgt]:
        cols.wr_rec[n_wr] = rec
        cols.wr_sender[n_wr] = src
        cols.wr_target[n_wr] = tgt
        cols.wr_stamp[n_wr] = stamp
        cols.wr_receptor[n_wr] = receptor
        cols.wr_port[n_wr] = port
        cols.wr_weight[n_wr] = w
        n_wr += 1
    return n_wr


@nrt_free_inline
def deliver_register(ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray,
                     node_local: np.ndarray, reg: Any, conns: Any, stdp: Any, dopa: Any,
                     vt: Any, hist: Any, wr: Any, iaf_buf: np.ndarray, parrot_buf: np.ndarray,
                     cols: Any) -> None:
    """Deliver the neuron spikes of the last full slice, in time order, through every
    connection of their sources (static, stdp_synapse, stdp_dopamine_synapse).

    Multiplicity m is unrolled into m events of multiplicity 1 (NEST's kernel does so for
    neuron-emitted spikes); plastic synapses update their weight for each. Weight-recorder
    rows go to ``cols`` (the caller made room for :func:`weight_rows_bound` of them).
    """
    ring = ks[K_RING]
    tics = ks[K_TICS_PER_STEP]
    n_wr = ks[K_N_WR]
    any_wr = wr.t_min.shape[0] > 0
    for r in range(ks[K_N_REG]):
        src = reg.gid[r]
        stamp = reg.stamp[r]
        t_spike = stamp * tics * ms_per_tic
        base = (stamp - 1) % ring  # every delay is shorter than the ring
        for _ in range(reg.mult[r]):
            for j in range(conns.ptr[src], conns.ptr[src + 1]):
                kind = conns.tgt_kind[j]
                w = conns.weight[j]
                slot = base + conns.delay[j]
                if slot >= ring:
                    slot -= ring
                if kind == kinds.IAF_PSC_ALPHA:  # the hot case, written out
                    iaf_buf[slot, BUF_EX if w > 0.0 else BUF_IN, conns.tgt_local[j]] += w
                elif kind == kinds.SPIKE_RECORDER:
                    continue  # recorders saw the spike when it was emitted
                else:
                    _to_target(kind, conns.tgt_local[j], slot, w, conns.receptor[j], iaf_buf,
                               parrot_buf, vt.buf)
                if any_wr:
                    n_wr = _weight_row(cols, n_wr, wr, conns.synapse_id[j], src, conns.tgt[j],
                                       stamp, conns.receptor[j], j, w)
            for j in range(stdp.ptr[src], stdp.ptr[src + 1]):
                t = stdp.tgt[j]
                w = stdp_synapse.send(
                    j, t_spike, stdp.delay[j] * tics * ms_per_tic, t, stdp.weight, stdp.Kplus,
                    stdp.t_lastspike, stdp.tau_plus, stdp.lam, stdp.alpha, stdp.mu_plus,
                    stdp.mu_minus, stdp.Wmax, hist.t, hist.k, hist.m, hist.count,
                    hist.tau_minus,
                )
                slot = base + stdp.delay[j]
                if slot >= ring:
                    slot -= ring
                _to_target(node_kind[t], node_local[t], slot, w, stdp.receptor[j], iaf_buf,
                           parrot_buf, vt.buf)
                if any_wr:
                    n_wr = _weight_row(cols, n_wr, wr, stdp.synapse_id[j], src, t, stamp,
                                       stdp.receptor[j], j, w)
            for j in range(dopa.ptr[src], dopa.ptr[src + 1]):
                t = dopa.tgt[j]
                model = dopa.synapse_id[j]
                v = dopa.vt_of_model[model]
                w = stdp_dopamine_synapse.send(
                    j, t_spike, dopa.delay[j] * tics * ms_per_tic, t, dopa.weight, dopa.c,
                    dopa.n, dopa.Kplus, dopa.t_last_update, dopa.dopa_index, dopa.common, model,
                    vt.dopa_t, vt.dopa_m, v, vt.dopa_count[v], hist.t, hist.k, hist.m,
                    hist.count, hist.tau_minus,
                )
                slot = base + dopa.delay[j]
                if slot >= ring:
                    slot -= ring
                _to_target(node_kind[t], node_local[t], slot, w, dopa.receptor[j], iaf_buf,
                           parrot_buf, vt.buf)
                if any_wr:
                    n_wr = _weight_row(cols, n_wr, wr, model, src, t, stamp, dopa.receptor[j],
                                       j, w)
    ks[K_N_REG] = 0
    ks[K_N_WR] = n_wr


@nrt_free
def weight_rows_bound(ks: np.ndarray, reg: Any, conns: Any, stdp: Any, dopa: Any) -> int:
    """Most weight-recorder rows that delivering the slice register can write."""
    bound = 0
    for r in range(ks[K_N_REG]):
        src = reg.gid[r]
        out = (conns.ptr[src + 1] - conns.ptr[src]) + (stdp.ptr[src + 1] - stdp.ptr[src]) \
            + (dopa.ptr[src + 1] - dopa.ptr[src])
        bound += reg.mult[r] * out
    return bound


@nrt_free_inline
def trigger_volume_transmitters(ks: np.ndarray, ms_per_tic: float, step: int, dopa: Any,
                                vt: Any, hist: Any, scratch: Any) -> None:
    """At the end of a full slice: every transmitter whose deliver_interval·min_delay
    divides the time updates all its synapses and restarts its dopamine list."""
    md = ks[K_MIN_DELAY]
    tics = ks[K_TICS_PER_STEP]
    t_trig = step * tics * ms_per_tic
    for v in range(vt.gid.shape[0]):
        if step % (vt.deliver_interval[v] * md) != 0:
            continue
        stdp_dopamine_synapse.trigger_all(
            vt.syn_rows[vt.syn_ptr[v]:vt.syn_ptr[v + 1]], t_trig, tics, ms_per_tic, dopa.tgt,
            dopa.delay, dopa.synapse_id, dopa.common, dopa.weight, dopa.c, dopa.n, dopa.Kplus,
            dopa.t_last_update, dopa.dopa_index, vt.dopa_t, vt.dopa_m, v, vt.dopa_count[v],
            hist.t, hist.m, hist.count, scratch.trig, scratch.trig_mult,
        )
        vt.dopa_t[v, 0] = t_trig
        vt.dopa_m[v, 0] = 0.0
        vt.dopa_count[v] = 1


@nrt_free
def _archive(ks: np.ndarray, ms_per_tic: float, gid: int, stamp: int, m: int, hist: Any,
             plastic_in: Any, stdp: Any, dopa: Any) -> None:
    """Archive a spike of a plastic target; when its history row is full, drop what no
    incoming plastic connection can read any more."""
    tics = ks[K_TICS_PER_STEP]
    full = archiving.archive(hist.t, hist.k, hist.m, hist.count, hist.last_spike, hist.k_minus,
                             hist.tau_minus, gid, stamp * tics * ms_per_tic, m)
    if full:
        needed = np.inf  # earliest time any incoming plastic connection may still read
        for q in range(plastic_in.ptr[gid], plastic_in.ptr[gid + 1]):
            j = plastic_in.row[q]
            if plastic_in.table[q] == 0:
                t = stdp.t_lastspike[j] - stdp.delay[j] * tics * ms_per_tic
            else:
                t = dopa.t_last_update[j] - dopa.delay[j] * tics * ms_per_tic
            needed = min(needed, t)
        archiving.prune(hist.t, hist.k, hist.m, hist.count, gid, needed)
        if hist.count[gid] >= hist.t.shape[1]:
            ks[K_HIST_FULL] = 1


@nrt_free
def _recorder_rows_needed(ks: np.ndarray, slot: int, iaf_rows: int, parrot: Any,
                          rec_links: Any, scratch: Any) -> int:
    """Most spike-recorder rows the neurons can write in the step reading ring ``slot``."""
    need = iaf_rows
    for q in range(scratch.parrot_linked.shape[0]):
        i = scratch.parrot_linked[q]
        gid = parrot.gid[i]
        need += parrot.buf[slot, i] * (rec_links.ptr[gid + 1] - rec_links.ptr[gid])
    return need


@nrt_free
def _advance(
    ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray, node_local: np.ndarray,
    iaf: Any, parrot: Any, pg: Any, sg: Any, dc: Any, sr: Any, mm: Any, vt: Any,
    conns: Any, stdp: Any, dopa: Any, wr: Any, hist: Any, plastic_in: Any,
    rec_links: Any, reg: Any, cols: Any, scratch: Any, end: int, one_slice: bool,
    iaf_rows: int,
) -> bool:
    """The step loop from ``ks[K_STEP]`` to ``end`` (or to the end of the current slice if
    ``one_slice``), without reference counting.

    Stops before a step when the spike-recorder columns might overflow (returns True: the
    caller grows them and calls again) and after a step when a spike history row is full
    (``ks[K_HIST_FULL]``).
    """
    md = ks[K_MIN_DELAY]
    ring = ks[K_RING]
    tics = ks[K_TICS_PER_STEP]
    step = ks[K_STEP]
    if one_slice:
        end = min(end, (step // md + 1) * md)
    n_sr = ks[K_N_SR]
    n_mm = ks[K_N_MM]
    sr_capacity = cols.sr_rec.shape[0]
    spiked, spiked_gid, spiked_mult = scratch.spiked, scratch.spiked_gid, scratch.spiked_mult
    values = scratch.values
    full = False
    while step < end and not ks[K_HIST_FULL] and not full:
        if step % md == 0:
            if ks[K_PENDING]:
                if ks[K_N_REG] > 0:
                    deliver_register(ks, ms_per_tic, node_kind, node_local, reg, conns, stdp,
                                     dopa, vt, hist, wr, iaf.buf, parrot.buf, cols)
                ks[K_PENDING] = 0
            ks[K_MM_VISIBLE] = step
        chunk_end = min(end, (step // md + 1) * md)
        if ks[K_STIM_UNTIL] < chunk_end:
            stimulate_neurons(max(step, ks[K_STIM_UNTIL]), chunk_end, ring, node_kind,
                              node_local, iaf.buf, parrot.buf, pg, sg, dc, conns, scratch)
            ks[K_STIM_UNTIL] = chunk_end
        slot = step % ring
        while step < chunk_end:
            if n_sr + _recorder_rows_needed(ks, slot, iaf_rows, parrot, rec_links,
                                            scratch) > sr_capacity:
                full = True
                break
            stamp = step + 1
            # ---- neurons: iaf_psc_alpha first, then parrots
            n_spiked = iaf_psc_alpha.update(iaf.state, iaf.propagators, iaf.refractory_left,
                                            iaf.refractory_counts, iaf.frozen, iaf.buf, slot,
                                            spiked)
            for s in range(n_spiked):
                spiked_gid[s] = iaf.gid[spiked[s]]
                spiked_mult[s] = 1
            n_spiked = parrot_neuron.update(parrot.buf, parrot.gid, parrot.frozen, slot,
                                            spiked_gid, spiked_mult, n_spiked)
            # ---- their spikes: slice register, spike recorders, histories of plastic targets
            for s in range(n_spiked):
                gid = spiked_gid[s]
                m = spiked_mult[s]
                ks[K_SPIKES] += m
                r = ks[K_N_REG]
                reg.gid[r] = gid
                reg.stamp[r] = stamp
                reg.mult[r] = m
                ks[K_N_REG] = r + 1
                for q in range(rec_links.ptr[gid], rec_links.ptr[gid + 1]):
                    rec = rec_links.rec[q]
                    if sr.t_min[rec] < stamp <= sr.t_max[rec]:
                        for _ in range(m):
                            cols.sr_rec[n_sr] = rec
                            cols.sr_sender[n_sr] = gid
                            cols.sr_stamp[n_sr] = stamp
                            n_sr += 1
                        sr.n_events[rec] += m
                if hist.archiving[gid]:
                    _archive(ks, ms_per_tic, gid, stamp, m, hist, plastic_in, stdp, dopa)
                else:
                    hist.last_spike[gid] = stamp * tics * ms_per_tic
            # ---- volume transmitters: dopamine arriving in this step
            for v in range(vt.gid.shape[0]):
                arrived = vt.buf[slot, v]
                if arrived > 0:
                    c = vt.dopa_count[v]
                    vt.dopa_t[v, c] = stamp * tics * ms_per_tic
                    vt.dopa_m[v, c] = float(arrived)
                    vt.dopa_count[v] = c + 1
                    vt.buf[slot, v] = 0
            # ---- multimeters: state at the end of this step, stamp step+1 (the caller made
            # room for every sample of the run)
            for g in range(mm.interval.shape[0]):
                if stamp < mm.offset[g] or (stamp - mm.offset[g]) % mm.interval[g] != 0:
                    continue
                if stamp == mm.skip[g]:
                    continue
                if not (mm.t_min[g] < stamp <= mm.t_max[g]):
                    continue
                for q in range(mm.tgt_ptr[g], mm.tgt_ptr[g + 1]):
                    t = mm.tgt_gid[q]
                    kind = node_kind[t]
                    li = node_local[t]
                    if kind == kinds.IAF_PSC_ALPHA:
                        if iaf.frozen[li]:
                            continue  # a frozen neuron is not updated, so it logs nothing
                        iaf_psc_alpha.sample(iaf.state, li, values)
                    elif kind == kinds.DC_GENERATOR:
                        active = dc.t_min[li] < stamp + 1 <= dc.t_max[li]
                        values[0] = dc.amplitude[li] if active else 0.0
                        values[1] = 0.0
                        values[2] = 0.0
                    else:
                        continue
                    cols.mm_rec[n_mm] = g
                    cols.mm_sender[n_mm] = t
                    cols.mm_stamp[n_mm] = stamp
                    for c in range(MM_VALUES_PER_ROW):
                        cols.mm_vals[n_mm * MM_VALUES_PER_ROW + c] = values[c]
                    n_mm += 1
            step += 1
            slot += 1
            if slot == ring:
                slot = 0
            if step % md == 0:
                ks[K_PENDING] = 1
                if vt.gid.shape[0] > 0:
                    trigger_volume_transmitters(ks, ms_per_tic, step, dopa, vt, hist, scratch)
            if ks[K_HIST_FULL]:
                break
    ks[K_STEP] = step
    ks[K_N_SR] = n_sr
    ks[K_N_MM] = n_mm
    return full


@njit(cache=True)
def _sample_rows_bound(mm: Any, n_steps: int) -> int:
    """Most multimeter rows ``n_steps`` steps can write."""
    bound = 0
    for g in range(mm.interval.shape[0]):
        bound += (mm.tgt_ptr[g + 1] - mm.tgt_ptr[g]) * (n_steps // mm.interval[g] + 1)
    return bound


@njit(cache=True)
def run(
    ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray, node_local: np.ndarray,
    iaf: Any, parrot: Any, pg: Any, sg: Any, dc: Any, sr: Any, mm: Any, vt: Any,
    conns: Any, stdp: Any, dopa: Any, wr: Any, hist: Any, plastic_in: Any,
    rec_links: Any, reg: Any, ev_i: Any, ev_f: Any, n_steps: int,
) -> None:
    """Advance the network by up to ``n_steps`` steps from ``ks[K_STEP]``.

    Makes room in the event buffers and hands the step loop to :func:`_advance` (compiled
    without reference counting). Work that grows buffers per slice (weight-recorder rows,
    stimulators feeding spike recorders) is done here between slices. Returns early (after
    a whole step) when a spike history row needs to grow (``ks[K_HIST_FULL]``); the caller
    grows it and calls again for the remaining steps.
    """
    md = ks[K_MIN_DELAY]
    end = ks[K_STEP] + n_steps
    n_iaf = iaf.state.shape[0]
    n_parrot = parrot.buf.shape[1]
    iaf_rows = np.int64(0)  # spike-recorder rows the iaf neurons can write per step (not a
    # literal 0: Numba would compile _advance a second time for Literal[int](0))
    for i in range(n_iaf):
        iaf_rows += rec_links.ptr[iaf.gid[i] + 1] - rec_links.ptr[iaf.gid[i]]
    n_linked = 0
    parrot_linked = np.empty(n_parrot, np.int64)
    for i in range(n_parrot):
        if rec_links.ptr[parrot.gid[i] + 1] > rec_links.ptr[parrot.gid[i]]:
            parrot_linked[n_linked] = i
            n_linked += 1
    spikes_max = max(n_iaf + n_parrot, 1)
    scratch = Scratch(np.empty(max(n_iaf, 1), np.int64), np.empty(spikes_max, np.int64),
                      np.empty(spikes_max, np.int64), np.empty(md, np.int64),
                      np.empty(md, np.int64), np.empty((5, hist.t.shape[1] + 1)),
                      np.empty(hist.t.shape[1] + 1, np.int64), np.zeros(MM_VALUES_PER_ROW),
                      parrot_linked[:n_linked])
    reserve_sample_rows(ev_i, ev_f, ks[K_N_MM] + _sample_rows_bound(mm, n_steps))
    refresh_inversion_tables(pg)
    any_wr = wr.t_min.shape[0] > 0
    to_recorders = devices_feed_recorders(node_kind, pg, sg, conns)
    one_slice = any_wr or to_recorders
    while ks[K_STEP] < end and not ks[K_HIST_FULL]:
        step = ks[K_STEP]
        if one_slice:
            chunk_end = min(end, (step // md + 1) * md)
            if any_wr and step % md == 0 and ks[K_PENDING]:
                reserve_weight_rows(ev_i, ev_f, ks[K_N_WR] + weight_rows_bound(
                    ks, reg, conns, stdp, dopa))
            if to_recorders and ks[K_STIM_UNTIL] < chunk_end:
                ks[K_N_SR] = stimulate_recorders(max(step, ks[K_STIM_UNTIL]), chunk_end,
                                                 node_kind, node_local, pg, sg, sr, conns,
                                                 ev_i, ks[K_N_SR], scratch)
        cols = event_columns(ev_i, ev_f)
        full = _advance(ks, ms_per_tic, node_kind, node_local, iaf, parrot, pg, sg, dc, sr,
                        mm, vt, conns, stdp, dopa, wr, hist, plastic_in, rec_links, reg, cols,
                        scratch, end, one_slice, iaf_rows)
        if full:
            reserve_spike_rows(ev_i, 2 * cols.sr_rec.shape[0])
    ks[K_SR_CAPACITY] = ev_i[EV_SR_REC].shape[0]
    ks[K_MM_CAPACITY] = ev_i[EV_MM_REC].shape[0]
