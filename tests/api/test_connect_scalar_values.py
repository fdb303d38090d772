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
