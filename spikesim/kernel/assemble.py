"""Assemble the compiled step loop from the neuron models a network contains.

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
_loaded: dict[str, ModuleType] = {}


#: the network features the loop is specialised for (see loop.py)
FEATURES = ("DOPAMINE", "PLASTIC", "WEIGHT_RECORDERS", "MULTIMETERS",
            "DEVICES_TO_RECORDERS")


def dispatch_source(models: list[Any], synapses: list[Any], features: dict[str, bool]) -> str:
    """Python source of the dispatch over ``models`` (NeuronKind classes with their kind
    codes, in kind order; position i in the loop's ``neurons`` tuple is ``models[i]``), over
    the synapse plug-in modules ``synapses`` (position i in its ``plastic`` tuple) and of the
    feature constants."""
    lines = [f"import {cls.__module__} as _m{i}" for i, cls in enumerate(models)]
    lines += [f"import {module.__name__} as _s{i}" for i, module in enumerate(synapses)]
    lines += [f"{name} = {bool(features[name])}" for name in FEATURES]

    def chain(name: str, args: str, call: str, fallback: str, flag: str | None) -> None:
        lines.extend(["", "", "@nrt_free_inline", f"def {name}(neurons, kind, {args}):"])
        first = True
        for i, cls in enumerate(models):
            if flag is not None and not getattr(cls, flag):
                continue
            lines.append(f"    {'if' if first else 'elif'} kind == {cls.kind}:")
            lines.append(f"        {call.format(i=i)}")
            first = False
        lines.append(f"    {fallback}")

    lines += ["", "", "@nrt_free_inline",
              "def update_neurons(neurons, slot, out_gid, out_mult):",
              "    n = 0"]
    lines += [f"    n = _m{i}.update(neurons[{i}], slot, out_gid, out_mult, n)"
              for i in range(len(models))]
    lines.append("    return n")
    chain("spike_to_neuron", "li, slot, weight, mult, receptor",
          "_m{i}.receive_spike(neurons[{i}], slot, li, weight, mult, receptor)", "return None",
          None)
    lines += ["", "", "@nrt_free_inline",
              "def spike_to_node(neurons, vt_buf, kind, li, slot, weight, receptor):"]
    for i, cls in enumerate(models):
        lines += [f"    {'if' if i == 0 else 'elif'} kind == {cls.kind}:",
                  f"        _m{i}.receive_spike(neurons[{i}], slot, li, weight, 1, receptor)",
                  "        return True"]
    lines += [f"    {'if' if not models else 'elif'} kind == {kinds.VOLUME_TRANSMITTER}:",
              "        vt_buf[slot, li] += 1",
              "        return True",
              "    return False"]
    lines += ["", "", "@nrt_free_inline",
              "def device_events_to_neuron(neurons, kind, li, ring, delay, weight, receptor, "
              "steps, mults, n):"]
    for i, cls in enumerate(models):
        lines += [f"    {'if' if i == 0 else 'elif'} kind == {cls.kind}:",
                  f"        a = neurons[{i}]",
                  "        for e in range(n):",
                  "            m = mults[e]",
                  f"            _m{i}.receive_spike(a, (steps[e] + delay) % ring, li, weight * m, "
                  "m, receptor)"]
    lines.append("    return None")
    lines += ["", "", "@nrt_free_inline",
              "def deliver_plastic(plastic, neurons, node_kind, node_local, src, stamp, t_spike, "
              "base, ring, tics, ms_per_tic, hist, wr, cols, n_wr, any_wr):"]
    for i in range(len(synapses)):
        lines += [f"    c = plastic[{i}]",
                  "    for j in range(c.ptr[src], c.ptr[src + 1]):",
                  "        t = c.tgt[j]",
                  f"        w = _s{i}.send(c, j, t_spike, c.delay[j] * tics * ms_per_tic, t, hist)",
                  "        slot = base + c.delay[j]",
                  "        if slot >= ring:",
                  "            slot -= ring",
                  "        spike_to_neuron(neurons, node_kind[t], node_local[t], slot, w, 1, "
                  "c.receptor[j])",
                  "        if WEIGHT_RECORDERS and any_wr:",
                  "            n_wr = _weight_row(cols, n_wr, wr, c.synapse_id[j], src, t, stamp, "
                  "c.receptor[j], j, w)"]
    lines.append("    return n_wr")
    lines += ["", "", "@nrt_free_inline", "def plastic_out_degree(plastic, src):", "    n = 0"]
    lines += [f"    n += plastic[{i}].ptr[src + 1] - plastic[{i}].ptr[src]"
              for i in range(len(synapses))]
    lines.append("    return n")
    lines += ["", "", "@nrt_free_inline",
              "def history_needed_by(plastic, code, j, tics, ms_per_tic):"]
    first = True
    for i, module in enumerate(synapses):
        if module.ARCHIVES_POST:
            lines += [f"    {'if' if first else 'elif'} code == {i}:",
                      f"        c = plastic[{i}]",
                      f"        return _s{i}.history_needed(c, j, c.delay[j] * tics * ms_per_tic)"]
            first = False
    lines.append("    return np.inf")
    chain("current_to_neuron", "li, slot, current, receptor",
          "_m{i}.receive_current(neurons[{i}], slot, li, current, receptor)", "return None",
          "receives_current")
    chain("sample_neuron", "li, out", "return _m{i}.sample(neurons[{i}], li, out)",
          "return False", "recordables")
    chain("input_multiplicity", "li, slot",
          "return _m{i}.input_multiplicity(neurons[{i}], slot, li)", "return 0",
          "multiplicity_from_input")
    return "\n".join(lines) + "\n"


def _model_sources(modules: list[str]) -> bytes:
    """The source files of modules outside spikesim (spikesim's own are in its digest)."""
    out = b""
    for name in modules:
        if not name.startswith("spikesim."):
            out += Path(inspect.getfile(sys.modules[name])).read_bytes()
    return out


def loop_module(models: list[Any], synapses: list[Any], features: dict[str, bool]
                ) -> ModuleType:
    """The assembled loop module for the neuron ``models``, the synapse plug-ins
    ``synapses`` and ``features`` (written, imported and kept per process)."""
    template = _TEMPLATE.read_text()
    head, tail = template.split(MARKER, 1)
    tail = tail.split("\n", 1)[1]
    source = head + dispatch_source(models, synapses, features) + tail
    digest = hashlib.sha1(source.encode())
    digest.update(_numba_cache.package_digest().encode())
    digest.update(_model_sources([cls.__module__ for cls in models]
                                 + [module.__name__ for module in synapses]))
    key = digest.hexdigest()[:16]
    if key in _loaded:
        return _loaded[key]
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
    _loaded[key] = module
    return module
