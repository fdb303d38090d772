"""Create and NodeCollection semantics (PyNEST 3.10 hl_api_nodes / hl_api_types)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import spikesim as nest


# --------------------------------------------------------------------------- Create
def test_create_ids_are_consecutive() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    b = nest.Create("parrot_neuron", 2)
    assert a.tolist() == [1, 2, 3] and b.tolist() == [4, 5]
    assert nest.network_size == 5
    assert a[0].global_id == 1 and a.global_id == (1, 2, 3)


def test_create_params_scalar_list_and_dicts() -> None:
    a = nest.Create("iaf_psc_alpha", 3, params={"I_e": 5.0, "C_m": [100.0, 200.0, 300.0]})
    assert a.get("I_e") == (5.0, 5.0, 5.0) and a.get("C_m") == (100.0, 200.0, 300.0)
    b = nest.Create("iaf_psc_alpha", 2, params=[{"I_e": 1.0}, {"I_e": 2.0, "tau_m": 5.0}])
    assert b.get("I_e") == (1.0, 2.0) and b.get("tau_m") == (10.0, 5.0)


def test_create_random_parameter() -> None:
    nest.rng_seed = 9
    a = nest.Create("iaf_psc_alpha", 200, params={"V_m": nest.random.uniform(-70.0, -60.0)})
    v = np.asarray(a.get("V_m"))
    assert np.all((v >= -70.0) & (v < -60.0)) and len(np.unique(v)) == 200
    nest.ResetKernel()
    nest.rng_seed = 9
    b = nest.Create("iaf_psc_alpha", 200, params={"V_m": nest.random.uniform(-70.0, -60.0)})
    np.testing.assert_array_equal(b.get("V_m"), v)


def test_random_parameter_arithmetic() -> None:
    p = 2.0 * nest.random.uniform(0.0, 1.0) + 10.0
    a = nest.Create("iaf_psc_alpha", 50, params={"I_e": p})
    i = np.asarray(a.get("I_e"))
    assert np.all((i >= 10.0) & (i < 12.0))
    c = nest.Create("iaf_psc_alpha", 50,
                    params={"I_e": nest.random.normal(0.0, 50.0).clip(0.0, 1.0)})
    ic = np.asarray(c.get("I_e"))
    assert np.all((ic >= 0.0) & (ic <= 1.0))
    assert np.count_nonzero(ic == 0.0) > 10 and np.count_nonzero(ic == 1.0) > 10


@pytest.mark.parametrize(("factory", "match"), [
    (lambda: nest.random.uniform(2.0, 1.0), r"uniform: min \(2\.0\) must be smaller than max"),
    (lambda: nest.random.normal(0.0, -1.0), r"normal: std must be > 0, got -1\.0"),
    (lambda: nest.random.lognormal(0.0, 0.0), r"lognormal: std must be > 0, got 0\.0"),
    (lambda: nest.random.exponential(0.0), r"exponential: beta must be > 0, got 0\.0"),
    (lambda: nest.random.uniform_int(0), "uniform_int: max must be >= 1, got 0"),
])
def test_random_parameter_errors(factory, match: str) -> None:
    with pytest.raises(nest.NESTErrors.BadParameter, match=match):
        factory()


def test_create_unknown_model() -> None:
    with pytest.raises(nest.NESTErrors.UnknownModelName,
                       match=r"'iaf_psc_alfa' is not a known node model\. Did you mean "
                             r"'iaf_psc_alpha'( or '[a-z_]+')?\? See spikesim\.node_models"):
        nest.Create("iaf_psc_alfa")
    with pytest.raises(KeyError):
        nest.Create("no_such_model")


@pytest.mark.parametrize("n", [0, -1, 2.5, True])
def test_create_bad_n(n) -> None:
    with pytest.raises(nest.NESTErrors.BadParameter, match="Create: n must be a positive integer"):
        nest.Create("iaf_psc_alpha", n)


def test_create_bad_list_of_dicts() -> None:
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match="Create: got 1 parameter dicts for n = 2 nodes"):
        nest.Create("iaf_psc_alpha", 2, params=[{"I_e": 1.0}])


def test_create_failure_creates_nothing() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty):
        nest.Create("iaf_psc_alpha", 3, params={"C_m": [1.0, -1.0, 1.0]})
    assert nest.network_size == 0
    assert nest.Create("iaf_psc_alpha").global_id == 1


def test_positions_not_supported() -> None:
    with pytest.raises(nest.NESTErrors.BadParameter, match="spatial positions are not supported"):
        nest.Create("iaf_psc_alpha", 2, positions=[[0, 0], [1, 1]])


# --------------------------------------------------------------------------- NodeCollection
def test_indexing_slicing_len_iter() -> None:
    a = nest.Create("iaf_psc_alpha", 10)
    assert len(a) == 10
    assert a[3].tolist() == [4] and a[-1].tolist() == [10]
    assert a[2:8:2].tolist() == [3, 5, 7]
    assert a[[0, 4, 9]].tolist() == [1, 5, 10]
    assert a[np.arange(10) % 3 == 0].tolist() == [1, 4, 7, 10]
    assert [n.global_id for n in a[:3]] == [1, 2, 3]
    assert 5 in a and 11 not in a and a[2:4] in a
    assert a.index(7) == 6
    assert a[1:3] == nest.NodeCollection([2, 3])
    assert np.asarray(a).tolist() == list(range(1, 11))


@settings(max_examples=40, deadline=None)
@given(start=st.integers(-12, 12) | st.none(), stop=st.integers(-12, 12) | st.none(),
       step=st.integers(1, 4) | st.none())
def test_slicing_matches_list_slicing(start, stop, step) -> None:
    """Inside the collection, slicing is list slicing; a start or stop outside it raises
    IndexError, as in NEST 3.10."""
    nest.ResetKernel()
    ids = list(range(1, 11))
    nc = nest.Create("iaf_psc_alpha", 10)
    outside = (start is not None and not -10 <= start < 10) or (
        stop is not None and not -10 <= stop <= 10)
    if outside:
        with pytest.raises(IndexError, match="outside of the NodeCollection"):
            nc[start:stop:step]
    else:
        assert nc[start:stop:step].tolist() == ids[start:stop:step]


@settings(max_examples=30, deadline=None)
@given(parts=st.lists(st.integers(1, 5), min_size=3, max_size=3))
def test_join_is_associative_and_sorted(parts) -> None:
    nest.ResetKernel()
    bounds = np.cumsum([0, *parts])
    nest.Create("iaf_psc_alpha", int(bounds[-1]))
    a, b, c = (nest.NodeCollection(range(bounds[i] + 1, bounds[i + 1] + 1)) for i in range(3))
    assert ((a + b) + c) == (a + (b + c)) == (c + a + b)
    assert ((c + a) + b).tolist() == list(range(1, bounds[-1] + 1))


def test_index_errors() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(IndexError, match="index 3 out of range for a NodeCollection of 3"):
        a[3]
    with pytest.raises(IndexError, match="NodeCollection slices need a positive step"):
        a[::-1]
    with pytest.raises(ValueError, match="must not contain duplicates"):  # PyNEST's classes
        a[[0, 0]]
    with pytest.raises(TypeError, match="NodeCollection indices must be int, slice or list"):
        a["x"]
    with pytest.raises(TypeError, match="only ints or only bools"):
        a[[1, False, 1]]
    with pytest.raises(TypeError, match="one-dimensional"):
        a[np.array([[0, 1], [1, 2]])]
    with pytest.raises(IndexError, match="one entry per node"):
        a[[True, False]]
    with pytest.raises(IndexError, match="index out of range"):
        a[[0, 5]]
    assert a[[]].tolist() == [] and a[np.array([], int)].tolist() == []
    assert a[[True, False, True]].tolist() == [1, 3] and a[[0, -1]].tolist() == [1, 3]
    with pytest.raises(nest.NESTErrors.BadProperty, match="sorted"):
        a[[-1, 0]]
    with pytest.raises(ValueError, match="node 9 is not in this NodeCollection"):
        a.index(9)
    with pytest.raises(nest.NESTErrors.BadProperty, match="must not overlap"):
        a + a[1]


def test_get_forms() -> None:
    a = nest.Create("iaf_psc_alpha", 2, params={"I_e": [1.0, 2.0]})
    assert a[0].get("I_e") == 1.0
    assert a.get("I_e") == (1.0, 2.0)
    assert a.get(["I_e", "tau_m"]) == {"I_e": (1.0, 2.0), "tau_m": (10.0, 10.0)}
    full = a[0].get()
    assert full["model"] == "iaf_psc_alpha" and full["global_id"] == 1
    assert full["element_type"] == "neuron" and full["I_e"] == 1.0
    assert a.I_e == (1.0, 2.0) and a[1].model == "iaf_psc_alpha"
    assert isinstance(a[0].get("I_e"), float)


def test_get_events_nested() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(n, sr)
    nest.Simulate(10.0)
    np.testing.assert_allclose(sr.get("events", "times"), [4.8])
    d = sr.get("events", ["times", "senders"])
    assert list(d["senders"]) == [1]
    np.testing.assert_allclose(sr.events["times"], [4.8])


def test_mixed_model_collection() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    p = nest.Create("parrot_neuron")
    both = a + p
    assert both.get("model") == ("iaf_psc_alpha", "iaf_psc_alpha", "parrot_neuron")
    both.set(tau_minus=[10.0, 11.0, 12.0])
    assert both.get("tau_minus") == (10.0, 11.0, 12.0)
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match="parrot_neuron has no parameter 'I_e'"):
        both.set(I_e=5.0)
    assert a.get("I_e") == (0.0, 0.0)


def test_set_forms() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    a.set(I_e=5.0)
    assert a.get("I_e") == (5.0, 5.0, 5.0)
    a.set({"I_e": [1.0, 2.0, 3.0], "tau_m": 4.0})
    assert a.get("I_e") == (1.0, 2.0, 3.0) and a.get("tau_m") == (4.0,) * 3
    a.set([{"I_e": 7.0}, {"I_e": 8.0}, {"I_e": 9.0}])
    assert a.get("I_e") == (7.0, 8.0, 9.0)
    a.I_e = 0.5
    assert a.get("I_e") == (0.5,) * 3
    a[1].V_m = -60.0
    assert a.get("V_m") == (-70.0, -60.0, -70.0)
    a.set(V_m=nest.random.uniform(-65.0, -60.0))
    assert all(-65.0 <= v < -60.0 for v in a.get("V_m"))


def test_set_errors() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    with pytest.raises(nest.NESTErrors.BadParameter, match="set: got 1 dicts for 2 nodes"):
        a.set([{"I_e": 1.0}])
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match="every dict in the list must have the same keys"):
        a.set([{"I_e": 1.0}, {"tau_m": 3.0}])
    with pytest.raises(AttributeError, match="cannot set private attribute _x"):
        a._x = 1


def test_get_errors() -> None:
    a = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"iaf_psc_alpha has no property 'V_mm'\. Did you mean 'V_m'"):
        a.get("V_mm")
    with pytest.raises(nest.NESTErrors.KernelException, match=r"get\(\) on an empty"):
        nest.NodeCollection([]).get("V_m")
    with pytest.raises(nest.NESTErrors.UnknownNode, match="Node with id 5 does not exist"):
        nest.NodeCollection([5])
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match="get: output must be one of '', 'json', 'pandas', got 'xml'"):
        a.get("V_m", output="xml")


def test_repr() -> None:
    a = nest.Create("iaf_psc_alpha", 3)
    assert repr(a) == "NodeCollection(metadata=None, model=iaf_psc_alpha, size=3, first=1, last=3)"
    assert repr(nest.NodeCollection([])) == "NodeCollection(<empty>)"


def test_composite_get_gives_none_where_a_model_lacks_the_key() -> None:
    """NEST's rule for a NodeCollection of several models (its test_node_collection_get)."""
    nodes = nest.Create("iaf_psc_alpha", 2) + nest.Create("iaf_psc_delta")
    assert nodes.get("refractory_input") == (None, None, False)
    assert nodes.get()["tau_syn_ex"] == (2.0, 2.0, None)
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="no property 'no_such_key'"):
        nodes.get("no_such_key")


def test_node_collection_from_a_generator_and_create_with_a_dict() -> None:
    nest.Create("iaf_psc_alpha", 3)
    assert nest.NodeCollection(i for i in (1, 3)).tolist() == [1, 3]
    n = nest.Create("iaf_psc_delta", {"V_m": -60.0})
    assert len(n) == 1 and n.V_m == -60.0
    with pytest.raises(ValueError, match="second argument only"):
        nest.Create("iaf_psc_delta", {"V_m": -60.0}, {"V_m": -61.0})
