"""TripartiteConnect, SynapseCollection printing and staleness, and NEST's error classes."""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest


@pytest.fixture(autouse=True)
def _reset() -> None:
    nest.ResetKernel()


def _pairs(conns: nest.SynapseCollection) -> set[tuple[int, int]]:
    cols = conns.get(["source", "target"], output="numpy")
    return set(zip(np.atleast_1d(cols["source"]).tolist(),
                   np.atleast_1d(cols["target"]).tolist(), strict=True))


@pytest.mark.parametrize("third_spec", [
    {"p": 1.0},
    {"p": 1.0, "pool_type": "random", "pool_size": 2},
    {"p": 1.0, "pool_type": "block", "pool_size": 1},
])
def test_every_primary_connection_gets_a_third_factor_from_its_pool(third_spec: dict) -> None:
    pre = nest.Create("parrot_neuron", 4)
    post = nest.Create("parrot_neuron", 4)
    third = nest.Create("parrot_neuron", 2)
    nest.TripartiteConnect(pre, post, third, {"rule": "pairwise_bernoulli", "p": 1.0},
                           {"rule": "third_factor_bernoulli_with_pool", **third_spec})
    assert len(nest.GetConnections(pre, post)) == 16
    third_in, third_out = nest.GetConnections(pre, third), nest.GetConnections(third, post)
    assert len(third_in) == len(third_out) == 16
    pools: dict[int, set[int]] = {}
    for h, t in _pairs(third_out):
        pools.setdefault(t, set()).add(h)
    size = third_spec.get("pool_size", 2)
    assert all(len(p) <= size for p in pools.values())
    if third_spec.get("pool_type") == "block":  # target i gets third node i // 2
        assert pools == {t: {third[i // 2].global_id} for i, t in enumerate(post.tolist())}


def test_third_factor_probability_thins_the_third_connections() -> None:
    pre = nest.Create("parrot_neuron", 30)
    post = nest.Create("parrot_neuron", 30)
    third = nest.Create("parrot_neuron", 5)
    nest.TripartiteConnect(pre, post, third, {"rule": "all_to_all"},
                           {"rule": "third_factor_bernoulli_with_pool", "p": 0.3})
    n = len(nest.GetConnections(third, post))
    assert len(nest.GetConnections(pre, third)) == n
    assert abs(n - 0.3 * 900) < 5 * np.sqrt(900 * 0.3 * 0.7)


def test_tripartite_refusals_change_nothing() -> None:
    pre, post, third = (nest.Create("parrot_neuron", k) for k in (4, 4, 3))
    third_rule = {"rule": "third_factor_bernoulli_with_pool"}
    cases = [
        (nest.NESTErrors.IllegalConnection, "not a third-factor connection rule",
         {"rule": "one_to_one"}, {}, {}),
        (nest.NESTErrors.BadProperty, "make_symmetric", third_rule,
         {"make_symmetric": True}, {}),
        (nest.NESTErrors.BadProperty, "pool_size", {**third_rule, "pool_size": 4}, {}, {}),
        (nest.NESTErrors.BadProperty, "pool_type must be", {**third_rule, "pool_type": "x"},
         {}, {}),
        (nest.NESTErrors.BadProperty, "0 ≤ p ≤ 1", {**third_rule, "p": 1.5}, {}, {}),
        (nest.NESTErrors.BadProperty, "do not fit",
         {**third_rule, "pool_type": "block", "pool_size": 2}, {}, {}),
        (ValueError, "do not accept parameter lists", third_rule, {},
         {"third_in": {"weight": [1.0, 2.0]}}),
        (nest.NESTErrors.UnknownParameter, "syn_specs has no key 'third'", third_rule, {},
         {"third": {}}),
    ]
    for error, message, third_spec, extra, syn_specs in cases:
        with pytest.raises(error, match=message):
            nest.TripartiteConnect(pre, post, third, {"rule": "one_to_one", **extra},
                                   third_spec, syn_specs)
    assert nest.num_connections == 0
    with pytest.raises(TypeError, match="Third-factor nodes must be a NodeCollection"):
        nest.TripartiteConnect(pre, post, [7], {"rule": "one_to_one"}, third_rule)


def test_synapse_collection_prints_as_pynest() -> None:
    s_nodes = nest.Create("iaf_psc_alpha", 2)
    t_nodes = nest.Create("iaf_psc_alpha", 3)
    nest.Connect(s_nodes, t_nodes[1], syn_spec={"weight": [[1.0, 2.0]]})
    nest.Connect(s_nodes, t_nodes[:2], syn_spec={"synapse_model": "stdp_synapse",
                                                 "weight": [[4.0, 3.0], [3.0, 2.0]]})
    conns = nest.GetConnections()
    lines = str(conns).split("\n")
    assert lines[0] == " source   target   synapse model   weight   delay "
    assert lines[2] == "      1        4  static_synapse    1.000   1.000"
    assert lines[-1] == "      2        4    stdp_synapse    2.000   1.000"
    assert conns.get("alpha") == [None, None, 1.0, 1.0, 1.0, 1.0]
    assert "weight_recorder" not in conns.get() and conns.get("synapse_id")[0] == \
        nest.GetDefaults("static_synapse", "synapse_modelid")
    with pytest.raises(nest.NESTErrors.UnaccessedDictionaryEntry, match="'foo'"):
        conns.set([{"foo": 1.0}, *[{"weight": 2.0}] * 5])
    with pytest.raises(nest.NESTErrors.BadParameter, match="the same keys"):
        conns.set([{"delay": 2.0}, *[{"weight": 2.0}] * 5])
    nest.ResetKernel()
    assert conns.get() == {} and conns.get("weight") == ()
    conns.set(weight=10.0)  # the connections are gone: nothing to set, as in NEST
    assert str(conns) == "The synapse collection does not contain any connections."


def test_unused_keys_and_wrong_lengths_raise_nests_classes() -> None:
    nodes = nest.Create("iaf_psc_alpha", 3)
    unaccessed = nest.NESTErrors.UnaccessedDictionaryEntry
    for call in (lambda: nest.Create("iaf_psc_alpha", 3, {"V_mm": -50.0}),
                 lambda: nodes.set(vp=1),
                 lambda: nest.SetDefaults("iaf_psc_alpha", {"foo": 1}),
                 lambda: nest.SetDefaults("static_synapse", {"foo": 1}),
                 lambda: nest.Connect(nodes, nodes, syn_spec={"foo": 1}),
                 lambda: nest.Connect(nodes, nodes, {"rule": "all_to_all", "foo": 1})):
        with pytest.raises(unaccessed, match="Unaccessed"):
            call()
    with pytest.raises(IndexError, match="3 nodes"):
        nest.Create("iaf_psc_alpha", 3, {"V_m": [-50.0]})
    with pytest.raises(IndexError):
        nodes.V_reset = [-85.0, -82.0]
    with pytest.raises(KeyError):
        nest.GetDefaults("iaf_psc_alpha", 42)
    assert nest.GetDefaults("dc_generator", {"start"}) == [0.0]
    with pytest.raises(ValueError, match="the kernel has no property"):
        nest.SetKernelStatus({"nonexistent_status_key": 0})
    with pytest.raises(ValueError, match="takes one value"):
        nest.SetDefaults("iaf_psc_alpha", "tau_m", nest.random.uniform(5.0, 10.0))
    nest.Connect(nodes, nodes, {"rule": "fixed_indegree", "indegree": nest.CreateParameter(
        "constant", {"value": 2.0})})
    assert nest.num_connections == 6
    with pytest.raises(nest.NESTErrors.BadProperty, match="Indegree = 4"):
        nest.Connect(nodes, nodes, {"rule": "fixed_indegree", "indegree": 4,
                                    "allow_multapses": False})
