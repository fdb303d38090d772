"""Assemble the compiled step loop from the models a network contains.

The loop's source is the template ``loop.py`` with a generated dispatch put in at its marker
line: one branch per neuron model in use, calling that model's kernels (see
:class:`~spikesim.models.base.NeuronKind` for the contract), and the network's features as
constants (a network without plastic synapses compiles none of their code). The module is written to
Numba's cache folder under a name made of a hash of everything it compiles from (the
template, the dispatch, spikesim's sources and the source files of the models), imported
from there, and cached by Numba like any module: a network that uses only
``iaf_psc_alpha`` compiles ``iaf_psc_alpha``'s kernels and no other neuron model's.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from pathlib import Path
from types import ModuleType
from typing import Any

import numba

from spikesim import _numba_cache
from spikesim.kernel import kinds

MARKER = "# ---- GENERATED DISPATCH"
_TEMPLATE = Path(__file__).with_name("loop.py")
#: the loop module of each (models, synapse plug-ins, features) combination of this process
_loaded: dict[tuple[Any, ...], ModuleType] = {}


#: the network features the loop is specialised for (see loop.py)
FEATURES = ("DOPAMINE", "PLASTIC", "WEIGHT_RECORDERS", "MULTIMETERS",
            "DEVICES_TO_RECORDERS", "THREADS", "STATIC_CODES")


def _function(header: str, body: list[str]) -> list[str]:
    """Source lines of one inlined dispatch function."""
    return ["", "", "@nrt_free_inline", f"def {header}:", *[f"    {line}" for line in body]]


def _branches(var: str, cases: list[tuple[int, list[str]]], fallback: str) -> list[str]:
    """``if var == value: body`` for each case, then ``fallback``."""
    lines = []
    for k, (value, body) in enumerate(cases):
        lines.append(f"{'if' if k == 0 else 'elif'} {var} == {value}:")
        lines += [f"    {line}" for line in body]
    return [*lines, fallback]


def _parallel_source(n_models: int, n_synapses: int, n_trains: int) -> list[str]:
    """The thread-parallel parts: one ``prange`` iteration per range of neurons calls each
    model's ``update`` for its range (``update_in_parallel``, which then puts the spikes in
    the order of one thread), and one per range of targets the template's
    ``deliver_range`` / ``trains_range``.

    Numba's parallel loops take named tuples of arrays as arguments but not tuples of them,
    so ``neurons``, ``plastic``, ``trains`` and ``streams`` are passed element by element and
    rebuilt in the loop body; the body calls an ordinary (not inlined) function, since an
    inlined callee that gets such a rebuilt tuple was seen to write nothing (Numba 0.6x)."""
    neuron_args = "".join(f", n{i}" for i in range(n_models))
    plastic_args = "".join(f", p{i}" for i in range(n_synapses))
    train_args = "".join(f", tr{i}, st{i}" for i in range(n_trains))
    neurons = "(" + "".join(f"n{i}, " for i in range(n_models)) + ")"
    plastic = "(" + "".join(f"p{i}, " for i in range(n_synapses)) + ")"
    trains = "(" + "".join(f"tr{i}, " for i in range(n_trains)) + ")"
    streams = "(" + "".join(f"st{i}, " for i in range(n_trains)) + ")"
    unpack_n = "".join(f", neurons[{i}]" for i in range(n_models))
    unpack_p = "".join(f", plastic[{i}]" for i in range(n_synapses))
    unpack_t = "".join(f", trains[{i}], streams[{i}]" for i in range(n_trains))
    # thread c updates neurons c·n/parts … (c+1)·n/parts - 1 of every model and writes its
    # spikes from that offset on (at most one entry per neuron); counts[i, c] says how many
    update_part = ["parts = counts.shape[1]", "base = 0"]
    for i in range(n_models):
        update_part += [f"a = neurons[{i}]", "n = a.gid.shape[0]", "lo = c * n // parts",
                        "hi = (c + 1) * n // parts",
                        f"counts[{i}, c] = _m{i}.update(a, slot, lo, hi, c, out_gid, out_mult, "
                        "base + lo) - (base + lo)", "base += n"]
    compact = ["_update_threads(slot, out_gid, out_mult, counts" + unpack_n + ")",
               "parts = counts.shape[1]", "n = 0", "base = 0"]
    for i in range(n_models):
        compact += [f"m = neurons[{i}].gid.shape[0]", "for c in range(parts):",
                    "    first = base + c * m // parts", f"    for e in range(counts[{i}, c]):",
                    "        out_gid[n] = out_gid[first + e]",
                    "        out_mult[n] = out_mult[first + e]", "        n += 1",
                    "base += m"]
    return [
        "", "", "@nrt_free", "def update_part(neurons, slot, out_gid, out_mult, counts, c):",
        *[f"    {line}" for line in update_part],
        "", "", "@njit(cache=True, _nrt=False, parallel=True)",
        f"def _update_threads(slot, out_gid, out_mult, counts{neuron_args}):",
        "    for c in prange(counts.shape[1]):",
        f"        update_part({neurons}, slot, out_gid, out_mult, counts, c)",
        *_function("update_in_parallel(neurons, slot, out_gid, out_mult, counts)",
                   [*compact, "return n"]),
        "", "", "@njit(cache=True, _nrt=False, parallel=True)",
        f"def _deliver_threads(ks, ms_per_tic, node_kind, node_local, reg, conns, dopa, vt, "
        f"hist, wr, cols, bounds, memos{neuron_args}{plastic_args}):",
        "    for c in prange(bounds.shape[0] - 1):",
        f"        deliver_range(ks, ms_per_tic, node_kind, node_local, reg, conns, {plastic}, "
        f"dopa, vt, hist, wr, {neurons}, cols, bounds[c], bounds[c + 1], memos[c])",
        *_function(
            "deliver_in_parallel(ks, ms_per_tic, node_kind, node_local, reg, conns, plastic, "
            "dopa, vt, hist, wr, neurons, cols, bounds, memos)",
            [f"_deliver_threads(ks, ms_per_tic, node_kind, node_local, reg, conns, dopa, vt, "
             f"hist, wr, cols, bounds, memos{unpack_n}{unpack_p})"]),
        "", "", "@njit(cache=True, _nrt=False, parallel=True)",
        f"def _trains_threads(first, last, ring, node_kind, node_local, conns, "
        f"scratch{neuron_args}{train_args}):",
        "    for c in prange(scratch.bounds.shape[0] - 1):",
        f"        trains_range(first, last, ring, node_kind, node_local, {neurons}, {trains}, "
        f"{streams}, conns, scratch, c)",
        *_function(
            "trains_in_parallel(first, last, ring, node_kind, node_local, neurons, trains, "
            "streams, conns, scratch)",
            [f"_trains_threads(first, last, ring, node_kind, node_local, conns, "
             f"scratch{unpack_n}{unpack_t})" if n_trains else "return None"]),
    ]


def _spike_generators_source(generators: list[Any]) -> list[str]:
    """``spike_generators_to_neurons``: each spike generator's spikes with stamps
    ``first+1 … last`` within its window to each neuron target (weight × factor × mult at
    stamp + delay), keeping the cursor it ends at; ``spike_generators_to_recorders``: the same
    spikes, walked from the same cursors, to spike recorders (it grows the event columns, so
    it is compiled with reference counting)."""
    def walk(i: int, deliver: list[str], commit: bool) -> list[str]:
        a = f"a{i}"  # one name per generator model: their arrays differ in type
        return [f"{a} = generators[{i}]", f"for g in range({a}.gid.shape[0]):",
                f"    src = {a}.gid[g]", f"    cursor = {a}.cursor[g]", "    while True:",
                f"        cursor, stamp, m, factor = _g{i}.next_spike({a}, g, cursor, first, "
                "last)", "        if stamp <= 0:", "            break",
                f"        if not ({a}.t_min[g] < stamp <= {a}.t_max[g]):", "            continue",
                "        for j in range(conns.ptr[src], conns.ptr[src + 1]):",
                "            t = conns.tgt[j]", "            kind = node_kind[t]",
                *[f"            {line}" for line in deliver],
                *([f"    {a}.cursor[g] = cursor"] if commit else [])]
    to_neurons = ["if kind < kinds.FIRST_NEURON_KIND:", "    continue",
                  "v = static_values(conns, j)",
                  "spike_to_neuron(neurons, kind, node_local[t], (stamp + conns.delay[v] - 1) "
                  "% ring, conns.weight[v] * (factor * m), m, conns.receptor[v])"]
    to_recorders = ["if kind != kinds.SPIKE_RECORDER:", "    continue",
                    "li = node_local[t]", "if sr.t_min[li] < stamp <= sr.t_max[li]:",
                    "    cols = with_room(cols, n_sr + m, 0, 0, 0)",
                    "    n_sr = record_spikes(cols, n_sr, li, src, stamp, m)",
                    "    sr.n_events[li] += m"]
    neurons_body = [line for i in range(len(generators)) for line in walk(i, to_neurons, True)]
    recorders_body = [line for i in range(len(generators))
                      for line in walk(i, to_recorders, False)]
    return [
        *_function("spike_generators_to_neurons(generators, first, last, ring, node_kind, "
                   "node_local, neurons, conns)", [*neurons_body, "return None"]),
        "", "", "@njit(cache=True)",
        "def spike_generators_to_recorders(generators, first, last, node_kind, node_local, sr, "
        "conns, cols, n_sr):",
        *[f"    {line}" for line in [*recorders_body, "return cols, n_sr"]],
    ]


def _trains_source(trains: list[Any]) -> list[str]:
    """``trains_to_neurons``: the events each train generator connection to a neuron (with
    its target in ``lo … hi-1``) draws for update steps ``first … last-1`` within its
    generator's window, to the target (weight × mult at step + 1 + delay);
    ``trains_to_recorders``: those of the connections to spike recorders (it grows the event
    columns, so it is compiled with reference counting); ``prepare_trains``: each model's
    ``prepare`` at the start of a run."""
    def walk(i: int, deliver: list[str], threads: bool) -> list[str]:
        skip = ["    if THREADS and (t < lo or t >= hi):",
                "        continue  # another thread's target"] if threads else []
        return [f"a = trains[{i}]", f"s = streams[{i}]", "for q in range(s.rows.shape[0]):",
                "    j = s.rows[q]", "    t = conns.tgt[j]", *skip, "    g = s.owner[q]",
                f"    n = _t{i}.draw(a, g, s, q, max(first, a.t_min[g] + 1), "
                "min(last, a.t_max[g] + 1), ev_steps, ev_mults)",
                *[f"    {line}" for line in deliver]]
    to_neurons = ["if n == 0:", "    continue", "v = static_values(conns, j)",
                  "device_events_to_neuron(neurons, node_kind[t], node_local[t], ring, "
                  "conns.delay[v], conns.weight[v], conns.receptor[v], ev_steps, ev_mults, n)"]
    to_recorders = ["li = node_local[t]", "for e in range(n):",
                    "    stamp = ev_steps[e] + 1", "    m = ev_mults[e]",
                    "    if sr.t_min[li] < stamp <= sr.t_max[li]:",
                    "        cols = with_room(cols, n_sr + m, 0, 0, 0)",
                    "        n_sr = record_spikes(cols, n_sr, li, a.gid[g], stamp, m)",
                    "        sr.n_events[li] += m"]
    n = len(trains)
    return [
        *_function("trains_to_neurons(trains, streams, first, last, ring, node_kind, "
                   "node_local, neurons, conns, ev_steps, ev_mults, lo, hi)",
                   [*[line for i in range(n) for line in walk(i, to_neurons, True)],
                    "return None"]),
        "", "", "@njit(cache=True)",
        "def trains_to_recorders(trains, streams, first, last, node_local, sr, conns, cols, "
        "n_sr, ev_steps, ev_mults):",
        *[f"    {line}" for line in [*[line for i in range(n)
                                      for line in walk(i, to_recorders, False)],
                                    "return cols, n_sr"]],
        "", "", "@njit(cache=True)", "def prepare_trains(trains):",
        *[f"    _t{i}.prepare(trains[{i}])" for i, cls in enumerate(trains) if cls.prepares],
        "    return None",
    ]


def _currents_source(currents: list[Any]) -> list[str]:
    """``currents_to_neurons``: every active step's current of each generator to each of
    its targets (weight × current, read at step + delay); ``sample_current_generator``."""
    body = []
    for i in range(len(currents)):
        body += [f"a = currents[{i}]", "for g in range(a.gid.shape[0]):",
                 "    lo = max(first, a.t_min[g] - 1)", "    hi = min(last, a.t_max[g] - 1)",
                 "    src = a.gid[g]", "    for j in range(conns.ptr[src], conns.ptr[src + 1]):",
                 "        t = conns.tgt[j]", "        kind = node_kind[t]",
                 "        li = node_local[t]", "        v = static_values(conns, j)",
                 "        w = conns.weight[v]", "        delay = conns.delay[v]",
                 "        receptor = conns.receptor[v]", "        for step in range(lo, hi):",
                 "            current_to_neuron(neurons, kind, li, (step + delay) % ring, "
                 f"w * _c{i}.current(a, g, step), receptor)"]
    return [
        *_function("currents_to_neurons(currents, first, last, ring, node_kind, node_local, "
                   "neurons, conns)", [*body, "return None"]),
        *_function("sample_current_generator(currents, kind, li, stamp, out)", _branches(
            "kind", [(cls.kind, [f"return _c{i}.sample(currents[{i}], li, stamp, out)"])
                     for i, cls in enumerate(currents) if cls.recordables], "return False")),
    ]


def dispatch_source(models: list[Any], generators: list[Any], trains: list[Any],
                    currents: list[Any], synapses: list[Any], features: dict[str, bool]) -> str:
    """Python source of the dispatch over ``models`` (NeuronKind classes with their kind
    codes, in kind order; position i in the loop's ``neurons`` tuple is ``models[i]``), over
    the spike generators ``generators``, train generators ``trains`` and current generators
    ``currents`` (SpikeGeneratorKind, TrainGeneratorKind and CurrentGeneratorKind classes,
    position i in the loop's ``generators``, ``trains`` (and ``streams``) and ``currents``
    tuples), the synapse plug-in modules ``synapses`` (position i in its ``plastic`` tuple)
    and of the feature constants."""
    lines = ["from numba import prange"]
    lines += [f"import {cls.__module__} as _m{i}" for i, cls in enumerate(models)]
    lines += [f"import {cls.__module__} as _g{i}" for i, cls in enumerate(generators)]
    lines += [f"import {cls.__module__} as _t{i}" for i, cls in enumerate(trains)]
    lines += [f"import {cls.__module__} as _c{i}" for i, cls in enumerate(currents)]
    lines += [f"import {module.__name__} as _s{i}" for i, module in enumerate(synapses)]
    lines += [f"{name} = {bool(features[name])}" for name in FEATURES]

    def per_model(body: str, flag: str | None = None) -> list[tuple[int, list[str]]]:
        """One case per neuron model (that has ``flag``), ``body`` formatted with i."""
        return [(cls.kind, body.format(i=i).split("\n")) for i, cls in enumerate(models)
                if flag is None or getattr(cls, flag)]

    lines += _function("update_neurons(neurons, slot, out_gid, out_mult)", [
        "n = 0", *[f"n = _m{i}.update(neurons[{i}], slot, 0, neurons[{i}].gid.shape[0], 0, "
                   "out_gid, out_mult, n)" for i in range(len(models))], "return n"])
    lines += _function("spike_to_neuron(neurons, kind, li, slot, weight, mult, receptor)",
                       _branches("kind", per_model(
                           "_m{i}.receive_spike(neurons[{i}], slot, li, weight, mult, receptor)"),
                           "return None"))
    lines += _function("spike_to_node(neurons, vt_buf, kind, li, slot, weight, receptor)",
                       _branches("kind", [*per_model(
                           "_m{i}.receive_spike(neurons[{i}], slot, li, weight, 1, receptor)\n"
                           "return True"),
                           (kinds.VOLUME_TRANSMITTER, ["vt_buf[slot, li] += 1", "return True"])],
                           "return False"))
    lines += _function(
        "device_events_to_neuron(neurons, kind, li, ring, delay, weight, receptor, steps, "
        "mults, n)",
        # the events lie in one slice (fewer steps apart than the ring is long): one modulo
        # for the first, the others' slots follow from it
        ["if n == 0:", "    return None", "first = steps[0]", "base = (first + delay) % ring",
         *_branches("kind", per_model(
             "a = neurons[{i}]\nfor e in range(n):\n    m = mults[e]\n"
             "    slot = base + (steps[e] - first)\n    if slot >= ring:\n        slot -= ring\n"
             "    _m{i}.receive_spike(a, slot, li, weight * m, m, receptor)"),
             "return None")])
    lines += _function(
        "deliver_plastic(plastic, neurons, node_kind, node_local, src, stamp, t_spike, base, "
        "ring, tics, ms_per_tic, hist, wr, cols, n_wr, any_wr, lo, hi, memo)",
        [*[line for i in range(len(synapses)) for line in (
            f"c = plastic[{i}]",
            "for j in range(c.ptr[src], c.ptr[src + 1]):",
            "    t = c.tgt[j]",
            "    if THREADS and (t < lo or t >= hi):",
            "        continue  # another thread's target",
            f"    w = _s{i}.send(c, j, t_spike, c.delay[j] * tics * ms_per_tic, t, hist, memo)",
            "    slot = base + c.delay[j]",
            "    if slot >= ring:",
            "        slot -= ring",
            "    spike_to_neuron(neurons, node_kind[t], node_local[t], slot, w, 1, c.receptor[j])",
            "    if WEIGHT_RECORDERS and any_wr:",
            "        n_wr = _weight_row(cols, n_wr, wr, c.synapse_id[j], src, t, stamp, "
            "c.receptor[j], j, w)")],
         "return n_wr"])
    lines += _parallel_source(len(models), len(synapses), len(trains))
    lines += _function("plastic_out_degree(plastic, src)", [
        "n = 0", *[f"n += plastic[{i}].ptr[src + 1] - plastic[{i}].ptr[src]"
                   for i in range(len(synapses))], "return n"])
    lines += _function("history_needed_by(plastic, code, j, tics, ms_per_tic)", _branches(
        "code", [(i, [f"c = plastic[{i}]",
                      f"return _s{i}.history_needed(c, j, c.delay[j] * tics * ms_per_tic)"])
                 for i, module in enumerate(synapses) if module.ARCHIVES_POST],
        "return np.inf"))
    lines += _function("current_to_neuron(neurons, kind, li, slot, current, receptor)",
                       _branches("kind", per_model(
                           "_m{i}.receive_current(neurons[{i}], slot, li, current, receptor)",
                           "receives_current"), "return None"))
    lines += _function("sample_neuron(neurons, kind, li, out)", _branches("kind", per_model(
        "return _m{i}.sample(neurons[{i}], li, out)", "recordables"), "return False"))
    lines += _spike_generators_source(generators)
    lines += _trains_source(trains)
    lines += _currents_source(currents)
    return "\n".join(lines) + "\n"


def _model_sources(modules: list[str]) -> bytes:
    """The source files of modules outside spikesim (spikesim's own are in its digest)."""
    out = b""
    for name in modules:
        if not name.startswith("spikesim."):
            out += Path(inspect.getfile(sys.modules[name])).read_bytes()
    return out


def loop_module(models: list[Any], generators: list[Any], trains: list[Any],
                currents: list[Any], synapses: list[Any], features: dict[str, bool]
                ) -> ModuleType:
    """The assembled loop module for the neuron ``models``, the spike ``generators``, the
    train generators ``trains``, the current generators ``currents``, the synapse plug-ins
    ``synapses`` and ``features`` (written, imported and kept per process: the sources are
    read and hashed once per combination, not at every rebuild of the loop's arguments)."""
    combination = (tuple(models), tuple(generators), tuple(trains), tuple(currents),
                   tuple(synapses), tuple(features[name] for name in FEATURES))
    if combination in _loaded:
        return _loaded[combination]
    template = _TEMPLATE.read_text()
    head, tail = template.split(MARKER, 1)
    tail = tail.split("\n", 1)[1]
    source = head + dispatch_source(models, generators, trains, currents, synapses,
                                    features) + tail
    digest = hashlib.sha1(source.encode())
    digest.update(_numba_cache.package_digest().encode())
    digest.update(_model_sources([cls.__module__
                                  for cls in [*models, *generators, *trains, *currents]]
                                 + [module.__name__ for module in synapses]))
    key = digest.hexdigest()[:16]
    folder = Path(numba.config.CACHE_DIR or tempfile.gettempdir()) / "spikesim-loops"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"loop_{key}.py"
    if not path.exists():  # never rewritten: Numba's cache checks the file's time stamp
        tmp = folder / f".loop_{key}.{os.getpid()}.tmp"
        tmp.write_text(source)
        os.replace(tmp, path)
    name = f"spikesim.kernel._loop_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _loaded[combination] = module
    return module
