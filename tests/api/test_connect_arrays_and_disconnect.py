"""Connect with arrays of node ids (NEST's connect_arrays) and Disconnect."""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest


def _pairs() -> set[tuple[int, int]]:
    conns = nest.GetConnections()
    return set(zip(conns.sources(), conns.targets(), strict=True))


def test_id_arrays_connect_pair_by_pair_with_their_values() -> None:
    n = nest.Create("iaf_psc_alpha", 4)
    src, tgt = np.array([1, 1, 2, 4]), np.array([2, 2, 3, 1])
    nest.Connect(src, tgt, "one_to_one", {"weight": [1.0, 2.0, 3.0, 4.0],
                                          "delay": np.array([1.0, 1.5, 2.0, 2.5])})
    conns = nest.GetConnections()
    got = sorted(zip(conns.sources(), conns.targets(), conns.weight, conns.delay, strict=True))
    assert got == [(1, 2, 1.0, 1.0), (1, 2, 2.0, 1.5), (2, 3, 3.0, 2.0), (4, 1, 4.0, 2.5)]
    nest.Connect(n[:2], [3, 3], "one_to_one")  # a NodeCollection beside an array
    assert len(nest.GetConnections(target=n[2])) == 3


@pytest.mark.parametrize(("pre", "post", "spec", "error", "message"), [
    ([1, 1], [2, 3, 4], "one_to_one", ValueError, "must have the same length"),
    ([1, 1], [2, 3], "all_to_all", ValueError, "`conn_spec` must be 'one_to_one'"),
    (np.array([1.0, 1.0]), [2, 3], "one_to_one", TypeError, "'pre' node IDs must be integers"),
    (np.array([[1, 1]]), np.array([[2, 3]]), "one_to_one", ValueError, "1-dimensional"),
])
def test_bad_id_arrays_are_refused_as_nest(pre, post, spec, error, message) -> None:
    nest.Create("iaf_psc_alpha", 4)
    with pytest.raises(error, match=message):
        nest.Connect(pre, post, spec)
    assert nest.num_connections == 0


def test_id_arrays_refuse_what_nest_refuses() -> None:
    nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(ValueError, match="SynapseCollection cannot be returned"):
        nest.Connect([1, 1], [2, 3], "one_to_one", return_synapsecollection=True)
    with pytest.raises(ValueError, match="use 'weight' in syn_spec"):
        nest.Connect([1, 1], [2, 3], "one_to_one", {"weights": [1.0, 2.0]})
    with pytest.raises(nest.NESTErrors.BadParameter, match="node id 9 does not exist"):
        nest.Connect([1, 1], [2, 9], "one_to_one")
    assert nest.num_connections == 0


def test_disconnect_one_to_one_removes_the_first_connection_of_each_pair() -> None:
    n = nest.Create("parrot_neuron", 3)
    nest.Connect(n, n, syn_spec={"weight": 1.0})
    nest.Connect(n[0], n[1], syn_spec={"weight": 5.0})  # a multapse, made later
    nest.Disconnect(n[0], n[1])
    left = nest.GetConnections(source=n[0], target=n[1])
    assert left.weight == 5.0  # the first (older) one was removed, as in NEST
    nest.Disconnect(n, n)  # the diagonal
    assert (1, 1) not in _pairs() and (2, 2) not in _pairs() and len(_pairs()) == 6
    with pytest.raises(nest.NESTErrors.InexistentConnection, match="from node 1 to node 1"):
        nest.Disconnect(n, n)  # nothing is removed when one pair has no connection
    assert nest.num_connections == 6
    nest.Disconnect(n[:1], n[1:], conn_spec="all_to_all")
    assert _pairs() == {(2, 1), (2, 3), (3, 1), (3, 2)} and nest.num_connections == 4


def test_disconnect_a_synapse_collection_and_by_synapse_model() -> None:
    n = nest.Create("parrot_neuron", 4)
    nest.Connect(n, n, syn_spec="stdp_synapse")
    nest.Connect(n, n)
    stdp = nest.GetConnections(synapse_model="stdp_synapse")
    stdp[3].disconnect()
    nest.Disconnect(stdp[5])
    assert nest.num_connections == 30
    with pytest.raises(nest.NESTErrors.KernelException, match="were disconnected"):
        stdp.get("weight")
    nest.Disconnect(n[0], n[0], syn_spec={"synapse_model": "stdp_synapse"})
    assert len(nest.GetConnections(synapse_model="stdp_synapse")) == 13
    assert len(nest.GetConnections(synapse_model="static_synapse")) == 16
    for bad, error in ((lambda: nest.Disconnect(n), TypeError),
                       (lambda: nest.Disconnect(stdp, conn_spec="one_to_one"), ValueError),
                       (lambda: nest.Disconnect(n, n, conn_spec="fixed_indegree"),
                        nest.NESTErrors.BadProperty),
                       (lambda: nest.Disconnect(n, n, syn_spec={"weight": 1.0}),
                        nest.NESTErrors.BadProperty)):
        with pytest.raises(error):
            bad()


