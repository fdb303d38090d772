"""Behaviour that once differed from NEST 3.10 (found while porting its tests), now matched."""

import numpy as np
import pytest

import spikesim as nest


@pytest.fixture(autouse=True)
def _reset():
    nest.ResetKernel()


def test_bad_record_to() -> None:
    with pytest.raises(
        nest.NESTErrors.BadProperty, match=r"record_to must be 'memory' or 'ascii', got 'screen'"
    ):
        nest.Create("spike_recorder", params={"record_to": "screen"})


def test_multimeter_connected_twice_refused_at_connect() -> None:
    """NEST 3.10 raises IllegalConnection in the second Connect call itself."""
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"]})
    nest.Connect(mm, n)
    with pytest.raises(
        nest.NESTErrors.IllegalConnection,
        match="a multimeter can be connected to a given node only once",
    ):
        nest.Connect(mm, n)


def test_delay_after_res_change_coarser_default_delay() -> None:
    """NEST connect/test_delay_after_res_change.py::test_change_to_low_resolution: at h = 1.0 the
    default delay 3.5 is stored on the grid and reads back as 4.0 (spikesim: 3.5)."""
    nest.set(resolution=0.1, min_delay=2.1, max_delay=12.3)
    nest.resolution = 1.0
    nest.SetDefaults("static_synapse", {"delay": 3.5})
    assert nest.min_delay == 2.0 and nest.max_delay == 13.0
    assert nest.GetDefaults("static_synapse")["delay"] == 4.0


def test_synapse_collection_attribute_get_and_set() -> None:
    """PyNEST: conns.synapse_model / conns.receptor read, conns.weight = x writes."""
    a = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(a[0], a[1])
    c = nest.GetConnections()
    assert c.synapse_model == "static_synapse" and c.receptor == 0
    c.weight = 3.0
    assert nest.GetConnections().weight == 3.0


def test_multimeter_offset_off_grid_like_nest() -> None:
    """NEST 3.10 accepts offset 0.15 at h = 0.1 and samples at 0.2, 1.2 (spikesim refuses it)."""
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "offset": 0.15, "interval": 1.0})
    nest.Connect(mm, n)
    nest.Simulate(3.0)
    np.testing.assert_allclose(mm.get("events", "times"), [0.2, 1.2])


@pytest.mark.parametrize(
    ("delay", "expected"), [(0.35, 0.4), (0.15, 0.2), (0.95, 1.0), (1.15, 1.2)]
)
def test_delay_rounding_like_nest(delay: float, expected: float) -> None:
    """NEST rounds delays as floor(d·steps_per_ms + 0.5): 0.35 ms at h = 0.1 is 4 steps."""
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    n = nest.Create("iaf_psc_alpha")
    nest.Connect(sg, n, syn_spec={"weight": 100.0, "delay": delay})
    assert nest.GetConnections(sg).get("delay") == pytest.approx(expected)


@pytest.mark.parametrize(
    ("key", "what"),
    [
        (slice(0, 7), "stop"),
        (slice(3, 10), "stop"),
        (slice(6, 8), "start"),
        (slice(-7, 3), "start"),
    ],
)
def test_node_collection_slices_outside_raise_like_nest(key: slice, what: str) -> None:
    """NEST 3.10 refuses slices whose start or stop lies outside the collection."""
    n = nest.Create("iaf_psc_alpha", 5)
    with pytest.raises(IndexError, match=f"slice {what} value outside of the NodeCollection"):
        n[key]
    assert n[1:5].tolist() == [2, 3, 4, 5]
    assert n[-2:].tolist() == [4, 5]


def test_verbosity_progress_level_exists() -> None:
    nest.verbosity = nest.VerbosityLevel.PROGRESS
    assert nest.verbosity == nest.VerbosityLevel.PROGRESS == 15
    nest.set_verbosity("M_WARNING")


DEVICES = ("poisson_generator", "dc_generator", "spike_generator", "multimeter",
           "spike_recorder", "weight_recorder")


@pytest.mark.parametrize("model", DEVICES)
def test_default_stop_is_nests_never(model: str) -> None:
    """NEST 3.10 stores "never" as the largest double and reads ``stop = inf`` back as it."""
    never = 1.7976931348623157e308
    assert nest.GetDefaults(model)["stop"] == never
    device = nest.Create(model)
    assert device.get("stop") == never
    device.set(stop=np.inf)
    assert device.get("stop") == never


