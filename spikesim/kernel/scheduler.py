"""The parts of the compiled run loop that do not depend on the neuron models: the arrays
of the devices and synapses, the event buffers of the recorders, Poisson draws, the volume
transmitters' trigger, spike archiving.

The step loop itself (``_advance`` and ``run``) is assembled per set of neuron models from
the template ``spikesim/kernel/loop.py`` (:mod:`spikesim.kernel.assemble`); it calls the
functions here. All per-kind arrays arrive as named tuples of numpy arrays.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np
from numba import njit, uint64
from numba.typed import List

from spikesim.kernel import kinds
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
from spikesim.synapses import stdp_dopamine_synapse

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
K_MM_WIDTH = 15  # values per multimeter row: the most recordables of any model
# 1 + the number of spike entries of a step whose neurons were updated but whose spike
# recorder rows did not fit (the step loop returned for more room); 0 if none
K_UPDATED = 16
K_SR_NEED = 17  # rows the spike-recorder columns need when the step loop returned for room
K_THREADS = 18  # local_num_threads: the loop divides the targets into this many ranges
K_SIZE = 19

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
#: incoming plastic connections per node (CSR): table (place of the plug-in in the loop's
#: ``plastic`` tuple, -1 for stdp_dopamine_synapse) and row, for pruning
PlasticIn = namedtuple("PlasticIn", ["ptr", "table", "row"])
#: spike recorders of each neuron (CSR: ``ptr`` by node id, ``rec`` the recorder's local
#: index)
RecorderLinks = namedtuple("RecorderLinks", ["ptr", "rec"])
Register = namedtuple("Register", ["gid", "stamp", "mult"])
# Event buffers live in two numba typed Lists (int64 columns and float64 columns) that
# ``run`` grows between pieces of the step loop; the loop writes into the columns as they
# are (EventColumns). Rows: spike recorder (rec, sender, stamp); multimeter (rec, sender,
# stamp) with ks[K_MM_WIDTH] values per row in EVF_MM_VALS; weight recorder (rec, sender,
# target, stamp, receptor, port) with the weight in EVF_WR_WEIGHT.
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
#: the event columns as one tuple, for the loop compiled without reference counting
EventColumns = namedtuple(
    "EventColumns",
    ["sr_rec", "sr_sender", "sr_stamp", "mm_rec", "mm_sender", "mm_stamp", "mm_vals",
     "wr_rec", "wr_sender", "wr_target", "wr_stamp", "wr_receptor", "wr_port", "wr_weight"],
)
#: work arrays of one ``run`` call: spikes of one step (node id, multiplicity), one slice
#: of poisson events (steps, multiplicities), the dopamine trigger's plan, a multimeter
#: sample
Scratch = namedtuple(
    "Scratch",
    ["spiked_gid", "spiked_mult", "ev_steps", "ev_mults", "trig", "trig_mult", "values",
     # with threads: the first node id of each thread's targets (and the end), each
     # thread's scratch for Poisson draws, the spikes of each (model, thread) in a step
     "bounds", "thread_steps", "thread_mults", "part_counts"],
)


def new_event_buffers(width: int) -> tuple[Any, Any]:
    """Empty event buffers (typed Lists of int64 and float64 arrays) for multimeter rows of
    ``width`` values."""
    return _new_event_buffers(N_EV_INT, 1024, width)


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
def reserve_sample_rows(ev_i: Any, ev_f: Any, need: int, width: int) -> None:
    """Make room for ``need`` rows of ``width`` values in every multimeter column."""
    for c in (EV_MM_REC, EV_MM_SENDER, EV_MM_STAMP):
        _column(ev_i, np.int64(c), need)
    _column(ev_f, np.int64(EVF_MM_VALS), need * width)


@njit(cache=True)
def event_columns(ev_i: Any, ev_f: Any) -> EventColumns:
    """The current event columns, for the ``nrt_free`` loop."""
    return EventColumns(ev_i[EV_SR_REC], ev_i[EV_SR_SENDER], ev_i[EV_SR_STAMP],
                        ev_i[EV_MM_REC], ev_i[EV_MM_SENDER], ev_i[EV_MM_STAMP],
                        ev_f[EVF_MM_VALS], ev_i[EV_WR_REC], ev_i[EV_WR_SENDER],
                        ev_i[EV_WR_TARGET], ev_i[EV_WR_STAMP], ev_i[EV_WR_RECEPTOR],
                        ev_i[EV_WR_PORT], ev_f[EVF_WR_WEIGHT])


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


@njit(cache=True)
def sample_rows_bound(mm: Any, n_steps: int) -> int:
    """Most multimeter rows ``n_steps`` steps can write."""
    bound = 0
    for g in range(mm.interval.shape[0]):
        bound += (mm.tgt_ptr[g + 1] - mm.tgt_ptr[g]) * (n_steps // mm.interval[g] + 1)
    return bound
