"""Connect rules, weights/delays specs and their errors (PyNEST 3.10 hl_api_connections)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import spikesim as nest


def pairs() -> np.ndarray:
    c = nest.GetConnections()
    return np.stack([np.atleast_1d(c.get("source")), np.atleast_1d(c.get("target"))], axis=1)


def test_all_to_all_default() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    b = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(a, b)
    p = pairs()
    assert len(p) == 6 and nest.num_connections == 6
    assert {tuple(x) for x in p} == {(s, t) for s in a.tolist() for t in b.tolist()}


def test_all_to_all_autapses() -> None:
    a = nest.Create("iaf_psc_alpha", 4)
    nest.Connect(a, a, {"rule": "all_to_all", "allow_autapses": False})
    p = pairs()
    assert len(p) == 12 and np.all(p[:, 0] != p[:, 1])


def test_one_to_one() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    b = nest.Create("iaf_psc_alpha", 3)
    nest.Connect(a, b, "one_to_one", {"weight": [1.0, 2.0, 3.0]})
    c = nest.GetConnections()
    assert list(c.source) == a.tolist() and list(c.target) == b.tolist()
    np.testing.assert_array_equal(c.weight, [1.0, 2.0, 3.0])


def test_one_to_one_size_mismatch() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match="one_to_one: source and target must have the same size, got 3 "
                             "and 2"):
        nest.Connect(a, a[:2], "one_to_one")


@settings(max_examples=15, deadline=None)
@given(n_pre=st.integers(1, 8), n_post=st.integers(1, 8), k=st.integers(0, 6),
       multapses=st.booleans())
def test_fixed_indegree_counts(n_pre: int, n_post: int, k: int, multapses: bool) -> None:
    nest.ResetKernel()
    pre = nest.Create("iaf_psc_alpha", n_pre)
    post = nest.Create("iaf_psc_alpha", n_post)
    if not multapses and k > n_pre:
        with pytest.raises(nest.NESTErrors.BadProperty,
                           match=f"Indegree = {k} is larger than the number of possible "
                                 f"partners without multapses \\({n_pre}\\)"):
            nest.Connect(pre, post, {"rule": "fixed_indegree", "indegree": k,
                                     "allow_multapses": multapses})
        return
    nest.Connect(pre, post, {"rule": "fixed_indegree", "indegree": k,
                             "allow_multapses": multapses})
    p = pairs() if k else np.zeros((0, 2), int)
    for t in post.tolist():
        src = p[p[:, 1] == t, 0]
        assert len(src) == k
        assert set(src) <= set(pre.tolist())
        if not multapses:
            assert len(set(src)) == k


@settings(max_examples=15, deadline=None)
@given(n_pre=st.integers(1, 8), n_post=st.integers(1, 8), k=st.integers(1, 6),
       multapses=st.booleans())
def test_fixed_outdegree_counts(n_pre: int, n_post: int, k: int, multapses: bool) -> None:
    nest.ResetKernel()
    pre = nest.Create("iaf_psc_alpha", n_pre)
    post = nest.Create("iaf_psc_alpha", n_post)
    spec = {"rule": "fixed_outdegree", "outdegree": k, "allow_multapses": multapses}
    if not multapses and k > n_post:
        with pytest.raises(nest.NESTErrors.BadProperty,
                           match=rf"Outdegree = {k} is larger than the number of possible "
                                 rf"partners without multapses \({n_post}\)"):
            nest.Connect(pre, post, spec)
        return
    nest.Connect(pre, post, spec)
    p = pairs()
    for s in pre.tolist():
        tgt = p[p[:, 0] == s, 1]
        assert len(tgt) == k and set(tgt) <= set(post.tolist())
        if not multapses:
            assert len(set(tgt)) == k


@pytest.mark.parametrize("rule", ["fixed_indegree", "fixed_outdegree"])
@pytest.mark.parametrize("multapses", [True, False])
def test_degree_rules_without_autapses(rule: str, multapses: bool) -> None:
    a = nest.Create("iaf_psc_alpha", 6)
    key = "indegree" if rule == "fixed_indegree" else "outdegree"
    nest.Connect(a, a, {"rule": rule, key: 5, "allow_autapses": False,
                        "allow_multapses": multapses})
    p = pairs()
    assert len(p) == 30 and np.all(p[:, 0] != p[:, 1])
    if not multapses:
        assert len({tuple(x) for x in p}) == 30


@pytest.mark.parametrize("autapses", [True, False])
@pytest.mark.parametrize("multapses", [True, False])
def test_fixed_total_number(autapses: bool, multapses: bool) -> None:
    a = nest.Create("iaf_psc_alpha", 5)
    nest.Connect(a, a, {"rule": "fixed_total_number", "N": 18, "allow_autapses": autapses,
                        "allow_multapses": multapses})
    p = pairs()
    assert len(p) == 18
    if not autapses:
        assert np.all(p[:, 0] != p[:, 1])
    if not multapses:
        assert len({tuple(x) for x in p}) == 18


def test_fixed_total_number_too_many_without_multapses() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"N = 10 is larger than the number of possible partners "
                             r"without multapses \(9\)"):
        nest.Connect(a, a, {"rule": "fixed_total_number", "N": 10, "allow_multapses": False})
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match=r"fixed_total_number: N = 7 exceeds the number of allowed pairs "
                             r"\(6\)"):
        nest.Connect(a, a, {"rule": "fixed_total_number", "N": 7, "allow_multapses": False,
                            "allow_autapses": False})
    assert nest.num_connections == 0


def test_pairwise_bernoulli_limits_and_autapses() -> None:
    a = nest.Create("iaf_psc_alpha", 10)
    nest.Connect(a, a, {"rule": "pairwise_bernoulli", "p": 1.0, "allow_autapses": False})
    p = pairs()
    assert len(p) == 90 and np.all(p[:, 0] != p[:, 1])
    nest.ResetKernel()
    a = nest.Create("iaf_psc_alpha", 10)
    nest.Connect(a, a, {"rule": "pairwise_bernoulli", "p": 0.0})
    assert nest.num_connections == 0


@pytest.mark.parametrize("p", [-0.1, 1.5, "x"])
def test_pairwise_bernoulli_bad_p(p) -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="pairwise_bernoulli: p must be a number in \\[0, 1\\]"):
        nest.Connect(a, a, {"rule": "pairwise_bernoulli", "p": p})


def test_random_rules_reproducible_with_seed() -> None:
    def build(seed: int) -> np.ndarray:
        nest.ResetKernel()
        nest.rng_seed = seed
        a = nest.Create("iaf_psc_alpha", 20)
        nest.Connect(a, a, {"rule": "pairwise_bernoulli", "p": 0.2})
        nest.Connect(a, a, {"rule": "fixed_indegree", "indegree": 3},
                     {"weight": nest.random.normal(5.0, 1.0)})
        c = nest.GetConnections()
        return np.stack([c.source, c.target, c.weight])

    np.testing.assert_array_equal(build(1), build(1))
    assert not np.array_equal(build(1), build(2))


# --------------------------------------------------------------------------- weight / delay specs
def test_all_to_all_weight_array_shape() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    b = nest.Create("iaf_psc_alpha", 2)
    w = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])  # (n_post, n_pre) as in PyNEST
    nest.Connect(a, b, syn_spec={"weight": w, "delay": w})
    for s, t, wt, d in zip(*(nest.GetConnections().get(k) for k in
                             ("source", "target", "weight", "delay")), strict=True):
        assert wt == w[t - 4, s - 1] and d == pytest.approx(w[t - 4, s - 1])


def test_fixed_indegree_weight_array() -> None:
    a = nest.Create("iaf_psc_alpha", 4)
    b = nest.Create("iaf_psc_alpha", 2)
    w = np.array([[1.0, 2.0], [3.0, 4.0]])
    nest.Connect(a, b, {"rule": "fixed_indegree", "indegree": 2}, {"weight": w})
    for t, row in zip(b.tolist(), w, strict=True):
        np.testing.assert_array_equal(np.sort(nest.GetConnections(target=nest.NodeCollection(
            [t])).weight), row)


def test_weight_array_wrong_shape() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match=r"syn_spec 'weight': an array must have shape \(3, 3\) for this "
                             r"rule, got \(2,\)"):
        nest.Connect(a, a, syn_spec={"weight": [1.0, 2.0]})
    assert nest.num_connections == 0


def test_random_weights_and_delays() -> None:
    a = nest.Create("iaf_psc_alpha", 30)
    nest.Connect(a, a, syn_spec={"weight": nest.random.uniform(1.0, 2.0),
                                 "delay": nest.random.uniform(0.5, 2.5)})
    c = nest.GetConnections()
    w, d = np.asarray(c.weight), np.asarray(c.delay)
    assert np.all((w >= 1.0) & (w < 2.0)) and len(np.unique(w)) == 900
    assert np.all((d >= 0.5 - 1e-9) & (d <= 2.5 + 1e-9))
    np.testing.assert_allclose(d * 10, np.round(d * 10), atol=1e-9)


def test_non_finite_weight() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="static_synapse: weight must be finite, got inf"):
        nest.Connect(a, a, syn_spec={"weight": np.inf})


def test_syn_spec_as_model_name_and_copy() -> None:
    nest.CopyModel("static_synapse", "heavy", {"weight": 7.0})
    a = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(a[0], a[1], syn_spec="heavy")
    c = nest.GetConnections()
    assert c.weight == 7.0 and c.get("synapse_model") == "heavy"
    nest.Connect(a[1], a[0], syn_spec={"synapse_model": "heavy", "weight": 2.0})
    assert nest.GetConnections(synapse_model="heavy").weight == [7.0, 2.0]


def test_return_synapsecollection() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    sc = nest.Connect(a, a, "one_to_one", return_synapsecollection=True)
    assert isinstance(sc, nest.SynapseCollection) and len(sc) == 3
    assert nest.Connect(a, a) is None


# --------------------------------------------------------------------------- errors
def test_unknown_rule_did_you_mean() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match=r"Unknown connection rule 'all_to_al'\. Did you mean 'all_to_all'\?"
                             r" Known rules: all_to_all, fixed_indegree"):
        nest.Connect(a, a, "all_to_al")


def test_conn_spec_unknown_key() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"conn_spec: rule 'fixed_indegree' has no key 'in_degree'\. Did "
                             r"you mean 'indegree'\?"):
        nest.Connect(a, a, {"rule": "fixed_indegree", "in_degree": 1})


@pytest.mark.parametrize(("spec", "match"), [
    ({"rule": "fixed_indegree"}, "rule 'fixed_indegree' needs 'indegree' in conn_spec"),
    ({"rule": "fixed_outdegree", "outdegree": -1},
     "outdegree must be a non-negative integer, got -1"),
    ({"rule": "fixed_indegree", "indegree": 1.5}, "indegree must be a non-negative integer"),
    ({"rule": "fixed_total_number", "N": True}, "N must be a non-negative integer, got True"),
])
def test_conn_spec_bad_counts(spec: dict, match: str) -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.BadParameter, match=match):
        nest.Connect(a, a, spec)


def test_syn_spec_unknown_parameter() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"static_synapse has no parameter 'weigth'\. Did you mean "
                             r"'weight'\?"):
        nest.Connect(a, a, syn_spec={"weigth": 1.0})


def test_unknown_synapse_model() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.UnknownModelName,
                       match=r"'static_synapes' is not a known synapse model\. Did you mean "
                             r"'static_synapse'"):
        nest.Connect(a, a, syn_spec={"synapse_model": "static_synapes"})


def test_connect_needs_node_collections_or_id_arrays() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(TypeError, match="pre and post must be NodeCollections or arrays of"):
        nest.Connect("1", a)
    nest.Connect([1], a)  # distinct ids: a NodeCollection, as in NEST
    assert len(nest.GetConnections()) == 2


def test_connect_nonexistent_node() -> None:
    nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.UnknownNode, match="Node with id 7 does not exist"):
        nest.NodeCollection([7])  # NEST refuses the collection itself
