"""The shrinker of the differential fuzzer, tested on spikesim alone (no NEST needed).

Planted bugs: spikesim is compared with itself on a perturbed copy of the spec (every
dc_generator amplitude scaled by 1.01, or the connection weights of the first spike_generator);
the shrunk case must be tiny, still fail, and keep only the element that carries the bug.
Other predicates check 1-minimality, the smallest case the reductions reach, and that every
candidate is a valid spec for ``run_network``.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from netgen import differences, make_graph, random_spec, run_network
from shrink import (
    NEST_DEFAULTS,
    Graph,
    Predicate,
    Spec,
    candidates,
    load_case,
    read_output,
    save_case,
    shrink,
)

import spikesim
from spikesim.__main__ import run_script


def scaled_dc_amplitudes(spec: Spec) -> Spec:
    """The planted dc bug: every dc_generator amplitude 1 % larger."""
    spec = copy.deepcopy(spec)
    for dc in spec["dcs"]:
        dc["params"]["amplitude"] *= 1.01
    return spec


def scaled_first_generator(spec: Spec) -> Spec:
    """The planted generator bug: the first spike_generator's connection weights 1 % larger."""
    spec = copy.deepcopy(spec)
    if spec["gens"]:
        spec["gens"][0]["weights"] = [w * 1.01 for w in spec["gens"][0]["weights"]]
    return spec


def against(perturb: Callable[[Spec], Spec]) -> Predicate:
    """Fails where spikesim on the spec and on ``perturb(spec)`` differ."""
    def fails(spec: Spec, graph: Graph) -> bool:
        return bool(differences(run_network(spikesim, spec, graph),
                                run_network(spikesim, perturb(spec), graph)))
    return fails


def case(seed: int) -> tuple[Spec, Graph]:
    spec = random_spec(seed)
    return spec, make_graph(spikesim, spec)


def assert_valid(spec: Spec, graph: Graph) -> None:
    """The invariants run_network relies on (and NEST's V_reset < V_th)."""
    n, h = spec["n"], spec["resolution"]
    assert n >= 1
    assert all(len(v) == n for v in spec["neurons"].values())
    assert all(r < t for r, t in zip(spec["neurons"]["V_reset"], spec["neurons"]["V_th"],
                                     strict=True))
    for g in spec["gens"]:
        assert len(g["targets"]) == len(g["weights"]) == len(g["delays"]) >= 1
        assert all(len(g[k]) == len(g["spike_times"])
                   for k in ("spike_multiplicities", "spike_weights") if k in g)
    for dc in spec["dcs"]:
        assert len(dc["targets"]) == len(dc["delays"]) >= 1
    targets = [t for x in spec["gens"] + spec["dcs"] for t in x["targets"]]
    assert all(0 <= t < n for t in targets)
    steps = [c / h for c in spec["chunks"]]
    assert all(s >= 1 - 1e-9 and abs(s - round(s)) < 1e-9 for s in steps)
    assert math.isclose(sum(spec["chunks"]), spec["t_end"], abs_tol=1e-9)
    for i, change in spec["between"].items():
        assert 1 <= i < len(spec["chunks"])
        assert len(change["nodes"]) == len(change["values"]) >= 1
        assert all(0 <= node < n for node in change["nodes"])
    assert len({len(v) for v in graph.values()}) == 1
    assert np.all((graph["source"] >= 0) & (graph["source"] < n))
    assert np.all((graph["target"] >= 0) & (graph["target"] < n))


def test_a_dc_amplitude_bug_shrinks_to_one_dc_generator() -> None:
    spec, graph = case(12)
    fails = against(scaled_dc_amplitudes)
    assert spec["n"] > 10 and len(graph["source"]) > 10 and len(spec["gens"]) > 1
    assert spec["dcs"] and spec["between"] and spec["kernel_delays"]
    assert spec["mm_interval"] != spec["resolution"]
    small = shrink(spec, graph, fails)
    s, g = small.spec, small.graph
    assert fails(s, g)
    assert s["n"] == 1 and len(g["source"]) == 0 and s["gens"] == []
    assert len(s["dcs"]) == 1 and len(s["dcs"][0]["targets"]) == 1
    assert len(s["chunks"]) == 1 and s["between"] == {} and s["kernel_delays"] is None
    assert s["mm_interval"] == s["resolution"] and s["t_end"] < spec["t_end"] / 2
    assert {k: v[0] for k, v in s["neurons"].items()} == NEST_DEFAULTS
    assert small.tries > len(small.steps) > 10


