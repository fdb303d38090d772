"""
A spike generator defined outside spikesim
==========================================

``examples/custom_models/periodic_spikes.py`` defines ``periodic_spike_generator`` in one
file (its parameters and Numba kernel ``next_spike``) without touching spikesim;
``spikesim.register_model`` makes it a node model like ``spike_generator``. It sends double
spikes (multiplicity 2) every 20 ms from t = 5 ms to an ``iaf_psc_alpha`` neuron, which
fires after each of them, and straight to a spike recorder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from custom_models.periodic_spikes import PeriodicSpikeGenerator

import spikesim as nest

parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
parser.add_argument("--quick", action="store_true", help="a shorter run")
args, _ = parser.parse_known_args()
t_sim = 100.0 if args.quick else 300.0

nest.register_model(PeriodicSpikeGenerator)
nest.ResetKernel()
train = nest.Create("periodic_spike_generator",
                    params={"first_spike": 5.0, "interval": 20.0, "multiplicity": 2})
neuron = nest.Create("iaf_psc_alpha")
nest.Connect(train, neuron, syn_spec={"weight": 700.0, "delay": 1.5})
sent = nest.Create("spike_recorder")
nest.Connect(train, sent)
fired = nest.Create("spike_recorder")
nest.Connect(neuron, fired)
nest.Simulate(t_sim)

print("generator spikes (ms; a double spike is two events):",
      sent.get("events")["times"].tolist())
print("neuron spikes (ms):", [round(t, 1) for t in fired.get("events")["times"].tolist()])
