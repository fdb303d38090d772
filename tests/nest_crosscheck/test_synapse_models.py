"""Live cross-check of the synapse plug-ins ``tsodyks2_synapse`` and ``stdp_pl_synapse_hom``
against NEST 3.10: seeded random networks built with ``nest`` and with ``spikesim`` through
the same PyNEST calls.

spike_generators (random grid trains, some spikes with multiplicity 2) drive parrot_neurons;
the pre parrots connect all-to-all through the synapse model under test (random delays and
parameters; common properties through CopyModel for stdp_pl_synapse_hom) to post parrots
(receptor 1: the parrot does not repeat it, but archives its own spikes, driven by their own
generators) and to an iaf_psc_alpha. The run is split into Simulate calls with the state set
between some. The weight_recorder rows, the spike trains and the final connection state
must agree with NEST to 1e-12 (relative).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

nest = pytest.importorskip("nest")

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
nest.verbosity = nest.VerbosityLevel.ERROR
MODELS = ("tsodyks2_synapse", "stdp_pl_synapse_hom")


def random_case(seed: int) -> dict[str, Any]:
    rng = np.random.default_rng(9000 + seed)
    model = MODELS[seed % 2]
    md = float(rng.choice([0.1, 0.5, 1.0]))
    n = round(200.0 / 0.1)

    def train(rate: float) -> list[float]:
        steps = sorted(rng.integers(round(md / 0.1) + 1, n - 30, rng.poisson(rate * 0.2)))
        steps += steps[: len(steps) // 5]  # some with multiplicity 2
        return [round(s * 0.1, 1) for s in sorted(steps)]

    if model == "tsodyks2_synapse":
        syn = {"U": round(float(rng.uniform(0.05, 0.9)), 3),
               "u": round(float(rng.uniform(0.05, 0.9)), 3),
               "x": round(float(rng.uniform(0.5, 1.0)), 3),
               "tau_rec": round(float(rng.uniform(50, 900)), 1),
               "tau_fac": float(rng.choice([0.0, round(float(rng.uniform(10, 500)), 1)]))}
        common: dict[str, float] = {}
        state_keys = ("weight", "U", "u", "x", "tau_rec", "tau_fac")
    else:
        syn = {"Kplus": round(float(rng.uniform(0, 1)), 3)}
        common = {"tau_plus": round(float(rng.uniform(10, 40)), 2),
                  "lambda": round(float(rng.uniform(0.01, 0.2)), 3),
                  "alpha": round(float(rng.uniform(0.5, 1.5)), 3),
                  "mu": round(float(rng.uniform(0.1, 0.9)), 3)}
        state_keys = ("weight", "Kplus")
    return {"model": model, "md": md, "syn": syn, "common": common, "state_keys": state_keys,
            "pre": [train(40.0) for _ in range(int(rng.integers(2, 4)))],
            "post": [train(40.0) for _ in range(int(rng.integers(1, 3)))],
            "delays": rng.choice([md, md + 0.3, md + 1.2], 12).round(1).tolist(),
            "weights": rng.uniform(1.0, 40.0, 12).round(2).tolist(),
            "chunks": [round(float(x), 1) for x in (rng.uniform(20, 80), rng.uniform(20, 80))],
            "new_state": {"Kplus": 0.5} if model == "stdp_pl_synapse_hom" else {"x": 0.9}}


def run(sim: Any, case: dict[str, Any]) -> dict[str, Any]:
    sim.ResetKernel()
    sim.set(min_delay=case["md"], max_delay=3.0)
    wr = sim.Create("weight_recorder")
    sim.CopyModel(case["model"], "syn_under_test", {**case["common"], "weight_recorder": wr})
    pre = sim.Create("parrot_neuron", len(case["pre"]))
    post = sim.Create("parrot_neuron", len(case["post"]))
    iaf = sim.Create("iaf_psc_alpha", params={"I_e": 300.0})
    for nodes, trains in ((pre, case["pre"]), (post, case["post"])):
        gens = sim.Create("spike_generator", len(trains))
        for g, t in zip(gens, trains, strict=True):
            g.set(spike_times=t)
        sim.Connect(gens, nodes, "one_to_one", {"delay": case["md"]})
    k = 0
    for target, receptor in [(p, 1) for p in post] + [(iaf, 0)]:
        for p in pre:
            sim.Connect(p, target, syn_spec={"synapse_model": "syn_under_test",
                                             "weight": case["weights"][k],
                                             "delay": case["delays"][k],
                                             "receptor_type": receptor, **case["syn"]})
            k += 1
    sr = sim.Create("spike_recorder")
    sim.Connect(pre + post + iaf, sr)
    conns = sim.GetConnections(synapse_model="syn_under_test")
    sim.Simulate(case["chunks"][0])
    conns.set(case["new_state"])
    sim.Simulate(case["chunks"][1])
    sim.Simulate(200.0 - sum(case["chunks"]))
    ev = wr.get("events")
    order = np.lexsort((ev["targets"], ev["senders"], ev["times"]))
    state = conns.get(list(case["state_keys"]))
    return {"wr": {k: np.asarray(ev[k])[order] for k in ("times", "senders", "targets",
                                                           "weights")},
            "spikes": sorted(zip(sr.get("events")["senders"].tolist(),
                                 sr.get("events")["times"].tolist(), strict=True)),
            "state": {k: np.asarray(state[k], float) for k in case["state_keys"]}}


@pytest.mark.parametrize("seed", range(16))
def test_synapse_model_matches_nest(seed: int) -> None:
    case = random_case(seed)
    theirs, ours = run(nest, case), run(spikesim, case)
    assert ours["spikes"] == theirs["spikes"]
    assert len(ours["wr"]["times"]) == len(theirs["wr"]["times"]) > 0
    for key in ("times", "senders", "targets", "weights"):
        np.testing.assert_allclose(ours["wr"][key], theirs["wr"][key], rtol=1e-12, atol=1e-12,
                                   err_msg=f"{key} of {case['model']}")
    for key, ref in theirs["state"].items():
        np.testing.assert_allclose(ours["state"][key], ref, rtol=1e-12, atol=1e-12,
                                   err_msg=f"{key} of {case['model']}")


def test_synapse_models_have_nest_defaults() -> None:
    for model in MODELS:
        ours, theirs = spikesim.GetDefaults(model), nest.GetDefaults(model)
        for key, value in ours.items():
            if key in ("synapse_modelid", "num_connections", "weight_recorder"):
                continue
            assert key in theirs, f"{model}.{key} is not a NEST key"
            if isinstance(value, (int, float, bool, str)):
                assert theirs[key] == value, f"{model}.{key}: {value} vs {theirs[key]}"