def test_a_generator_weight_bug_shrinks_to_one_spike() -> None:
    spec, graph = case(43)
    fails = against(scaled_first_generator)
    assert spec["n"] > 10 and len(graph["source"]) > 10 and len(spec["gens"]) > 1
    assert any(k in gen for gen in spec["gens"]
               for k in ("spike_multiplicities", "spike_weights"))
    small = shrink(spec, graph, fails)
    s, g = small.spec, small.graph
    assert fails(s, g)
    assert s["n"] == 1 and len(g["source"]) == 0 and s["dcs"] == []
    assert len(s["gens"]) == 1
    assert s["gens"][0].keys() == {"spike_times", "targets", "weights", "delays"}
    assert len(s["gens"][0]["spike_times"]) == len(s["gens"][0]["targets"]) == 1


def test_the_shrunk_case_is_one_minimal() -> None:
    """Two neurons must spike: no empty network, and no single reduction of the result."""
    def two_spike(spec: Spec, graph: Graph) -> bool:
        return len({node for node, _ in run_network(spikesim, spec, graph)["spikes"]}) >= 2

    spec, graph = case(46)
    small = shrink(spec, graph, two_spike)
    assert two_spike(small.spec, small.graph) and small.spec["n"] == 2
    assert not any(two_spike(s, g) for _, s, g in candidates(small.spec, small.graph))


def test_an_always_true_predicate_reaches_the_smallest_case() -> None:
    """Every neuron keeps V_reset < V_th on the way, here one with both above V_th's default."""
    spec, graph = case(33)
    for key, value in {"E_L": -48.0, "V_th": -45.0, "V_reset": -50.0, "V_m": -49.0}.items():
        spec["neurons"][key] = [value] * spec["n"]

    def valid(spec: Spec, graph: Graph) -> bool:
        assert_valid(spec, graph)
        return True

    small = shrink(spec, graph, valid)
    s, h = small.spec, spec["resolution"]
    assert s["n"] == 1 and len(small.graph["source"]) == 0 and s["gens"] == s["dcs"] == []
    assert s["chunks"] == [h] and s["t_end"] == h and s["between"] == {}
    assert s["kernel_delays"] is None and s["mm_interval"] == h
    defaults = spikesim.GetDefaults("iaf_psc_alpha")
    assert {k: v[0] for k, v in s["neurons"].items()} == NEST_DEFAULTS
    assert {k: defaults[k] for k in NEST_DEFAULTS} == NEST_DEFAULTS
    assert list(candidates(s, small.graph)) == []
    run_network(spikesim, s, small.graph)


@pytest.mark.parametrize("seed", [5, 12])
def test_every_candidate_is_a_valid_spec(seed: int) -> None:
    """A predicate that keeps the case and a random third of the candidates, checking each."""
    rng = np.random.default_rng(seed)
    seen = []

    def checked(spec: Spec, graph: Graph) -> bool:
        assert_valid(spec, graph)
        run_network(spikesim, spec, graph)
        seen.append(spec["n"])
        return len(seen) == 1 or bool(rng.random() < 1 / 3)

    spec, graph = case(seed)
    small = shrink(spec, graph, checked)
    assert len(seen) == small.tries + 1 and small.tries > 50
    assert small.spec["n"] < spec["n"]


def test_a_passing_case_is_refused() -> None:
    with pytest.raises(ValueError, match="does not fail"):
        shrink(*case(3), lambda s, g: False)


def test_the_case_files_reproduce_the_run(tmp_path: Path) -> None:
    """JSON round trip, and the standalone script prints what run_network returns."""
    spec, graph = case(17)  # kernel_delays, multiplicities, dc_generators, sets between
    notes = ['a note with "quotes" and """triple quotes"""']
    save_case(tmp_path / "case", spec, graph, notes)
    spec2, graph2 = load_case(tmp_path / "case.json")
    assert "conn" not in spec2 and spec2["between"].keys() == spec["between"].keys()
    assert all(np.array_equal(graph[k], graph2[k]) for k in graph)
    ran = run_network(spikesim, spec, graph)
    assert not differences(ran, run_network(spikesim, spec2, graph2))
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        run_script(tmp_path / "case.py")
    printed = read_output(text.getvalue())
    assert ran["spikes"] and printed["spikes"] == ran["spikes"]
    assert printed["kernel"] == ran["kernel"]
    tr = ran["traces"]
    samples = np.array(printed["samples"])
    assert np.array_equal(samples[:, :2], np.column_stack([tr["senders"], tr["steps"]]))
    values = np.column_stack([tr[k] for k in ("V_m", "I_syn_ex", "I_syn_in")])
    assert np.abs(samples[:, 2:] - values).max() <= 5e-11
