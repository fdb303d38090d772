# ruff: noqa: F821
"""The template of the compiled step loop; :mod:`spikesim.kernel.assemble` makes one module
per set of models from it. Not imported as it is.

The assembled module holds the generated dispatch over the neuron models of the network
(the names this file uses without defining them: ``update_neurons``, ``spike_to_neuron``,
``spike_to_node`` (neurons and volume transmitters), ``device_events_to_neuron``,
``current_to_neuron``, ``sample_neuron``; over the spike generators in use:
``spike_generators_to_neurons``, ``spike_generators_to_recorders``; over the train
generators in use: ``trains_to_neurons``, ``trains_to_recorders``, ``prepare_trains``; over
the current generators in use: ``currents_to_neurons``, ``sample_current_generator``; over
the synapse plug-ins with connections: ``deliver_plastic``, ``plastic_out_degree``,
``history_needed_by``; and the thread-parallel ``update_in_parallel``,
``deliver_in_parallel`` and ``trains_in_parallel``), so the loop compiles only the models
in use and calls their kernels as if written out here, and the network's features as
constants (``DOPAMINE``, ``PLASTIC``, ``WEIGHT_RECORDERS``, ``MULTIMETERS``,
``DEVICES_TO_RECORDERS``, ``THREADS``, ``STATIC_CODES``): Numba drops the branches of a
feature the network lacks before typing them, so their code is not compiled either.
``neurons`` is the tuple of the models' kernel arrays (``NeuronKind.kernel_arrays``), in
kind order; ``generators``, ``trains`` and ``currents`` those of the spike, train and
current generators; ``streams`` and ``rec_streams`` hold, per train generator model, the
streams (``rng.TrainStreams``) of its connections to neurons and to spike recorders.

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

The step loop (:func:`_advance`) is compiled without reference counting (see
:mod:`spikesim.kernel.jit`); :func:`run` around it makes room in the event buffers.
"""

from typing import Any

import numpy as np
from numba import njit

from spikesim.kernel import archiving, kinds
from spikesim.kernel.jit import nrt_free, nrt_free_inline
from spikesim.kernel.numerics import EXP_MEMO_LEN
from spikesim.kernel.scheduler import (
    K_HIST_FULL,
    K_MIN_DELAY,
    K_MM_VISIBLE,
    K_MM_WIDTH,
    K_N_MM,
    K_N_REG,
    K_N_SR,
    K_N_WR,
    K_PENDING,
    K_RING,
    K_SPIKES,
    K_SR_NEED,
    K_STEP,
    K_STIM_UNTIL,
    K_THREADS,
    K_TICS_PER_STEP,
    K_UPDATED,
    EventColumns,
    Scratch,
    _weight_row,
    record_spikes,
    sample_rows_bound,
    trigger_volume_transmitters,
    with_room,
)
from spikesim.synapses import stdp_dopamine_synapse

# ---- GENERATED DISPATCH (assemble.py puts the dispatch of the neuron models here) ----


@nrt_free_inline
def static_values(conns: Any, j: int) -> int:
    """Where static row ``j``'s weight, delay, receptor and synapse id are in their columns:
    at its code (STATIC_CODES: the columns hold one value per combination) or at ``j``."""
    if STATIC_CODES:
        return conns.code[j]
    return j


@nrt_free
def trains_range(first: int, last: int, ring: int, node_kind: np.ndarray,
                 node_local: np.ndarray, neurons: Any, trains: Any, streams: Any, conns: Any,
                 scratch: Any, c: int) -> None:
    """The trains of thread ``c``'s targets (``scratch.bounds``), drawn into its own scratch
    rows (called by the generated ``trains_in_parallel``)."""
    trains_to_neurons(trains, streams, first, last, ring, node_kind, node_local, neurons,
                      conns, scratch.thread_steps[c], scratch.thread_mults[c],
                      scratch.bounds[c], scratch.bounds[c + 1])


