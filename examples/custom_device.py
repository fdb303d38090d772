"""
A current generator defined outside spikesim
============================================

``examples/custom_models/ramp_current.py`` defines ``ramp_current_generator`` in one file
(its parameters and Numba kernels) without touching spikesim; ``spikesim.register_model``
makes it a node model like ``dc_generator``. Its current rises from 0 by 5 pA per ms from
t = 20 ms on: the ``iaf_psc_alpha`` it drives starts firing once the current passes its
rheobase (375 pA: (V_th − E_L)·C_m/τ_m) and then fires faster and faster.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from custom_models.ramp_current import RampCurrentGenerator

import spikesim as nest

parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
parser.add_argument("--quick", action="store_true", help="a shorter run")
args, _ = parser.parse_known_args()
t_sim = 150.0 if args.quick else 300.0

nest.register_model(RampCurrentGenerator)
nest.ResetKernel()
ramp = nest.Create("ramp_current_generator", params={"slope": 5.0, "start": 20.0})
neuron = nest.Create("iaf_psc_alpha")
nest.Connect(ramp, neuron)
spikes = nest.Create("spike_recorder")
nest.Connect(neuron, spikes)
mm = nest.Create("multimeter", params={"record_from": ["I"], "interval": 10.0})
nest.Connect(mm, ramp)
nest.Simulate(t_sim)

times = spikes.get("events")["times"]
events = mm.get("events")
print("current (pA) every 10 ms:", np.round(events["I"], 1).tolist())
print(f"{len(times)} spikes; first at {times[0]:.1f} ms" if len(times) else "no spikes")
if len(times) > 2:
    print(f"interspike intervals first -> last: {times[1] - times[0]:.1f} -> "
          f"{times[-1] - times[-2]:.1f} ms")
