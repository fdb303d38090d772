"""The parts of the compiled run loop that do not depend on the neuron models: the arrays
of the devices and synapses, the event buffers of the recorders, the volume transmitters'
trigger, spike archiving.

The step loop itself (``_advance`` and ``run``) is assembled per set of neuron models from
the template ``spikesim/kernel/loop.py`` (:mod:`spikesim.kernel.assemble`); it calls the
functions here. All per-kind arrays arrive as named tuples of numpy arrays.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np
from numba import njit

from spikesim.kernel.jit import nrt_free, nrt_free_inline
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
K_STIM_UNTIL = 9  # stimulator events are generated up to this step
K_HIST_FULL = 10  # set when a spike history row is full: the run stops to let it grow
K_TICS_PER_STEP = 11
K_SPIKES = 12  # spikes (with multiplicity) the neurons emitted in this Run (NEST's counter)
K_MM_WIDTH = 13  # values per multimeter row: the most recordables of any model
# 1 + the number of spike entries of a step whose neurons were updated but whose spike
# recorder rows did not fit (the step loop returned for more room); 0 if none
K_UPDATED = 14
K_SR_NEED = 15  # rows the spike-recorder columns need when the step loop returned for room
K_THREADS = 16  # local_num_threads: the loop divides the targets into this many ranges
K_SIZE = 17

RecorderArrays = namedtuple("RecorderArrays", ["t_min", "t_max", "n_events"])
MultimeterArrays = namedtuple(
    "MultimeterArrays",
    ["interval", "offset", "skip", "t_min", "t_max", "tgt_ptr", "tgt_gid"]
)
StaticConns = namedtuple(
    "StaticConns",
    # code: every row's code into weight … synapse_id, which then hold one value per
    # combination (STATIC_CODES; else no codes and one value per row); kind_of/local_of:
    # kind and local index of every node id (int16/int32: fewer bytes in the caches)
    ["ptr", "tgt", "code", "weight", "delay", "receptor", "synapse_id", "kind_of",
     "local_of"],
)
DopaConns = namedtuple(
    "DopaConns",
    ["ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "c", "n", "Kplus",
     "t_last_update", "dopa_index", "common", "vt_of_model",
     # the memo of decay factors per synapse model (stdp_dopamine_synapse.new_memo)
     "memo_key", "memo_val"],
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
# Event columns of the recorders, plain numpy arrays in one named tuple: ``run`` grows them
# (a bigger copy) where a piece of the step loop needs room and returns the tuple it ended
# with. Rows: spike recorder (rec, sender, stamp); multimeter (rec, sender, stamp) with
# ks[K_MM_WIDTH] values per row in ``mm_vals``; weight recorder (rec, sender, target,
# stamp, receptor, port) with the weight in ``wr_weight``.
EventColumns = namedtuple(
    "EventColumns",
    ["sr_rec", "sr_sender", "sr_stamp", "mm_rec", "mm_sender", "mm_stamp", "mm_vals",
     "wr_rec", "wr_sender", "wr_target", "wr_stamp", "wr_receptor", "wr_port", "wr_weight"],
)
#: work arrays of one ``run`` call: spikes of one step (node id, multiplicity), one slice
#: of train-generator events (steps, multiplicities), the dopamine trigger's plan and the
#: rows it sets aside (one per transmitter row), a multimeter sample
Scratch = namedtuple(
    "Scratch",
    ["spiked_gid", "spiked_mult", "ev_steps", "ev_mults", "trig", "trig_mult", "trig_rows",
     "values",
     # with threads: the first node id of each thread's targets (and the end), each
     # thread's scratch for Poisson draws, the spikes of each (model, thread) in a step
     "bounds", "thread_steps", "thread_mults", "part_counts",
     # per thread, the exponential memo of the plastic synapses (numerics.memo_exp)
     "exp_memos"],
)


def new_event_columns(width: int, rows: int = 1024) -> EventColumns:
    """Empty event columns with room for ``rows`` rows of each recorder type (multimeter
    rows of ``width`` values)."""
    ints = [np.zeros(rows, np.int64) for _ in range(len(EventColumns._fields) - 2)]
    return EventColumns(*ints[:6], np.zeros(rows * width), *ints[6:],
                        np.zeros(rows))


@njit(cache=True)
def _grown(arr: np.ndarray, need: int) -> np.ndarray:
    """``arr`` if it has ``need`` entries, else a copy with room for max(need, 2·len).
    The copy is an explicit loop: a slice assignment would compile Numba's shape-mismatch
    error message (about 2 s on a fresh machine)."""
    if need <= arr.shape[0]:
        return arr
    out = np.empty(max(need, 2 * arr.shape[0]), arr.dtype)
    for i in range(arr.shape[0]):
        out[i] = arr[i]
    return out


@njit(cache=True)
def with_room(cols: EventColumns, spike_rows: int, sample_rows: int, width: int,
              weight_rows: int) -> EventColumns:
    """``cols`` with room for ``spike_rows`` spike-recorder rows, ``sample_rows`` multimeter
    rows of ``width`` values and ``weight_rows`` weight-recorder rows (columns that have it
    are kept as they are)."""
    return EventColumns(
        _grown(cols.sr_rec, spike_rows), _grown(cols.sr_sender, spike_rows),
        _grown(cols.sr_stamp, spike_rows), _grown(cols.mm_rec, sample_rows),
        _grown(cols.mm_sender, sample_rows), _grown(cols.mm_stamp, sample_rows),
        _grown(cols.mm_vals, sample_rows * width), _grown(cols.wr_rec, weight_rows),
        _grown(cols.wr_sender, weight_rows), _grown(cols.wr_target, weight_rows),
        _grown(cols.wr_stamp, weight_rows), _grown(cols.wr_receptor, weight_rows),
        _grown(cols.wr_port, weight_rows), _grown(cols.wr_weight, weight_rows))


@nrt_free_inline
def record_spikes(cols: EventColumns, n: int, rec: int, sender: int, stamp: int, m: int) -> int:
    """Write ``m`` spike-recorder rows after row ``n`` (the columns have room); return the
    new row count."""
    for r in range(n, n + m):
        cols.sr_rec[r] = rec
        cols.sr_sender[r] = sender
        cols.sr_stamp[r] = stamp
    return n + m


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
            hist.t, hist.m, hist.count, scratch.trig, scratch.trig_mult, dopa.memo_key,
            dopa.memo_val, scratch.trig_rows,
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
