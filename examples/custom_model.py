"""
A neuron model defined outside spikesim
=======================================

``examples/custom_models/adaptive_threshold.py`` defines ``lif_adaptive_threshold`` in one
file (its parameters, state and Numba kernels) without touching spikesim;
``spikesim.register_model`` makes it a node model like any built-in one. Driven by Poisson
input next to an ``iaf_psc_delta`` with the same membrane, its threshold climbs with every
spike, so its interspike intervals grow while the plain neuron fires regularly.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from custom_models.adaptive_threshold import LifAdaptiveThreshold

import spikesim as nest

parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
parser.add_argument("--quick", action="store_true", help="a shorter run")
parser.add_argument("--plot", metavar="PATH", help="save a figure of V_m and theta")
args, _ = parser.parse_known_args()
t_sim = 300.0 if args.quick else 1000.0

nest.register_model(LifAdaptiveThreshold)
nest.ResetKernel()
nest.rng_seed = 12
adaptive = nest.Create("lif_adaptive_threshold", params={"tau_theta": 200.0})
plain = nest.Create("iaf_psc_delta", params={"E_L": 0.0, "V_reset": 0.0, "V_th": 15.0,
                                             "V_m": 0.0, "t_ref": 0.0})
noise = nest.Create("poisson_generator", params={"rate": 20000.0})
nest.Connect(noise, adaptive + plain, syn_spec={"weight": 0.1})
spikes = nest.Create("spike_recorder")
nest.Connect(adaptive + plain, spikes)
mm = nest.Create("multimeter", params={"record_from": ["V_m", "theta"], "interval": 1.0})
nest.Connect(mm, adaptive)
nest.Simulate(t_sim)

ev = spikes.get("events")
for node, name in ((adaptive, "lif_adaptive_threshold"), (plain, "iaf_psc_delta")):
    times = np.sort(ev["times"][ev["senders"] == node.global_id])
    isi = np.diff(times)
    first_last = f"{isi[0]:.1f} -> {isi[-1]:.1f} ms" if len(isi) > 1 else "n/a"
    print(f"{name}: {len(times)} spikes, interspike interval first -> last: {first_last}")
theta = mm.get("events")["theta"]
print(f"threshold excess theta at the end: {theta[-1]:.2f} mV")

if args.plot:
    import matplotlib.pyplot as plt

    events = mm.get("events")
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(events["times"], events["V_m"], label="V_m")
    ax.plot(events["times"], 15.0 + events["theta"], label="threshold")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("mV")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.plot)