@nrt_free_inline
def stimulate_neurons(first: int, last: int, ring: int, node_kind: np.ndarray,
                      node_local: np.ndarray, neurons: Any, trains: Any, streams: Any,
                      generators: Any, currents: Any, conns: Any, scratch: Any) -> None:
    """Events of all stimulators to neurons for update steps ``first … last-1`` (within one
    slice); events to spike recorders are the job of ``trains_to_recorders`` and
    ``spike_generators_to_recorders``, called before this for the same steps.

    Devices hand their events to the targets at once; since every delay is at least one
    slice long, writing a whole slice's device events at its start fills only ring slots
    that no target has read yet.
    """
    # train generators: a train of its own to each target, drawn from the connection's stream
    if THREADS:
        trains_in_parallel(first, last, ring, node_kind, node_local, neurons, trains, streams,
                           conns, scratch)
    else:
        trains_to_neurons(trains, streams, first, last, ring, node_kind, node_local, neurons,
                          conns, scratch.ev_steps, scratch.ev_mults, 0, node_kind.shape[0])
    # spike generators: their spikes with stamps first+1 … last
    spike_generators_to_neurons(generators, first, last, ring, node_kind, node_local, neurons,
                                conns)
    # current generators: update step k is active when t_min < k+2 <= t_max
    currents_to_neurons(currents, first, last, ring, node_kind, node_local, neurons, conns)


@nrt_free_inline
def deliver_register(ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray,
                     node_local: np.ndarray, reg: Any, conns: Any, plastic: Any, dopa: Any,
                     vt: Any, hist: Any, wr: Any, neurons: Any, cols: Any,
                     bounds: np.ndarray, memos: np.ndarray) -> None:
    """Deliver the neuron spikes of the last full slice, in time order, through every
    connection of their sources (static, the synapse plug-ins, stdp_dopamine_synapse).

    Multiplicity m is unrolled into m events of multiplicity 1 (NEST's kernel does so for
    neuron-emitted spikes); plastic synapses update their weight for each. Weight-recorder
    rows go to ``cols`` (the caller made room for ``weight_rows_bound`` of them).
    Plastic synapses connect neurons only (Connect checks it).

    With threads (``THREADS``; not with weight recorders or stdp_dopamine_synapse, whose
    rows and trigger lists are shared) thread c delivers to the targets with node ids in
    ``bounds[c] … bounds[c+1]-1``: every target sees its events in the same order for every
    thread count, so the results do not depend on it. ``memos[c]``: thread c's exponential
    memo (``numerics.memo_exp``).
    """
    any_wr = wr.t_min.shape[0] > 0
    if THREADS and not (WEIGHT_RECORDERS and any_wr) and not DOPAMINE:
        deliver_in_parallel(ks, ms_per_tic, node_kind, node_local, reg, conns, plastic, dopa,
                            vt, hist, wr, neurons, cols, bounds, memos)
    else:
        n_wr = ks[K_N_WR]
        for r in range(ks[K_N_REG]):
            n_wr = _deliver_spike(ks, ms_per_tic, node_kind, node_local, reg, r, conns,
                                  plastic, dopa, vt, hist, wr, neurons, cols, n_wr, any_wr, 0,
                                  node_kind.shape[0], memos[0])
        ks[K_N_WR] = n_wr
    ks[K_N_REG] = 0


@nrt_free
def deliver_range(ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray,
                  node_local: np.ndarray, reg: Any, conns: Any, plastic: Any, dopa: Any,
                  vt: Any, hist: Any, wr: Any, neurons: Any, cols: Any, lo: int,
                  hi: int, memo: np.ndarray) -> None:
    """The register delivered to targets ``lo … hi-1``, one thread's share (called by the
    generated ``deliver_in_parallel``; ``memo``: the thread's exponential memo)."""
    for r in range(ks[K_N_REG]):
        _deliver_spike(ks, ms_per_tic, node_kind, node_local, reg, r, conns, plastic, dopa, vt,
                       hist, wr, neurons, cols, 0, False, lo, hi, memo)


