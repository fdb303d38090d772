"""Scalar syn_spec values are checked once and stored like per-connection arrays."""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest

BAD = [
    ({"weight": np.inf}, nest.NESTErrors.BadProperty,
     r"static_synapse: weight must be finite, got inf"),
    ({"delay": 0.04}, nest.NESTErrors.BadDelay,
     r"Delay 0\.04 ms is invalid: Delay must be greater than or equal to resolution"),
    ({"delay": np.nan}, nest.NESTErrors.BadDelay, r"Delay nan ms is invalid"),
    ({"receptor_type": 1.5}, nest.NESTErrors.BadProperty,
     r"static_synapse: receptor_type must be an integer, got 1\.5"),
    ({"receptor_type": 2}, nest.NESTErrors.UnknownReceptorType,
     r"receptor_type 2 does not exist on parrot_neuron \(allowed: 0 or 1\)"),
]


@pytest.mark.parametrize("as_array", [False, True], ids=["scalar", "array"])
@pytest.mark.parametrize(("spec", "error", "message"), BAD)
def test_bad_values_are_rejected_as_scalars_and_as_arrays(
        spec: dict, error: type, message: str, as_array: bool) -> None:
    nest.ResetKernel()
    parrots = nest.Create("parrot_neuron", 3)
    if as_array:
        spec = {k: np.full(9, v) for k, v in spec.items()}
    with pytest.raises(error, match=message):
        nest.Connect(parrots, parrots, syn_spec=spec)
    assert len(nest.GetConnections()) == 0


def test_scalar_values_are_stored_per_connection_and_can_be_set() -> None:
    nest.ResetKernel()
    a = nest.Create("iaf_psc_alpha", 4)
    nest.Connect(a, a, {"rule": "fixed_indegree", "indegree": 2},
                 syn_spec={"weight": 2.5, "delay": 1.5})
    conns = nest.GetConnections()
    np.testing.assert_array_equal(conns.get("weight"), np.full(8, 2.5))
    np.testing.assert_allclose(conns.get("delay"), np.full(8, 1.5))
    conns.set(weight=np.arange(8.0) + 1.0)
    np.testing.assert_array_equal(nest.GetConnections().get("weight"), np.arange(8.0) + 1.0)
    nest.Simulate(5.0)


def _network(scalar: bool, model: str, params: dict) -> tuple[np.ndarray, np.ndarray, list]:
    """A driven recurrent network whose synapses get ``params`` as scalars (stored once or
    as codes) or as arrays of the same values (stored per connection); returns spike
    senders and times and the final weights."""
    nest.ResetKernel()
    nest.SetKernelStatus({"rng_seed": 11})
    neurons = nest.Create("iaf_psc_alpha", 30)
    noise = nest.Create("poisson_generator", params={"rate": 20000.0})
    recorder = nest.Create("spike_recorder")
    nest.Connect(noise, neurons, syn_spec={"weight": 4.0, "delay": 1.0})
    n = 30 * 5
    spec = {"synapse_model": model, **params}
    if not scalar:
        spec = {k: v if k == "synapse_model" else np.full(n, v) for k, v in spec.items()}
    nest.Connect(neurons, neurons, {"rule": "fixed_indegree", "indegree": 5}, syn_spec=spec)
    nest.Connect(neurons, recorder)
    conns = nest.GetConnections(neurons, neurons)
    nest.Simulate(100.0)
    conns[3].set(weight=0.5)  # one connection's own value from now on
    nest.Simulate(100.0)
    events = recorder.get("events")
    return events["senders"], events["times"], conns.get("weight")


@pytest.mark.parametrize(("model", "params"), [
    ("static_synapse", {"weight": 3.0, "delay": 1.5}),
    ("stdp_synapse", {"weight": 3.0, "delay": 1.5, "tau_plus": 15.0, "Wmax": 50.0,
                      "lambda": 0.05}),
])
def test_values_stored_once_give_the_results_of_values_per_connection(
        model: str, params: dict) -> None:
    once = _network(True, model, params)
    per_connection = _network(False, model, params)
    assert len(once[0]) > 100
    for a, b in zip(once, per_connection, strict=True):
        np.testing.assert_array_equal(a, b)


def test_scalar_values_are_stored_once() -> None:
    from spikesim.api.state import kernel

    nest.ResetKernel()
    a = nest.Create("iaf_psc_alpha", 20)
    nest.Connect(a, a, {"rule": "fixed_indegree", "indegree": 4},
                 syn_spec={"weight": 2.0, "delay": 1.5})
    nest.Connect(a, a, {"rule": "fixed_indegree", "indegree": 4},
                 syn_spec={"synapse_model": "stdp_synapse", "weight": 1.0, "tau_plus": 12.0})
    nest.Simulate(1.0)
    static, stdp = kernel.tables["static"], kernel.tables["stdp"]
    assert static.codes is not None and len(static.cols["weight"]) == 1
    assert stdp.cols["tau_plus"].strides == (0,) and stdp.cols["delay"].strides == (0,)
    conns = nest.GetConnections(synapse_model="stdp_synapse")
    conns[0].set(tau_plus=30.0)
    np.testing.assert_array_equal(conns.get("tau_plus"), [30.0] + [12.0] * 79)


@pytest.mark.parametrize("model", ["static_synapse", "stdp_synapse"])
def test_weights_set_again_are_written_where_the_loop_reads_them(model: str) -> None:
    """After the first set, a closed loop's sets go in place: the loop's arguments stay."""
    from spikesim.api.state import kernel

    nest.ResetKernel()
    a = nest.Create("iaf_psc_alpha", 10)
    nest.Connect(a, a, {"rule": "fixed_indegree", "indegree": 3},
                 syn_spec={"synapse_model": model, "weight": 2.0, "delay": 1.5})
    conns = nest.GetConnections(a, a)
    nest.Simulate(1.0)
    conns.set(weight=3.0)
    nest.Simulate(1.0)
    args = kernel.args
    for k in range(3):
        conns.set(weight=np.full(len(conns), 4.0 + k))
        nest.Simulate(1.0)
        assert kernel.args is args
    np.testing.assert_array_equal(conns.get("weight"), np.full(30, 6.0))
