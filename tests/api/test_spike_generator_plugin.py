"""Spike generators are plug-ins: spike_generator is one, and a user's defined outside
spikesim (``examples/custom_models/periodic_spikes.py``) runs through the same loop."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import spikesim as nest
from spikesim.models.base import SpikeGeneratorKind
from spikesim.params import Param, param

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
from custom_models.periodic_spikes import PeriodicSpikeGenerator

WINDOW = {"start": 3.0, "stop": 64.0}


def _network(generators: list[tuple[str, dict]], runs: list[float]) -> list[np.ndarray]:
    """For each generator: the V_m of two neurons it drives (delays 1 and 2.5 ms), their
    spikes and what a spike recorder connected straight to it records; ``runs`` splits
    the simulation."""
    nest.register_model(PeriodicSpikeGenerator)
    nest.ResetKernel()
    out = []
    recorders = []
    for model, params in generators:
        gen = nest.Create(model, params=params)
        neurons = nest.Create("iaf_psc_alpha", 2)
        nest.Connect(gen, neurons[0], syn_spec={"weight": 450.0, "delay": 1.0})
        nest.Connect(gen, neurons[1], syn_spec={"weight": 450.0, "delay": 2.5})
        mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
        nest.Connect(mm, neurons)
        spikes = nest.Create("spike_recorder")
        nest.Connect(neurons, spikes)
        direct = nest.Create("spike_recorder")
        nest.Connect(gen, direct)
        recorders.append((mm, spikes, direct))
    for t in runs:
        nest.Simulate(t)
    for mm, spikes, direct in recorders:
        out += [mm.get("events")["V_m"], spikes.get("events")["times"],
                direct.get("events")["times"]]
    return out


def test_a_periodic_train_is_the_spike_generator_with_its_times_to_the_bit() -> None:
    periodic = ("periodic_spike_generator",
                {"first_spike": 2.0, "interval": 7.5, "multiplicity": 2, **WINDOW})
    times = np.arange(2.0, 80.0, 7.5)
    listed = ("spike_generator", {"spike_times": times.tolist(),
                                  "spike_multiplicities": [2] * len(times), **WINDOW})
    # both generator models in one network (two plug-ins in one loop), and split runs
    one_run = _network([periodic, listed], [80.0])
    split = _network([periodic, listed], [10.1, 0.2, 33.3, 36.4])
    n = len(one_run) // 2
    assert len(one_run[1]) >= 4, "the neurons should fire"
    np.testing.assert_array_equal(one_run[2], np.repeat(times[(times > 3.0) & (times <= 64.0)],
                                                        2))
    for a, b, c, d in zip(one_run[:n], one_run[n:], split[:n], split[n:], strict=True):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
        np.testing.assert_array_equal(a, d)


def test_a_spike_generator_cannot_drive_a_plastic_synapse() -> None:
    nest.register_model(PeriodicSpikeGenerator)
    nest.ResetKernel()
    gen = nest.Create("periodic_spike_generator")
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="periodic_spike_generator cannot be the source of a stdp_synapse"):
        nest.Connect(gen, nest.Create("iaf_psc_alpha"), syn_spec="stdp_synapse")


def test_off_grid_times_are_refused_with_their_value() -> None:
    nest.register_model(PeriodicSpikeGenerator)
    nest.ResetKernel()
    with pytest.raises(nest.NESTErrors.BadProperty, match=r"Time point 7\.55 is not representable"):
        nest.Create("periodic_spike_generator", params={"interval": 7.55})


class NoKernel(SpikeGeneratorKind):
    """A spike generator whose module lacks its ``next_spike`` kernel."""

    nest_name = "no_kernel_spike_generator"
    params: ClassVar[dict[str, Param]] = {"rate": param(1.0, "Hz", "Rate")}


def test_a_spike_generator_without_its_kernel_is_refused() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match=r"must define the Numba kernel\(s\) "
                                                          "next_spike"):
        nest.register_model(NoKernel)
