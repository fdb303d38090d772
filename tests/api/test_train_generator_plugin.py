"""Train generators are plug-ins: poisson_generator is one, and a user's defined outside
spikesim (``examples/custom_models/sinusoidal_trains.py``) runs through the same loop."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import spikesim as nest
from spikesim.models.base import TrainGeneratorKind
from spikesim.params import Param, param

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
from custom_models.sinusoidal_trains import SinePoissonGenerator


def _network(model: str, params: dict, runs: list[float], threads: int = 1
             ) -> list[np.ndarray]:
    """A generator driving three parrots and a neuron (delays 1 and 2.5 ms), a recorder
    straight on it; returns the parrots' spikes, the neuron's V_m and the recorder's
    events. The same calls for every model, so the connection ids are the same."""
    nest.register_model(SinePoissonGenerator)
    nest.ResetKernel()
    nest.local_num_threads = threads
    nest.rng_seed = 21
    gen = nest.Create(model, params={"start": 2.0, "stop": 70.0, **params})
    parrots = nest.Create("parrot_neuron", 3)
    neuron = nest.Create("iaf_psc_alpha")
    nest.Connect(gen, parrots, syn_spec={"delay": 1.0})
    nest.Connect(gen, neuron, syn_spec={"weight": 30.0, "delay": 2.5})
    direct = nest.Create("spike_recorder")
    nest.Connect(gen, direct)
    spikes = nest.Create("spike_recorder")
    nest.Connect(parrots, spikes)
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    nest.Connect(mm, neuron)
    for t in runs:
        nest.Simulate(t)
    ev, sent = spikes.get("events"), direct.get("events")
    return [ev["senders"], ev["times"], mm.get("events")["V_m"], sent["times"]]


SINE_FLAT = ("sine_poisson_generator", {"rate": 8000.0, "amplitude": 0.0, "frequency": 3.0})
POISSON = ("poisson_generator", {"rate": 8000.0})  # λ = 0.8 per step: one draw per step


@pytest.mark.parametrize("runs, threads", [([80.0], 1), ([10.1, 0.2, 33.3, 36.4], 1),
                                           ([80.0], 2)])
def test_an_unmodulated_sine_train_is_poisson_generator_to_the_bit(
        runs: list[float], threads: int) -> None:
    ours = _network(*SINE_FLAT, runs, threads)
    theirs = _network(*POISSON, [80.0])
    assert len(ours[1]) > 500 and len(ours[3]) > 100
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a, b)
    # the comparison sees a different rate
    other = _network(SINE_FLAT[0], {**SINE_FLAT[1], "rate": 7000.0}, [80.0])
    assert not np.array_equal(other[1], theirs[1])


def test_the_rate_follows_the_sine() -> None:
    nest.register_model(SinePoissonGenerator)
    nest.ResetKernel()
    gen = nest.Create("sine_poisson_generator",
                      params={"rate": 40.0, "amplitude": 40.0, "frequency": 5.0})
    parrots = nest.Create("parrot_neuron", 50)
    nest.Connect(gen, parrots)
    sr = nest.Create("spike_recorder")
    nest.Connect(parrots, sr)
    nest.Simulate(2000.0)
    times = sr.get("events")["times"] - 1.1  # the parrots' spikes, delay 1 ms and one step
    rising = ((times * 5e-3) % 1.0) < 0.5  # sin > 0 in the first half of each cycle
    # expected: 50 trains · 1 s · (40 ± 40·2/π) Hz, 3273 against 727
    assert 2900 < rising.sum() < 3650
    assert 560 < (~rising).sum() < 900
    assert len(set(sr.get("events")["senders"].tolist())) == 50  # a train per target


class NoDraw(TrainGeneratorKind):
    nest_name = "no_draw_generator"
    params: ClassVar[dict[str, Param]] = {"rate": param(0.0, "Hz", "Rate")}


def test_a_train_generator_without_its_kernel_is_refused() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"must define the Numba kernel\(s\) draw"):
        nest.register_model(NoDraw)
