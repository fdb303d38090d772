"""GetConnections and SynapseCollection get/set (PyNEST 3.10 semantics)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import spikesim as nest


@pytest.fixture
def net():
    a = nest.Create("iaf_psc_alpha", 3)
    b = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(a, b, syn_spec={"weight": 2.0, "delay": 1.5})
    nest.Connect(b, a[0], syn_spec={"weight": -3.0})
    return a, b


def test_get_connections_filters(net) -> None:
    a, b = net
    assert len(nest.GetConnections()) == 8
    assert len(nest.GetConnections(source=a)) == 6
    assert len(nest.GetConnections(target=a)) == 2
    assert len(nest.GetConnections(source=b, target=a[0])) == 2
    assert len(nest.GetConnections(source=a[0], target=a)) == 0
    assert len(nest.GetConnections(synapse_model="static_synapse")) == 8
    assert set(nest.GetConnections(source=a).targets()) == set(b.tolist())
    assert list(nest.GetConnections(target=a).sources()) == b.tolist()


def test_get_single_and_vector(net) -> None:
    a, b = net
    c = nest.GetConnections(source=a)
    assert c.get("weight") == [2.0] * 6  # NEST's list
    w = c.get("weight", output="numpy")  # the fast path
    assert isinstance(w, np.ndarray) and w.shape == (6,) and np.all(w == 2.0)
    np.testing.assert_allclose(c.delay, 1.5)
    one = nest.GetConnections(source=a[0], target=b[0])
    assert one.get("weight") == 2.0 and isinstance(one.get("weight"), float)
    d = c.get(["weight", "delay"])
    assert set(d) == {"weight", "delay"}
    full = one.get()
    for key in ("source", "target", "synapse_model", "weight", "delay", "receptor", "port"):
        assert key in full
    assert full["synapse_model"] == "static_synapse" and full["receptor"] == 0


def test_set_scalar_array_and_dicts(net) -> None:
    a, _ = net
    c = nest.GetConnections(source=a)
    c.set(weight=5.0)
    np.testing.assert_array_equal(nest.GetConnections(source=a).weight, 5.0)
    c.set({"weight": np.arange(6.0)})
    np.testing.assert_array_equal(nest.GetConnections(source=a).weight, np.arange(6.0))
    c.set([{"weight": float(i), "delay": 1.0 + i / 10} for i in range(6)])
    np.testing.assert_allclose(nest.GetConnections(source=a).delay, 1.0 + np.arange(6) / 10)
    c.set(weight=nest.random.uniform(10.0, 11.0))
    w = np.asarray(nest.GetConnections(source=a).weight)
    assert np.all((w >= 10.0) & (w < 11.0)) and len(np.unique(w)) == 6
    assert nest.GetConnections(target=a).weight == [-3.0, -3.0]


def test_set_delay_updates_extrema(net) -> None:
    c = nest.GetConnections()
    c.set(delay=4.0)
    assert (nest.min_delay, nest.max_delay) == (1.0, 4.0)  # NEST: only widened


def test_indexing_iteration_equality(net) -> None:
    c = nest.GetConnections()
    assert len(c[1:4]) == 3 and len(c[[0, 2]]) == 2
    assert c[0].get("source") == c.get("source")[0]
    assert sum(1 for _ in c) == 8
    assert nest.GetConnections() == c
    assert repr(c) == "SynapseCollection(size=8)"


def test_set_errors(net) -> None:
    c = nest.GetConnections()
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"static_synapse connections have no settable property 'wieght'\."
                             r" Did you mean 'weight'\?"):
        c.set(wieght=1.0)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="static_synapse: 'source' of an existing connection cannot be "
                             "changed"):
        c.set(source=1)
    with pytest.raises(nest.NESTErrors.DimensionMismatch,
                       match=r"set: 'weight' needs one value or 8 values, got \(3,\)"):
        c.set(weight=[1.0, 2.0, 3.0])
    with pytest.raises(nest.NESTErrors.BadParameter, match="set: got 2 dicts for 8 connections"):
        c.set([{"weight": 1.0}, {"weight": 2.0}])
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="static_synapse: weight must be finite, got nan"):
        c.set(weight=np.nan)
    with pytest.raises(nest.NESTErrors.BadDelay, match="Delay must be greater than or equal"):
        c.set(delay=0.01)
    np.testing.assert_array_equal(nest.GetConnections().weight, [2.0] * 6 + [-3.0] * 2)


def test_set_is_transactional(net) -> None:
    c = nest.GetConnections()
    with pytest.raises(nest.NESTErrors.BadDelay):
        c.set({"weight": 9.0, "delay": 0.0})
    assert np.all(nest.GetConnections().weight != 9.0)


def test_set_after_the_rows_moved(net) -> None:
    """A collection finds its connections again after Connect merged rows before them (the
    rows of a set are kept between sets) and refuses to set after a disconnect."""
    a, b = net
    c = nest.GetConnections(source=b, target=a[0])
    c.set(weight=[-1.0, -2.0])
    nest.Connect(a[0], a[0], syn_spec={"weight": 5.0})  # source a[0]: rows before b's
    c.set(weight=[-4.0, -5.0])
    assert nest.GetConnections(source=b, target=a[0]).weight == [-4.0, -5.0]
    assert nest.GetConnections(source=a[0], target=a[0]).weight == 5.0
    assert sorted(nest.GetConnections(source=a, target=b).weight) == [2.0] * 6
    nest.GetConnections(source=b[0], target=a[0]).disconnect()
    with pytest.raises(nest.NESTErrors.KernelException, match="disconnected"):
        c.set(weight=-6.0)


def test_get_errors(net) -> None:
    c = nest.GetConnections()
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"connections have no property 'wieght'\. Did you mean 'weight'"):
        c.get("wieght")
    with pytest.raises(nest.NESTErrors.BadParameter, match="output must be one of"):
        c.get("weight", output="xml")
    with pytest.raises(TypeError, match="keys should be either a string or an iterable"):
        c.get(3)


def test_get_connections_unknown_model(net) -> None:
    with pytest.raises(nest.NESTErrors.UnknownModelName, match="is not a known synapse model"):
        nest.GetConnections(synapse_model="stat_syn")


def test_weights_take_effect_after_set() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    n = nest.Create("iaf_psc_alpha")
    nest.Connect(sg, n, syn_spec={"weight": 1.0})
    nest.GetConnections().set(weight=-200.0)
    nest.Simulate(5.0)
    assert n.get("I_syn_in") < -1.0 and n.get("I_syn_ex") == 0.0


def test_get_output_formats_as_nest(net) -> None:
    a, b = net
    c = nest.GetConnections(source=a[0])
    assert json.loads(c.get("weight", output="json")) == [2.0, 2.0]
    assert json.loads(c.get(["source", "delay"], output="json")) == {
        "source": [1, 1], "delay": [1.5, 1.5]}
    pandas = pytest.importorskip("pandas")
    frame = c.get(["weight", "target"], output="pandas")
    assert isinstance(frame, pandas.DataFrame) and list(frame.index) == [1, 1]
    assert frame["target"].tolist() == b.tolist()
    one = nest.GetConnections(source=a[0], target=b[0]).get("weight", output="pandas")
    assert one.shape == (1, 1) and one["weight"].iloc[0] == 2.0
    empty = nest.GetConnections(source=a[1], target=a[2])
    assert empty.get() == {} and empty.get("weight") == () and empty.get(output="json") == "{}"
    numpy_all = c.get(output="numpy")
    assert all(isinstance(v, np.ndarray) for v in numpy_all.values())