def test_spikes_flow_through_what_is_left_after_disconnect() -> None:
    gen = nest.Create("spike_generator", params={"spike_times": [1.0, 5.0]})
    parrots = nest.Create("parrot_neuron", 3)
    recorder = nest.Create("spike_recorder")
    nest.Connect(gen, parrots)
    nest.Connect(parrots, recorder)
    nest.Simulate(3.0)
    nest.Disconnect(gen, parrots[1], conn_spec="all_to_all")
    nest.Simulate(5.0)
    events = recorder.events
    assert sorted(zip(events["senders"].tolist(), events["times"].tolist(), strict=True)) == [
        (2, 2.0), (2, 6.0), (3, 2.0), (4, 2.0), (4, 6.0)]


def test_a_run_saved_after_disconnect_continues_identically(tmp_path) -> None:
    nest.set(rng_seed=3)
    pg = nest.Create("poisson_generator", params={"rate": 2000.0})
    parrots = nest.Create("parrot_neuron", 6)
    out = nest.Create("iaf_psc_alpha")
    recorder = nest.Create("spike_recorder")
    nest.Connect(pg, parrots)
    nest.Connect(parrots, out, syn_spec={"weight": 300.0})
    nest.Connect(out, recorder)
    nest.Simulate(50.0)
    nest.Disconnect(pg, parrots[2:4], conn_spec="all_to_all")
    nest.Connect(pg, parrots[2])  # a new id after the removed ones
    nest.Simulate(50.0)
    path = nest.save(tmp_path / "run")
    nest.Simulate(100.0)
    expected = recorder.events["times"].tolist()
    nest.load(path)
    nest.Simulate(100.0)
    assert recorder.events["times"].tolist() == expected and len(expected) > 5


def test_pairwise_poisson_draws_a_poisson_number_per_pair() -> None:
    nest.set(rng_seed=11)
    pre, post = nest.Create("parrot_neuron", 40), nest.Create("parrot_neuron", 50)
    nest.Connect(pre, post, {"rule": "pairwise_poisson", "pairwise_avg_num_conns": 0.5})
    conns = nest.GetConnections()
    counts = np.zeros((40, 50), int)
    np.add.at(counts, (np.asarray(conns.source) - 1, np.asarray(conns.target) - 41), 1)
    assert abs(counts.mean() - 0.5) < 0.05 and abs(counts.var() - 0.5) < 0.08  # Poisson
    with pytest.raises(nest.NESTErrors.BadProperty, match="Multapses must be allowed"):
        nest.Connect(pre, post, {"rule": "pairwise_poisson", "pairwise_avg_num_conns": 1.0,
                                 "allow_multapses": False})
    with pytest.raises(nest.NESTErrors.BadProperty, match="pairwise_avg_num_conns required"):
        nest.Connect(pre, post, {"rule": "pairwise_poisson", "pairwise_avg_num_conns": -1})


def test_symmetric_pairwise_bernoulli_connects_both_ways() -> None:
    nest.set(rng_seed=5)
    n = nest.Create("parrot_neuron", 60)
    spec = {"rule": "symmetric_pairwise_bernoulli", "p": 0.2, "allow_autapses": False,
            "allow_multapses": True, "make_symmetric": True}
    nest.Connect(n, n, spec)
    conns = nest.GetConnections()
    m = np.zeros((60, 60), int)
    np.add.at(m, (np.asarray(conns.source) - 1, np.asarray(conns.target) - 1), 1)
    assert np.array_equal(m, m.T) and np.trace(m) == 0
    assert abs(m.sum() / (60 * 59) - 2 * 0.2) < 0.05  # each target draws ~p·N, both ways
    for change, message in (({"make_symmetric": False}, "Symmetric connections must be"),
                            ({"allow_autapses": True}, "Autapses must be disabled"),
                            ({"allow_multapses": False}, "Multapses must be enabled"),
                            ({"p": 1.0}, "0 <= p < 1 required")):
        with pytest.raises(nest.NESTErrors.BadProperty, match=message):
            nest.Connect(n, n, {**spec, **change})


