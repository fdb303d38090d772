"""Live cross-check: random small networks run in NEST 3.10 and in spikesim, compared exactly.

Each seed draws a network (``netgen.random_spec``): resolution, min_delay above the
resolution, heterogeneous ``iaf_psc_alpha`` parameters, ``spike_generator`` and
``dc_generator`` input, a recurrent graph from a connection rule, runs split into several
``Simulate`` calls with ``set`` between them. No ``poisson_generator``: the RNGs differ.
Spike trains must be identical on the grid (sender, step) and V_m, I_syn_ex, I_syn_in within
1e-9 (mV, pA) at every multimeter sample.

To look at one seed by hand: ``python tests/nest_crosscheck/netgen_compare.py SEED``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

nest = pytest.importorskip("nest")

from netgen import RECORDABLES, make_graph, random_spec, run_network  # noqa: E402

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
TOL = 1e-9  # mV, pA
RTOL = 1e-13  # large currents (1e4 pA): summation order moves the last bits
SEEDS = range(60)
# seeds whose networks hit a known disagreement between spikesim and NEST (see the report in
# the commit message); kept out of the suite until the engine is fixed
KNOWN_DISAGREEMENTS: set[int] = set()

nest.verbosity = nest.VerbosityLevel.ERROR


def differences(ref: dict[str, Any], ours: dict[str, Any]) -> list[str]:
    """Human-readable list of what differs between NEST's run (``ref``) and spikesim's."""
    out = []
    for key, value in ref["kernel"].items():
        if not np.isclose(value, ours["kernel"][key], rtol=0, atol=1e-12):
            out.append(f"kernel {key}: NEST {value} vs spikesim {ours['kernel'][key]}")
    a, b = set(ref["spikes"]), set(ours["spikes"])
    if a != b:
        out.append(f"spikes only in NEST (node, step): {sorted(a - b)[:10]}; "
                   f"only in spikesim: {sorted(b - a)[:10]}")
    elif ref["spikes"] != ours["spikes"]:
        out.append("spike multiplicities differ")
    rt, ot = ref["traces"], ours["traces"]
    for key in ("senders", "steps"):
        if not np.array_equal(rt[key], ot[key]):
            out.append(f"multimeter {key} differ: NEST {len(rt[key])} samples, "
                       f"spikesim {len(ot[key])}")
            return out
    for key in RECORDABLES:
        err = np.abs(rt[key] - ot[key]) - RTOL * np.abs(rt[key])
        if err.size and not err.max() <= TOL:
            i = int(np.argmax(err))
            err = np.abs(rt[key] - ot[key])
            out.append(f"{key}: max |diff| {err.max():.3g} at node {rt['senders'][i]} step "
                       f"{rt['steps'][i]} (NEST {rt[key][i]!r}, spikesim {ot[key][i]!r})")
    return out


def crosscheck(seed: int) -> tuple[dict[str, Any], dict[str, Any], list[str]]:
    """Run seed's network in both simulators; return both results and their differences."""
    spec = random_spec(seed)
    donor = nest if spec["donor"] == "nest" else spikesim
    graph = make_graph(donor, spec)
    ref = run_network(nest, spec, graph)
    ours = run_network(spikesim, spec, graph)
    return ref, ours, differences(ref, ours)


@pytest.mark.parametrize("seed", [s for s in SEEDS if s not in KNOWN_DISAGREEMENTS])
def test_random_network_matches_nest(seed: int) -> None:
    ref, _, diffs = crosscheck(seed)
    assert not diffs, f"seed {seed}: " + "\n".join(diffs)
    # the comparison must not be vacuous
    assert len(ref["traces"]["steps"]) > 0


def test_the_seeds_exercise_spikes_and_rules() -> None:
    """The seeded networks cover every rule, min_delay > h, and produce recurrent spikes."""
    specs = [random_spec(s) for s in SEEDS]
    assert {s["conn"]["rule"] for s in specs} >= {
        "all_to_all", "one_to_one", "fixed_indegree", "fixed_outdegree",
        "fixed_total_number", "pairwise_bernoulli"}
    assert sum(s["dmin"] > s["resolution"] for s in specs) >= len(specs) // 2
    assert any(s["kernel_delays"] for s in specs)
    assert any(len(s["chunks"]) > 1 for s in specs)