@nrt_free_inline
def _deliver_spike(ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray,
                   node_local: np.ndarray, reg: Any, r: int, conns: Any, plastic: Any,
                   dopa: Any, vt: Any, hist: Any, wr: Any, neurons: Any, cols: Any, n_wr: int,
                   any_wr: bool, lo: int, hi: int, memo: np.ndarray) -> int:
    """Register entry ``r`` through the connections to targets ``lo … hi-1`` (``memo``: the
    exponential memo of the plastic synapses); returns the weight-recorder row count."""
    ring = ks[K_RING]
    tics = ks[K_TICS_PER_STEP]
    src = reg.gid[r]
    stamp = reg.stamp[r]
    t_spike = stamp * tics * ms_per_tic
    base = (stamp - 1) % ring  # every delay is shorter than the ring
    for _ in range(reg.mult[r]):
        for j in range(conns.ptr[src], conns.ptr[src + 1]):
            t = conns.tgt[j]
            if THREADS and (t < lo or t >= hi):
                continue  # another thread's target
            v = static_values(conns, j)
            w = conns.weight[v]
            slot = base + conns.delay[v]
            if slot >= ring:
                slot -= ring
            if not spike_to_node(neurons, vt.buf, conns.kind_of[t], conns.local_of[t], slot, w,
                                 conns.receptor[v]):
                continue  # spike recorders saw the spike when it was emitted
            if WEIGHT_RECORDERS and any_wr:
                n_wr = _weight_row(cols, n_wr, wr, conns.synapse_id[v], src, t, stamp,
                                   conns.receptor[v], j, w)
        n_wr = deliver_plastic(plastic, neurons, node_kind, node_local, src, stamp, t_spike,
                               base, ring, tics, ms_per_tic, hist, wr, cols, n_wr, any_wr, lo,
                               hi, memo)
        if DOPAMINE:
            for j in range(dopa.ptr[src], dopa.ptr[src + 1]):
                t = dopa.tgt[j]
                model = dopa.synapse_id[j]
                v = dopa.vt_of_model[model]
                w = stdp_dopamine_synapse.send(
                    j, t_spike, dopa.delay[j] * tics * ms_per_tic, t, dopa.weight,
                    dopa.c, dopa.n, dopa.Kplus, dopa.t_last_update, dopa.dopa_index,
                    dopa.common, model, vt.dopa_t, vt.dopa_m, v, vt.dopa_count[v], hist,
                    dopa.memo_key, dopa.memo_val, memo,
                )
                slot = base + dopa.delay[j]
                if slot >= ring:
                    slot -= ring
                spike_to_neuron(neurons, node_kind[t], node_local[t], slot, w, 1,
                                dopa.receptor[j])
                if WEIGHT_RECORDERS and any_wr:
                    n_wr = _weight_row(cols, n_wr, wr, model, src, t, stamp,
                                       dopa.receptor[j], j, w)
    return n_wr


@nrt_free
def weight_rows_bound(ks: np.ndarray, reg: Any, conns: Any, plastic: Any, dopa: Any) -> int:
    """Most weight-recorder rows that delivering the slice register can write."""
    bound = 0
    for r in range(ks[K_N_REG]):
        src = reg.gid[r]
        out = (conns.ptr[src + 1] - conns.ptr[src]) + plastic_out_degree(plastic, src) \
            + (dopa.ptr[src + 1] - dopa.ptr[src])
        bound += reg.mult[r] * out
    return bound


@nrt_free
def _archive(ks: np.ndarray, ms_per_tic: float, gid: int, stamp: int, m: int, hist: Any,
             plastic_in: Any, plastic: Any, dopa: Any) -> None:
    """Archive a spike of a plastic target; when its history row is full, drop what no
    incoming plastic connection can read any more."""
    tics = ks[K_TICS_PER_STEP]
    full = archiving.archive(hist.t, hist.k, hist.m, hist.count, hist.last_spike, hist.k_minus,
                             hist.tau_minus, hist.before_last, gid, stamp * tics * ms_per_tic,
                             m)
    if full:
        needed = np.inf  # earliest time any incoming plastic connection may still read
        for q in range(plastic_in.ptr[gid], plastic_in.ptr[gid + 1]):
            j = plastic_in.row[q]
            code = plastic_in.table[q]
            if code < 0:
                t = dopa.t_last_update[j] - dopa.delay[j] * tics * ms_per_tic
            else:
                t = history_needed_by(plastic, code, j, tics, ms_per_tic)
            needed = min(needed, t)
        archiving.prune(hist.t, hist.k, hist.m, hist.count, gid, needed)
        if hist.count[gid] >= hist.t.shape[1]:
            ks[K_HIST_FULL] = 1


@nrt_free
def _spike_rows(n_spiked: int, spiked_gid: np.ndarray, spiked_mult: np.ndarray,
                rec_links: Any, sr: Any, stamp: int) -> int:
    """Spike-recorder rows the spikes of one step (stamp ``stamp``) write."""
    rows = 0
    for s in range(n_spiked):
        gid = spiked_gid[s]
        for q in range(rec_links.ptr[gid], rec_links.ptr[gid + 1]):
            rec = rec_links.rec[q]
            if sr.t_min[rec] < stamp <= sr.t_max[rec]:
                rows += spiked_mult[s]
    return rows