def test_make_symmetric_one_to_one_reverses_with_the_same_values() -> None:
    a, b = nest.Create("parrot_neuron", 3), nest.Create("parrot_neuron", 3)
    nest.Connect(a, b, {"rule": "one_to_one", "make_symmetric": True},
                 {"weight": [1.0, 1.5, 2.0], "delay": 2.0})
    forward = nest.GetConnections(source=a, target=b)
    backward = nest.GetConnections(source=b, target=a)
    assert list(backward.source) == list(forward.target)
    assert list(backward.weight) == list(forward.weight) == [1.0, 1.5, 2.0]
    assert backward.delay == [2.0] * 3
    with pytest.raises(nest.NESTErrors.NotImplemented, match="does not support symmetric"):
        nest.Connect(a, b, {"rule": "all_to_all", "make_symmetric": True})
    with pytest.raises(nest.NESTErrors.NotImplemented, match="random parameters"):
        nest.Connect(a, b, {"rule": "one_to_one", "make_symmetric": True},
                     {"weight": nest.random.uniform(1.0, 2.0)})
    assert nest.num_connections == 6


def test_empty_collections_and_bad_get_connections_arguments() -> None:
    n = nest.Create("iaf_psc_alpha", 2)
    for pre, post, side in ((n, nest.NodeCollection([]), "Postsynaptic"),
                            (nest.NodeCollection(), n, "Presynaptic")):
        with pytest.raises(nest.NESTErrors.IllegalConnection,
                           match=f"{side} nodes cannot be an empty NodeCollection"):
            nest.Connect(pre, post)
    with pytest.raises(TypeError, match="source must be a NodeCollection"):
        nest.GetConnections([0, 1])
    with pytest.raises(TypeError, match="synapse_model must be a string"):
        nest.GetConnections(synapse_model=3)


def test_model_ids_and_connection_counts_in_defaults() -> None:
    nest.CopyModel("static_synapse", "mine")
    nest.CopyModel("iaf_psc_alpha", "my_iaf")
    assert nest.GetDefaults("mine")["synapse_modelid"] > nest.GetDefaults(
        "static_synapse")["synapse_modelid"]
    a, b = nest.Create("iaf_psc_alpha"), nest.Create("my_iaf", 2)
    assert b[0].model_id > a.model_id == nest.GetDefaults("iaf_psc_alpha", "model_id")
    nest.Connect(a, b)
    nest.Connect(b, a, syn_spec="mine")
    assert nest.GetDefaults("static_synapse")["num_connections"] == 2
    assert nest.GetDefaults("mine", ["num_connections", "synapse_model"]) == [2, "mine"]


@pytest.mark.parametrize("model", ["spike_recorder", "volume_transmitter"])
@pytest.mark.parametrize("spec", [{"rule": "fixed_indegree", "indegree": 1},
                                  {"rule": "fixed_outdegree", "outdegree": 1},
                                  {"rule": "fixed_total_number", "N": 1},
                                  {"rule": "pairwise_bernoulli", "p": 1.0}])
def test_random_rules_cannot_target_nodes_without_proxies(model, spec) -> None:
    neuron, target = nest.Create("iaf_psc_alpha"), nest.Create(model, 2)
    with pytest.raises(nest.NESTErrors.IllegalConnection, match="nodes without proxies"):
        nest.Connect(neuron, target, spec)
    nest.Connect(neuron, target, "all_to_all")
    assert nest.num_connections == 2


def test_collocated_synapses_share_the_pairs_of_one_draw() -> None:
    nest.set(rng_seed=4)
    src, tgt = nest.Create("iaf_psc_alpha", 7), nest.Create("iaf_psc_alpha", 3)
    syn = nest.CollocatedSynapses({"weight": -2.0}, {"synapse_model": "stdp_synapse",
                                                     "weight": 1.5}, {"weight": 3.0})
    assert len(syn) == 3
    made = nest.Connect(src, tgt, {"rule": "fixed_indegree", "indegree": 2}, syn,
                        return_synapsecollection=True)
    assert len(made) == 3 * 3 * 2 == nest.num_connections
    static = nest.GetConnections(synapse_model="static_synapse")
    stdp = nest.GetConnections(synapse_model="stdp_synapse")
    pairs = sorted(zip(stdp.source, stdp.target, strict=True))
    assert sorted(zip(static.source, static.target, strict=True)) == sorted(pairs * 2)
    assert sorted(static.weight) == [-2.0] * 6 + [3.0] * 6
    one = nest.Create("iaf_psc_alpha")
    nest.Connect(one, one, syn_spec=nest.CollocatedSynapses({"weight": -2.0}, {"weight": 3.0}))
    assert nest.GetConnections(source=one).weight == [-2.0, 3.0]
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="has no parameter 'wieght'"):
        nest.Connect(one, one, syn_spec=nest.CollocatedSynapses({"weight": 1.0},
                                                                {"wieght": 1.0}))
    assert len(nest.GetConnections(source=one)) == 2  # nothing added by the failed call
