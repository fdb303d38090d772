"""
A train generator defined outside spikesim
==========================================

``examples/custom_models/sinusoidal_trains.py`` defines ``sine_poisson_generator`` in one
file (its parameters and the Numba kernel ``draw``) without touching spikesim;
``spikesim.register_model`` makes it a node model like ``poisson_generator``. Each of 50
parrot neurons gets its own Poisson train at 40 ± 40 Hz, modulated at 5 Hz; the script
prints the rate of all trains together in eight phase bins of the modulation (the expected
rate of each bin beside it).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from custom_models.sinusoidal_trains import SinePoissonGenerator

import spikesim as nest

parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
parser.add_argument("--quick", action="store_true", help="a shorter run")
args, _ = parser.parse_known_args()
t_sim = 1000.0 if args.quick else 4000.0
rate, amplitude, frequency, n_targets = 40.0, 40.0, 5.0, 50

nest.register_model(SinePoissonGenerator)
nest.ResetKernel()
nest.rng_seed = 12
trains = nest.Create("sine_poisson_generator", params={
    "rate": rate, "amplitude": amplitude, "frequency": frequency})
parrots = nest.Create("parrot_neuron", n_targets)
nest.Connect(trains, parrots)
spikes = nest.Create("spike_recorder")
nest.Connect(parrots, spikes)
nest.Simulate(t_sim)

# an event drawn in the step from t to t + h (at the rate at t) reaches its parrot after the
# delay (1 ms) and is repeated at the end of that step: the parrot spikes at t + 1 ms + h
times = spikes.get("events")["times"] - (1.0 + nest.resolution)
bins = 8
phase = (times * 1e-3 * frequency) % 1.0
counts = np.bincount((phase * bins).astype(int), minlength=bins)
seconds_per_bin = t_sim * 1e-3 / bins
print(f"{len(times)} spikes of {n_targets} trains in {t_sim:.0f} ms")
print("phase bin   measured (Hz)   expected (Hz)")
for b in range(bins):
    # mean of rate + amplitude·sin over the bin
    lo, hi = 2 * math.pi * b / bins, 2 * math.pi * (b + 1) / bins
    expected = rate + amplitude * (math.cos(lo) - math.cos(hi)) / (hi - lo)
    measured = counts[b] / (n_targets * seconds_per_bin)
    print(f"{b:9d}   {measured:13.1f}   {expected:13.1f}")
