"""``local_num_threads``: the neuron updates (one range of neurons per thread), the delivery
of spikes and the Poisson trains (one range of target ids each) run on k threads, and the
results are the same for every k (NEST's are not: its random streams are per thread).
Compared: every spike, the final membrane potentials and every plastic weight, for 1, 2 and
3 threads (3 ranges on this 2-core machine's 2 workers), with every neuron model.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import spikesim


def _network(threads: int, plastic: bool) -> dict[str, Any]:
    spikesim.ResetKernel()
    spikesim.set(local_num_threads=threads, rng_seed=11)
    exc = spikesim.Create("iaf_psc_alpha", 160, params={"I_e": 200.0})
    inh = spikesim.Create("iaf_psc_exp", 40)
    aeif = spikesim.Create("aeif_cond_alpha", 10, params={"I_e": 400.0})
    aeif += spikesim.Create("iaf_cond_alpha", 10, params={"I_e": 300.0})
    aeif += spikesim.Create("iaf_psc_delta", 10, params={"I_e": 400.0})
    parrots = spikesim.Create("parrot_neuron", 20)
    noise = spikesim.Create("poisson_generator", params={"rate": 9000.0})
    drive = spikesim.Create("poisson_generator", params={"rate": 40.0})
    rec = spikesim.Create("spike_recorder")
    neurons = exc + inh + aeif
    spikesim.Connect(noise, exc + inh, syn_spec={"weight": 25.0, "delay": 1.0})
    spikesim.Connect(drive, parrots)
    spikesim.Connect(parrots, exc, {"rule": "fixed_indegree", "indegree": 3},
                     {"weight": 30.0, "delay": 1.2})
    spikesim.Connect(exc, neurons, {"rule": "fixed_indegree", "indegree": 20},
                     {"weight": 15.0, "delay": spikesim.random.uniform(1.0, 3.0)})
    spikesim.Connect(inh, neurons, {"rule": "fixed_indegree", "indegree": 10},
                     {"weight": -60.0, "delay": 1.5})
    if plastic:
        for model, params in (("stdp_synapse", {"weight": 20.0}),
                              ("tsodyks2_synapse", {"weight": 30.0, "U": 0.4}),
                              ("stdp_pl_synapse_hom", {"weight": 20.0})):
            spikesim.Connect(exc[:80], exc[80:], {"rule": "fixed_indegree", "indegree": 4},
                             {"synapse_model": model, "delay": 1.0, **params})
    spikesim.Connect(neurons + parrots, rec)
    for _ in range(3):  # runs that end inside a slice
        spikesim.Simulate(33.3)
    out = {"senders": rec.events["senders"].tolist(), "times": rec.events["times"].tolist(),
           "V_m": np.asarray(exc.get("V_m") + inh.get("V_m") + aeif.get("V_m"))}
    if plastic:
        out["weights"] = np.asarray(spikesim.GetConnections(exc[:80], exc[80:])
                                    .get("weight"))
    return out


@pytest.mark.parametrize("plastic", [False, True], ids=["static", "plastic"])
def test_results_identical_for_every_thread_count(plastic: bool) -> None:
    runs = {k: _network(k, plastic) for k in (1, 2, 3)}
    one = runs[1]
    assert len(one["times"]) > 1000
    for k in (2, 3):
        assert runs[k]["senders"] == one["senders"], k
        assert runs[k]["times"] == one["times"], k
        np.testing.assert_array_equal(runs[k]["V_m"], one["V_m"])
        if plastic:
            np.testing.assert_array_equal(runs[k]["weights"], one["weights"])
    if plastic:
        assert np.unique(one["weights"]).size > 10  # the weights did change


def test_thread_count_is_reported() -> None:
    spikesim.ResetKernel()
    spikesim.set(local_num_threads=2)
    assert spikesim.GetKernelStatus("local_num_threads") == 2
    n = spikesim.Create("iaf_psc_alpha", 4)
    assert n.get("thread") == (1, 0, 1, 0)  # NEST's vp = global_id % threads
