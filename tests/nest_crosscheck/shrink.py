"""Greedy shrinking of a failing random network to a minimal case, and writing the case out.

A *case* is a ``netgen`` spec with its recurrent graph, as ``run_network(sim, spec, graph)``
takes them. ``shrink(spec, graph, fails)`` tries reductions, biggest and cheapest first, and
keeps each one after which ``fails`` still holds; it stops when a whole pass over
``candidates`` keeps nothing, so the result is 1-minimal for these reductions. Every candidate
is a valid spec: lists stay aligned, the Simulate chunks stay on the grid and sum to
``t_end``, V_reset stays below V_th, and at least one neuron is left. No candidate repeats the
case it came from, so every accepted step makes the case smaller and shrinking ends.

``save_case`` writes a case as JSON (``load_case`` reads it back) and as a standalone PyNEST
script that prints the spikes and the multimeter samples.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import textwrap
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from netgen import RECORDABLES

Spec = dict[str, Any]
Graph = dict[str, np.ndarray]
Candidate = tuple[str, Spec, Graph]
Predicate = Callable[[Spec, Graph], bool]

NEST_DEFAULTS = {  # iaf_psc_alpha in NEST 3.10
    "C_m": 250.0, "tau_m": 10.0, "tau_syn_ex": 2.0, "tau_syn_in": 2.0, "E_L": -70.0,
    "V_th": -55.0, "V_reset": -70.0, "V_m": -70.0, "t_ref": 2.0, "I_e": 0.0, "V_min": -math.inf,
}
# spec keys only make_graph reads; a case carries its graph instead
GRAPH_KEYS = ("conn", "w_scale", "recurrent_delays", "recurrent_weights", "donor")


@dataclass
class Shrunk:
    """The minimal case, the number of candidates tried and the reductions kept."""

    spec: Spec
    graph: Graph
    tries: int
    steps: list[str]


def case_spec(spec: Spec) -> Spec:
    """``spec`` without the keys that only drew the recurrent graph."""
    return {k: v for k, v in spec.items() if k not in GRAPH_KEYS}


def _copy(spec: Spec, graph: Graph) -> tuple[Spec, Graph]:
    return copy.deepcopy(spec), {k: v.copy() for k, v in graph.items()}


def _blocks(m: int, whole: bool) -> Iterator[list[int]]:
    """Index blocks of ``m`` items, largest first: all (if ``whole``), halves, ..., singles."""
    sizes = [m] if whole and m else []
    size = m // 2
    while size >= 1:
        sizes.append(size)
        size //= 2
    for size in dict.fromkeys(sizes):
        for start in range(0, m, size):
            yield list(range(start, min(start + size, m)))


def _renumber(item: dict[str, Any], key: str, aligned: tuple[str, ...],
              new: dict[int, int]) -> bool:
    """Keep the neurons in ``item[key]`` that stay (renumbered), and the same entries of the
    ``aligned`` lists; return whether any is left.
    """
    keep = [p for p, node in enumerate(item[key]) if node in new]
    for name in aligned:
        item[name] = [item[name][p] for p in keep]
    item[key] = [new[item[key][p]] for p in keep]
    return bool(keep)


def _without_neurons(spec: Spec, graph: Graph, drop: set[int]) -> tuple[Spec, Graph]:
    """Remove the neurons ``drop``, renumber the rest everywhere; emptied inputs go too."""
    n = spec["n"]
    spec, graph = _copy(spec, graph)
    keep = [i for i in range(n) if i not in drop]
    new = {old: i for i, old in enumerate(keep)}
    spec["n"] = len(keep)
    spec["neurons"] = {k: [v[i] for i in keep] for k, v in spec["neurons"].items()}
    spec["gens"] = [g for g in spec["gens"] if _renumber(g, "targets", ("weights", "delays"), new)]
    spec["dcs"] = [dc for dc in spec["dcs"] if _renumber(dc, "targets", ("delays",), new)]
    spec["between"] = {i: c for i, c in spec["between"].items()
                       if _renumber(c, "nodes", ("values",), new)}
    remap = np.full(n, -1, np.int64)
    remap[keep] = np.arange(len(keep))
    src, tgt = remap[graph["source"]], remap[graph["target"]]
    mask = (src >= 0) & (tgt >= 0)
    graph = {k: v[mask] for k, v in graph.items()}
    graph["source"], graph["target"] = src[mask], tgt[mask]
    return spec, graph


def drop_neurons(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """Blocks of neurons (never all of them)."""
    for block in _blocks(spec["n"], whole=False):
        yield f"drop neurons {block}", *_without_neurons(spec, graph, set(block))


def drop_edges(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """Blocks of recurrent connections: all, halves, ..., single ones (the spec is shared)."""
    m = len(graph["source"])
    for block in _blocks(m, whole=True):
        mask = np.ones(m, bool)
        mask[block] = False
        kept = {k: v[mask] for k, v in graph.items()}
        yield f"drop edges {block[0]}..{block[-1]} of {m}", spec, kept


def drop_inputs(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """One spike_generator or one dc_generator."""
    for key in ("gens", "dcs"):
        for j in range(len(spec[key])):
            s, g = _copy(spec, graph)
            del s[key][j]
            yield f"drop {key}[{j}]", s, g


def drop_changes(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """A ``set`` between chunks, one node of one, or a chunk boundary (t_end stays)."""
    for i in sorted(spec["between"]):
        s, g = _copy(spec, graph)
        del s["between"][i]
        yield f"drop the set before chunk {i}", s, g
    for i, change in sorted(spec["between"].items()):
        if len(change["nodes"]) < 2:
            continue
        for p in range(len(change["nodes"])):
            s, g = _copy(spec, graph)
            del s["between"][i]["nodes"][p], s["between"][i]["values"][p]
            yield f"drop node {change['nodes'][p]} of the set before chunk {i}", s, g
    for k in range(1, len(spec["chunks"])):
        s, g = _copy(spec, graph)
        chunks = s["chunks"]
        chunks[k - 1 : k + 1] = [round(chunks[k - 1] + chunks[k], 6)]
        s["between"] = {(i if i < k else i - 1): c for i, c in s["between"].items() if i != k}
        yield f"merge chunks {k - 1} and {k}", s, g


def shorten(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """Cut the end of the run by half, a quarter, ..., one step of it."""
    h = spec["resolution"]
    total = round(spec["t_end"] / h)
    cut = total // 2
    while cut >= 1:
        s, g = _copy(spec, graph)
        left = total - cut
        chunks = []
        for c in spec["chunks"]:
            steps = min(round(c / h), left)
            if steps == 0:
                break
            chunks.append(round(steps * h, 6))
            left -= steps
        s["chunks"] = chunks
        s["t_end"] = round((total - cut) * h, 6)
        s["between"] = {i: c for i, c in s["between"].items() if i < len(chunks)}
        yield f"t_end {spec['t_end']} -> {s['t_end']} ms", s, g
        cut //= 2


def drop_targets(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """One target of an input that has several."""
    for key, lists in (("gens", ("targets", "weights", "delays")), ("dcs", ("targets", "delays"))):
        for j, inp in enumerate(spec[key]):
            if len(inp["targets"]) < 2:
                continue
            for p in range(len(inp["targets"])):
                s, g = _copy(spec, graph)
                for name in lists:
                    del s[key][j][name][p]
                yield f"drop target {inp['targets'][p]} of {key}[{j}]", s, g


def drop_spike_times(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """Blocks of one spike_generator's spikes (with their multiplicities and weights)."""
    names = ("spike_times", "spike_multiplicities", "spike_weights")
    for j, gen in enumerate(spec["gens"]):
        for block in _blocks(len(gen["spike_times"]), whole=False):
            s, g = _copy(spec, graph)
            for name in names:
                if name in gen:
                    s["gens"][j][name] = [x for i, x in enumerate(gen[name]) if i not in block]
            yield f"drop spikes {block[0]}..{block[-1]} of gens[{j}]", s, g