@nrt_free
def _advance(
    ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray, node_local: np.ndarray,
    neurons: Any, trains: Any, streams: Any, generators: Any, currents: Any, sr: Any,
    mm: Any, vt: Any, conns: Any, plastic: Any, dopa: Any, wr: Any, hist: Any,
    plastic_in: Any, rec_links: Any, reg: Any, cols: Any, scratch: Any, end: int,
    one_slice: bool,
) -> bool:
    """The step loop from ``ks[K_STEP]`` to ``end`` (or to the end of the current slice if
    ``one_slice``), without reference counting.

    Returns True when the spikes of a step do not fit into the spike-recorder columns: the
    neurons are updated, their spikes wait in ``scratch`` (``ks[K_UPDATED]``), and the caller
    grows the columns to ``ks[K_SR_NEED]`` rows and calls again, which goes on with those
    spikes. Stops after a step when a spike history row is full (``ks[K_HIST_FULL]``).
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
    spiked_gid, spiked_mult = scratch.spiked_gid, scratch.spiked_mult
    values = scratch.values
    width = values.shape[0]
    full = False
    while step < end and not ks[K_HIST_FULL] and not full:
        if step % md == 0:
            if ks[K_PENDING]:
                if ks[K_N_REG] > 0:
                    deliver_register(ks, ms_per_tic, node_kind, node_local, reg, conns,
                                     plastic, dopa, vt, hist, wr, neurons, cols,
                                     scratch.bounds, scratch.exp_memos)
                ks[K_PENDING] = 0
            ks[K_MM_VISIBLE] = step
        chunk_end = min(end, (step // md + 1) * md)
        if ks[K_STIM_UNTIL] < chunk_end:
            stimulate_neurons(max(step, ks[K_STIM_UNTIL]), chunk_end, ring, node_kind,
                              node_local, neurons, trains, streams, generators, currents,
                              conns, scratch)
            ks[K_STIM_UNTIL] = chunk_end
        slot = step % ring
        while step < chunk_end:
            stamp = step + 1
            # ---- neurons, model by model in kind order (unless done before the caller made
            # room for their spikes)
            if ks[K_UPDATED] > 0:
                n_spiked = ks[K_UPDATED] - 1
                ks[K_UPDATED] = 0
            elif THREADS:
                n_spiked = update_in_parallel(neurons, slot, spiked_gid, spiked_mult,
                                              scratch.part_counts)
            else:
                n_spiked = update_neurons(neurons, slot, spiked_gid, spiked_mult)
            rows = _spike_rows(n_spiked, spiked_gid, spiked_mult, rec_links, sr, stamp)
            if n_sr + rows > sr_capacity:
                ks[K_UPDATED] = n_spiked + 1
                ks[K_SR_NEED] = n_sr + rows
                full = True
                break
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
                        n_sr = record_spikes(cols, n_sr, rec, gid, stamp, m)
                        sr.n_events[rec] += m
                if PLASTIC and hist.archiving[gid]:
                    _archive(ks, ms_per_tic, gid, stamp, m, hist, plastic_in, plastic, dopa)
                else:
                    hist.last_spike[gid] = stamp * tics * ms_per_tic
            # ---- volume transmitters: dopamine arriving in this step
            for v in range(vt.gid.shape[0] if DOPAMINE else 0):
                arrived = vt.buf[slot, v]
                if arrived > 0:
                    c = vt.dopa_count[v]
                    vt.dopa_t[v, c] = stamp * tics * ms_per_tic
                    vt.dopa_m[v, c] = float(arrived)
                    vt.dopa_count[v] = c + 1
                    vt.buf[slot, v] = 0
            # ---- multimeters: state at the end of this step, stamp step+1 (the caller made
            # room for every sample of the run)
            for g in range(mm.interval.shape[0] if MULTIMETERS else 0):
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
                    values[:] = 0.0  # what the target does not record stays 0
                    if kind < kinds.FIRST_NEURON_KIND:
                        if not sample_current_generator(currents, kind, li, stamp, values):
                            continue
                    elif not sample_neuron(neurons, kind, li, values):
                        continue
                    cols.mm_rec[n_mm] = g
                    cols.mm_sender[n_mm] = t
                    cols.mm_stamp[n_mm] = stamp
                    for c in range(width):
                        cols.mm_vals[n_mm * width + c] = values[c]
                    n_mm += 1
            step += 1
            slot += 1
            if slot == ring:
                slot = 0
            if step % md == 0:
                ks[K_PENDING] = 1
                if DOPAMINE and vt.gid.shape[0] > 0:
                    trigger_volume_transmitters(ks, ms_per_tic, step, dopa, vt, hist, scratch)
            if ks[K_HIST_FULL]:
                break
    ks[K_STEP] = step
    ks[K_N_SR] = n_sr
    ks[K_N_MM] = n_mm
    return full


@njit(cache=True)
def run(
    ks: np.ndarray, ms_per_tic: float, node_kind: np.ndarray, node_local: np.ndarray,
    neurons: Any, trains: Any, streams: Any, rec_streams: Any, generators: Any,
    currents: Any, sr: Any, mm: Any, vt: Any, conns: Any, plastic: Any, dopa: Any, wr: Any,
    hist: Any, plastic_in: Any, rec_links: Any, reg: Any, cols: EventColumns, n_steps: int,
) -> EventColumns:
    """Advance the network by up to ``n_steps`` steps from ``ks[K_STEP]``; return the
    event columns (``cols``, or bigger copies where they needed room).

    Makes room in the event columns and hands the step loop to :func:`_advance` (compiled
    without reference counting). Work that grows columns per slice (weight-recorder rows,
    stimulators feeding spike recorders) is done here between slices. Returns early (after
    a whole step) when a spike history row needs to grow (``ks[K_HIST_FULL]``); the caller
    grows it and calls again for the remaining steps.
    """
    md = ks[K_MIN_DELAY]
    end = ks[K_STEP] + n_steps
    width = ks[K_MM_WIDTH]
    spikes_max = max(node_kind.shape[0], 1)  # at most one entry per neuron and step
    n_threads = max(ks[K_THREADS], 1) if THREADS else 1
    bounds = np.empty(n_threads + 1, np.int64)
    for c in range(n_threads + 1):  # node ids split into equal ranges
        bounds[c] = c * node_kind.shape[0] // n_threads
    # each thread's scratch row padded to whole cache lines of its own (no false sharing)
    row = (md + 7) // 8 * 8 + 8
    scratch = Scratch(np.empty(spikes_max, np.int64), np.empty(spikes_max, np.int64),
                      np.empty(md, np.int64), np.empty(md, np.int64),
                      np.empty((5, hist.t.shape[1] + 1)),
                      np.empty(hist.t.shape[1] + 1, np.int64),
                      np.empty(vt.syn_rows.shape[0], np.int64), np.zeros(width), bounds,
                      np.empty((n_threads, row), np.int64), np.empty((n_threads, row), np.int64),
                      np.zeros((len(neurons), n_threads), np.int64),
                      np.full((n_threads, 2, EXP_MEMO_LEN if len(plastic) or DOPAMINE else 0),
                              np.nan))
    if MULTIMETERS:
        cols = with_room(cols, 0, ks[K_N_MM] + sample_rows_bound(mm, n_steps), width, 0)
    prepare_trains(trains)
    any_wr = WEIGHT_RECORDERS and wr.t_min.shape[0] > 0
    one_slice = any_wr or DEVICES_TO_RECORDERS
    while ks[K_STEP] < end and not ks[K_HIST_FULL]:
        step = ks[K_STEP]
        if one_slice:
            chunk_end = min(end, (step // md + 1) * md)
            if WEIGHT_RECORDERS and any_wr and step % md == 0 and ks[K_PENDING]:
                cols = with_room(cols, 0, 0, width, ks[K_N_WR] + weight_rows_bound(
                    ks, reg, conns, plastic, dopa))
            if DEVICES_TO_RECORDERS and ks[K_STIM_UNTIL] < chunk_end:
                # before stimulate_neurons of the same steps moves the generators on
                first = max(step, ks[K_STIM_UNTIL])
                cols, n_sr = trains_to_recorders(trains, rec_streams, first, chunk_end,
                                                 node_local, sr, conns, cols, ks[K_N_SR],
                                                 scratch.ev_steps, scratch.ev_mults)
                cols, n_sr = spike_generators_to_recorders(generators, first, chunk_end,
                                                           node_kind, node_local, sr, conns,
                                                           cols, n_sr)
                ks[K_N_SR] = n_sr
        full = _advance(ks, ms_per_tic, node_kind, node_local, neurons, trains, streams,
                        generators, currents, sr, mm, vt, conns, plastic, dopa, wr, hist,
                        plastic_in, rec_links, reg, cols, scratch, end, one_slice)
        if full:
            cols = with_room(cols, max(2 * cols.sr_rec.shape[0], ks[K_SR_NEED]), 0, width, 0)
    return cols
