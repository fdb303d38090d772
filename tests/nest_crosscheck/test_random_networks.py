"""Live cross-check: random small networks run in NEST 3.10 and in spikesim, compared exactly.

Each seed draws a network (``netgen.random_spec``): resolution, min_delay above the
resolution, heterogeneous ``iaf_psc_alpha`` parameters, ``spike_generator`` and
``dc_generator`` input, a recurrent graph from a connection rule, runs split into several
``Simulate`` calls with ``set`` between them. No ``poisson_generator``: the RNGs differ.
Spike trains must be identical on the grid (sender, step) and V_m, I_syn_ex, I_syn_in within
1e-9 (mV, pA) at every multimeter sample.

To look at seeds by hand, or run thousands and shrink what fails:
``python tests/nest_crosscheck/fuzz.py --seeds SEED ... -v`` (see fuzz.py).
"""

from __future__ import annotations

import contextlib
import copy
import io
import runpy
from pathlib import Path
from typing import Any

import pytest

nest = pytest.importorskip("nest")

import fuzz  # noqa: E402
from netgen import differences, make_graph, random_spec, run_network  # noqa: E402
from shrink import NEST_DEFAULTS, load_case, read_output, save_case  # noqa: E402

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
SEEDS = range(60)
# seeds whose networks hit a known disagreement between spikesim and NEST (see the report in
# the commit message); kept out of the suite until the engine is fixed
KNOWN_DISAGREEMENTS: set[int] = set()

nest.verbosity = nest.VerbosityLevel.ERROR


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


def test_shrink_defaults_are_nest_defaults() -> None:
    defaults = nest.GetDefaults("iaf_psc_alpha")
    assert {k: defaults[k] for k in NEST_DEFAULTS} == NEST_DEFAULTS


def test_the_case_script_runs_in_nest_as_run_network(tmp_path: Path) -> None:
    spec = random_spec(17)
    graph = make_graph(nest, spec)
    save_case(tmp_path / "case", spec, graph, [])
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        runpy.run_path(str(tmp_path / "case.py"), run_name="__main__")
    printed = read_output(text.getvalue())
    ran = run_network(nest, spec, graph)
    assert ran["spikes"] and printed["spikes"] == ran["spikes"]
    assert printed["kernel"] == ran["kernel"]
    assert len(printed["samples"]) == len(ran["traces"]["steps"]) > 0


def test_the_fuzzer_finds_and_shrinks_a_planted_bug(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """spikesim with every dc_generator amplitude 1 % off: seed 12 mismatches, 2 and 3 do not."""
    def planted(sim: Any, spec: dict[str, Any], graph: dict[str, Any]) -> dict[str, Any]:
        if sim is spikesim:
            spec = copy.deepcopy(spec)
            for dc in spec["dcs"]:
                dc["params"]["amplitude"] *= 1.01
        return run_network(sim, spec, graph)

    monkeypatch.setattr(fuzz, "run_network", planted)
    assert fuzz.main(["--seeds", "2:4", "12", "--shrink", "--out", str(tmp_path)]) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "seed12-min.json", "seed12-min.py", "seed12.json", "seed12.py"]
    spec, graph = load_case(tmp_path / "seed12-min.json")
    assert spec["n"] == 1 and len(graph["source"]) == 0 and len(spec["dcs"]) == 1
    assert spec["gens"] == [] and len(spec["dcs"][0]["targets"]) == 1
    assert fuzz.parse_seeds(["3", "7:10"]) == [3, 7, 8, 9]