def simplify_inputs(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """Multiplicities and spike weights off; dc_generator start, origin and weight to default."""
    for j, gen in enumerate(spec["gens"]):
        for name in ("spike_multiplicities", "spike_weights"):
            if name in gen:
                s, g = _copy(spec, graph)
                del s["gens"][j][name]
                yield f"drop {name} of gens[{j}]", s, g
    for j, dc in enumerate(spec["dcs"]):
        for name in ("start", "origin"):
            if dc["params"][name] != 0.0:
                s, g = _copy(spec, graph)
                s["dcs"][j]["params"][name] = 0.0
                yield f"{name} of dcs[{j}] to 0", s, g
        if dc["weight"] != 1.0:
            s, g = _copy(spec, graph)
            s["dcs"][j]["weight"] = 1.0
            yield f"weight of dcs[{j}] to 1", s, g


def simplify_kernel(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """min_delay/max_delay not set by hand; multimeter interval back to the resolution."""
    if spec["kernel_delays"]:
        s, g = _copy(spec, graph)
        s["kernel_delays"] = None
        yield "kernel_delays off", s, g
    if spec["mm_interval"] != spec["resolution"]:
        s, g = _copy(spec, graph)
        s["mm_interval"] = spec["resolution"]
        yield "multimeter interval to h", s, g


def reset_parameters(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """A neuron parameter to NEST's default: for all neurons at once, then for one."""
    params = spec["neurons"]
    n = spec["n"]
    for key, default in NEST_DEFAULTS.items():
        which = [i for i in range(n) if params[key][i] != default]
        for nodes in ([which] if len(which) > 1 else []) + [[i] for i in which]:
            s, g = _copy(spec, graph)
            for i in nodes:
                s["neurons"][key][i] = default
            p = s["neurons"]
            if all(p["V_reset"][i] < p["V_th"][i] for i in nodes):
                yield f"{key} of neurons {nodes} to default", s, g


REDUCTIONS = (drop_neurons, drop_edges, drop_inputs, drop_changes, shorten, drop_targets,
              drop_spike_times, simplify_inputs, simplify_kernel, reset_parameters)


def candidates(spec: Spec, graph: Graph) -> Iterator[Candidate]:
    """Every one-step reduction of the case, in the order ``shrink`` tries them."""
    return itertools.chain.from_iterable(r(spec, graph) for r in REDUCTIONS)


def shrink(spec: Spec, graph: Graph, fails: Predicate) -> Shrunk:
    """Reduce a failing case greedily until no candidate reduction keeps it failing.

    After a kept reduction the same kind of reduction goes on from the same position in its
    (new) list of candidates; passes over all kinds repeat until one keeps nothing.
    """
    spec, graph = _copy(case_spec(spec), graph)
    if not fails(spec, graph):
        raise ValueError("the case to shrink does not fail")
    tries = 0
    steps: list[str] = []
    improved = True
    while improved:
        improved = False
        for reduce in REDUCTIONS:
            start = 0
            while True:
                pending = itertools.islice(reduce(spec, graph), start, None)
                for k, (what, s, g) in enumerate(pending, start):
                    tries += 1
                    if fails(s, g):
                        spec, graph, start, improved = s, g, k, True
                        steps.append(what)
                        break
                else:
                    break
    return Shrunk(spec, graph, tries, steps)


def describe(spec: Spec, graph: Graph) -> str:
    """One line about the size of a case."""
    spikes = sum(len(g["spike_times"]) for g in spec["gens"])
    return (f"{spec['n']} neurons, {len(graph['source'])} recurrent edges, "
            f"{len(spec['gens'])} spike_generators ({spikes} spike times), "
            f"{len(spec['dcs'])} dc_generators, {len(spec['chunks'])} chunks, "
            f"{len(spec['between'])} sets between, t_end {spec['t_end']} ms, "
            f"h {spec['resolution']} ms, kernel_delays {spec['kernel_delays']}, "
            f"multimeter interval {spec['mm_interval']} ms")


def save_case(stem: Path, spec: Spec, graph: Graph, notes: list[str]) -> None:
    """Write ``stem.json`` (spec, graph, notes) and ``stem.py`` (a standalone PyNEST script)."""
    spec = case_spec(spec)
    plain_graph = {k: v.tolist() for k, v in graph.items()}
    stem.with_suffix(".json").write_text(
        json.dumps({"spec": spec, "graph": plain_graph, "notes": notes}, indent=1) + "\n")
    stem.with_suffix(".py").write_text(case_script(spec, graph, notes))


def load_case(path: Path) -> tuple[Spec, Graph]:
    """Read a case written by ``save_case``."""
    data = json.loads(Path(path).read_text())
    spec = data["spec"]
    spec["between"] = {int(i): c for i, c in spec["between"].items()}
    graph = {
        "source": np.asarray(data["graph"]["source"], np.int64),
        "target": np.asarray(data["graph"]["target"], np.int64),
        "weight": np.asarray(data["graph"]["weight"], float),
        "delay": np.asarray(data["graph"]["delay"], float),
    }
    return spec, graph


def read_output(text: str) -> dict[str, Any]:
    """Parse what a case script printed: kernel values, (node, step) spikes, sample rows."""
    out: dict[str, Any] = {"kernel": {}, "spikes": [], "samples": []}
    for line in text.splitlines():
        word, *fields = line.split() or [""]
        if word == "kernel":
            out["kernel"] = {k: float(v) for k, v in zip(fields[::2], fields[1::2], strict=True)}
        elif word == "spike":
            out["spikes"].append((int(fields[0]), int(fields[1])))
        elif word == "sample":
            out["samples"].append((int(fields[0]), int(fields[1]), *map(float, fields[2:])))
    return out


def case_script(spec: Spec, graph: Graph, notes: list[str]) -> str:
    """The case as a PyNEST script doing what ``run_network`` does, printing what it compares.

    It prints the kernel's min_delay, max_delay and biological time after the chunks, then
    ``spike NODE STEP TIME`` and ``sample NODE STEP V_m I_syn_ex I_syn_in`` lines up to
    ``t_end`` (NODE counts from 0, STEP = TIME / h; samples with 10 decimals, so that the
    last-bit differences below the comparison's tolerance do not show in a diff).
    """
    h = spec["resolution"]
    params = spec["neurons"]
    first = {k: params[k] for k in ("C_m", "tau_m", "tau_syn_ex", "tau_syn_in", "E_L")}
    rest = [{k: params[k][i] for k in ("V_th", "V_reset", "V_m", "t_ref", "I_e", "V_min")}
            for i in range(spec["n"])]
    doc = "\n\n".join(textwrap.fill(t, 99, subsequent_indent="    ")
                      for t in [describe(spec, graph), *notes])
    out = [
        f'r"""Case of seed {spec["seed"]}, written by tests/nest_crosscheck/shrink.py.',
        "",
        doc.replace('"""', "'''"),
        "",
        "Compare: python case.py | grep -E '^(kernel|spike|sample) ' > nest.txt",
        "         python -m spikesim run case.py | grep -E '^(kernel|spike|sample) '"
        " > spikesim.txt",
        "         diff nest.txt spikesim.txt",
        '"""',
        "",
        "from math import ceil, inf",
        "",
        "import nest",
        "",
        "nest.verbosity = nest.VerbosityLevel.ERROR",
        "nest.ResetKernel()",
        f"nest.set(resolution={h!r})",
    ]
    if spec["kernel_delays"]:
        kd = spec["kernel_delays"]
        out.append(f"nest.set(min_delay={kd['min_delay']!r}, max_delay={kd['max_delay']!r})")
    out += [
        f'pop = nest.Create("iaf_psc_alpha", {spec["n"]}, params={first!r})',
        f"pop.set({rest!r})",
        f'mm = nest.Create("multimeter", params={{"interval": {spec["mm_interval"]!r}, '
        f'"record_from": {RECORDABLES!r}}})',
        'sr = nest.Create("spike_recorder")',
        f'nest.Connect(mm, pop, syn_spec={{"delay": {spec["dmin"]!r}}})',
        f'nest.Connect(pop, sr, syn_spec={{"delay": {spec["dmin"]!r}}})',
    ]
    for g in spec["gens"]:
        gp = {k: g[k] for k in ("spike_times", "spike_multiplicities", "spike_weights") if k in g}
        out.append(f'sg = nest.Create("spike_generator", params={gp!r})')
        for t, w, d in zip(g["targets"], g["weights"], g["delays"], strict=True):
            out.append(f'nest.Connect(sg, pop[{t}], syn_spec={{"weight": {w!r}, "delay": {d!r}}})')
    for dc in spec["dcs"]:
        out.append(f'dc = nest.Create("dc_generator", params={dc["params"]!r})')
        for t, d in zip(dc["targets"], dc["delays"], strict=True):
            out.append(f'nest.Connect(dc, pop[{t}], syn_spec={{"weight": {dc["weight"]!r}, '
                       f'"delay": {d!r}}})')
    for s, t, w, d in zip(*(graph[k].tolist() for k in ("source", "target", "weight", "delay")),
                          strict=True):
        out.append(f'nest.Connect(pop[{s}], pop[{t}], syn_spec={{"weight": {w!r}, '
                   f'"delay": {d!r}}})')
    for i, chunk in enumerate(spec["chunks"]):
        change = spec["between"].get(i)
        if change:
            for node, value in zip(change["nodes"], change["values"], strict=True):
                out.append(f'pop[{node}].set({{"{change["key"]}": {value!r}}})')
        out.append(f"nest.Simulate({chunk!r})")
    out += [
        'print("kernel min_delay", nest.min_delay, "max_delay", nest.max_delay,',
        '      "biological_time", nest.biological_time)',
        "nest.Simulate(ceil(nest.min_delay + 1.0))",
        "",
        "first = pop[0].global_id",
        f"h, last_step = {h!r}, {round(spec['t_end'] / h)}",
        "ev = sr.events",
        'for node, step, t in sorted((int(s) - first, round(t / h), t)',
        '                            for s, t in zip(ev["senders"], ev["times"])):',
        "    if step <= last_step:",
        '        print("spike", node, step, t)',
        "ev = mm.events",
        'rows = zip(ev["senders"], ev["times"], *(ev[k] for k in ' + f"{RECORDABLES!r}))",
        "for node, step, *values in sorted((int(s) - first, round(t / h), *(float(x) for x in xs))",
        "                                  for s, t, *xs in rows):",
        "    if step <= last_step:",
        '        print("sample", node, step, *(f"{x:.10f}" for x in values))',
    ]
    return "\n".join(out) + "\n"
