"""Current generators are plug-ins: dc_generator is one, and a user's defined outside
spikesim (``examples/custom_models/ramp_current.py``) runs through the same loop."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import spikesim as nest
from spikesim.models.base import CurrentGeneratorKind
from spikesim.params import Param, param

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
from custom_models.ramp_current import RampCurrentGenerator


def _drive(model: str, params: dict, weight: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """V_m of two neurons driven by one generator (delays 1 and 2 ms) and its spikes."""
    nest.register_model(RampCurrentGenerator)
    nest.ResetKernel()
    gen = nest.Create(model, params=params)
    neurons = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(gen, neurons[0], syn_spec={"weight": weight, "delay": 1.0})
    nest.Connect(gen, neurons[1], syn_spec={"weight": weight, "delay": 2.0})
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    nest.Connect(mm, neurons)
    spikes = nest.Create("spike_recorder")
    nest.Connect(neurons, spikes)
    nest.Simulate(60.0)
    nest.Simulate(45.3)  # a split run gives the same currents
    return mm.get("events")["V_m"], spikes.get("events")["times"]


def test_a_flat_ramp_is_the_dc_generator_to_the_bit() -> None:
    window = {"start": 10.0, "stop": 80.0}
    dc = _drive("dc_generator", {"amplitude": 400.0, **window})
    ramp = _drive("ramp_current_generator", {"offset": 400.0, "slope": 0.0, **window})
    assert len(dc[1]) > 2
    for a, b in zip(dc, ramp, strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_ramp_records_and_sends_its_law() -> None:
    nest.register_model(RampCurrentGenerator)
    nest.ResetKernel()
    ramp = nest.Create("ramp_current_generator", params={"offset": 10.0, "slope": 2.0,
                                                         "start": 5.0, "stop": 30.0})
    mm = nest.Create("multimeter", params={"record_from": ["I"], "interval": 1.0})
    nest.Connect(mm, ramp)
    nest.Simulate(40.0)
    events = mm.get("events")
    t = events["times"]
    # as dc_generator's I: logged from the activation time on, up to one step before stop
    expected = np.where((t >= 5.0) & (t < 30.0), 10.0 + 2.0 * (t - 5.0), 0.0)
    np.testing.assert_allclose(events["I"], expected, rtol=1e-12)


def test_a_current_generator_sends_only_to_neurons_that_take_currents() -> None:
    nest.register_model(RampCurrentGenerator)
    nest.ResetKernel()
    ramp = nest.Create("ramp_current_generator")
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="ramp_current_generator cannot send current to parrot_neuron"):
        nest.Connect(ramp, nest.Create("parrot_neuron"))


class NoKernels(CurrentGeneratorKind):
    """A current generator whose module lacks its ``current`` kernel."""

    nest_name = "no_kernels_generator"
    params: ClassVar[dict[str, Param]] = {"amplitude": param(0.0, "pA", "Amplitude")}
    recordables = ()


def test_a_current_generator_without_its_kernel_is_refused() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match=r"must define the Numba kernel\(s\) "
                                                          "current"):
        nest.register_model(NoKernels)