def test_never_stopping_devices_stay_active() -> None:
    pg = nest.Create("poisson_generator", params={"rate": 20000.0, "origin": 5.0})
    sr = nest.Create("spike_recorder")
    parrot = nest.Create("parrot_neuron")
    nest.Connect(pg, parrot)
    nest.Connect(parrot, sr)
    nest.Simulate(50.0)
    times = sr.get("events", "times")
    assert len(times) > 500 and times.max() > 49.0


def _status_calls(nest_module) -> list:
    """GetStatus/SetStatus calls of older scripts, with NEST 3.10's result shapes."""
    nest_module.ResetKernel()
    n = nest_module.Create("iaf_psc_alpha", 3)
    nest_module.SetStatus(n, {"V_m": -60.0})
    nest_module.SetStatus(n[1], "I_e", 5.0)
    nest_module.SetStatus(n, [{"C_m": 200.0}, {"C_m": 210.0}, {"C_m": 220.0}])
    pg = nest_module.Create("poisson_generator")
    nest_module.Connect(pg, n, syn_spec={"weight": 2.0})
    conns = nest_module.GetConnections()
    full = nest_module.GetStatus(n)
    return [
        nest_module.GetStatus(n, "V_m"),
        nest_module.GetStatus(n[0], "I_e"),
        nest_module.GetStatus(n, ["C_m", "I_e"]),
        nest_module.GetStatus(n[0], ["C_m"]),
        (type(full), len(full), full[1]["I_e"], nest_module.GetStatus(n[0])[0]["C_m"]),
        nest_module.GetStatus(conns, "weight"),
        nest_module.GetStatus(conns, ["weight", "delay"])[0],
        nest_module.GetStatus(conns)[2]["target"],
    ]


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_getstatus_setstatus_shapes() -> None:
    assert _status_calls(nest) == [
        (-60.0, -60.0, -60.0),
        (0.0,),
        ((200.0, 0.0), (210.0, 5.0), (220.0, 0.0)),
        ((200.0,),),
        (tuple, 3, 5.0, 200.0),
        [2.0, 2.0, 2.0],
        (2.0, 1.0),
        3,
    ]
    assert nest.GetStatus(nest.NodeCollection([])) == ()


@pytest.mark.nest
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_getstatus_setstatus_like_live_nest() -> None:
    real = pytest.importorskip("nest")
    if real is nest:
        pytest.skip("`nest` is spikesim here")
    assert _status_calls(nest) == _status_calls(real)


@pytest.mark.parametrize(
    ("ids", "error", "message"),
    [
        ([99], "UnknownNode", "Node with id 99 does not exist."),
        ([0], "UnknownNode", "Node with id 0 does not exist."),
        ([2, 1], "BadProperty", "Indices must be sorted in ascending order"),
        ([1, 1], "BadProperty", "All node IDs in a NodeCollection have to be unique"),
    ],
)
def test_node_collection_of_ids_checked_like_nest(ids, error, message) -> None:
    nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(getattr(nest.NESTErrors, error), match=f"^{message}$"):
        nest.NodeCollection(ids)
    assert isinstance(nest.NESTErrors.UnknownNode("x"), nest.NESTErrors.KernelException)


def test_node_collections_sum_like_nest() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    b = nest.Create("iaf_psc_alpha", 2)
    assert 0 + a == a == a + 0
    assert sum([a, b]) == a + b
    with pytest.raises(TypeError, match="Cannot add object of type 'int' to 'NodeCollection'"):
        1 + a


def test_unknown_recordable_refused_at_connect() -> None:
    """NEST 3.10 raises IllegalConnection in Connect; nothing is connected."""
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"record_from": ["V_m", "g_ex"]})
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="Cannot connect with unknown recordable g_ex"):
        nest.Connect(mm, n)
    assert nest.num_connections == 0
    parrot = nest.Create("parrot_neuron")
    vm = nest.Create("multimeter", params={"record_from": ["V_m"]})
    with pytest.raises(nest.NESTErrors.IllegalConnection, match="it has no recordables"):
        nest.Connect(vm, parrot)
    nest.Connect(nest.Create("multimeter", params={"record_from": ["V_m", "I_syn_ex"]}), n)


def test_multimeter_recording_nothing_has_no_events() -> None:
    n = nest.Create("iaf_psc_alpha")
    empty = nest.Create("multimeter", params={"record_from": []})
    vm = nest.Create("multimeter", params={"record_from": ["V_m"]})
    nest.Connect(empty, n)
    nest.Connect(vm, n)
    nest.Simulate(10.0)
    assert empty.n_events == 0 and len(empty.events["times"]) == 0
    assert vm.n_events == 9
