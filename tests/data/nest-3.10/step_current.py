"""NEST 3.10 reference for ``step_current_generator``: two generators (one with off-grid
times) drive three iaf_psc_alpha neurons; the lists of both are set again at t = 25 ms with
changes before and after that time; the run then goes on in two parts. Writes
``step_current_generator.json``: per sender, V_m and I at every step, and the spikes.

    python step_current.py            # with NEST 3.10 installed
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np


def run(nest: Any) -> dict[str, Any]:
    """The scenario on ``nest`` (PyNEST or spikesim); events grouped by sender."""
    nest.ResetKernel()
    nest.resolution = 0.1
    g = nest.Create("step_current_generator", params={
        "amplitude_times": [5.0, 12.3, 20.0, 40.0],
        "amplitude_values": [300.0, 500.0, -100.0, 450.0], "start": 2.0, "stop": 60.0})
    g2 = nest.Create("step_current_generator", params={
        "amplitude_times": [0.05, 3.0], "amplitude_values": [200.0, 420.0],
        "allow_offgrid_times": True})
    n = nest.Create("iaf_psc_alpha", 3)
    nest.Connect(g, n[0], syn_spec={"weight": 1.5, "delay": 1.0})
    nest.Connect(g, n[1], syn_spec={"weight": 1.0, "delay": 2.3})
    nest.Connect(g2, n[2])
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    nest.Connect(mm, n)
    mm_i = nest.Create("multimeter", params={"record_from": ["I"], "interval": 0.1})
    nest.Connect(mm_i, g + g2)
    spikes = nest.Create("spike_recorder")
    nest.Connect(n, spikes)
    nest.Simulate(25.0)
    # changes at or before now (10 ms, and 25 ms itself) are never applied
    g.set(amplitude_times=[10.0, 25.0, 30.0, 45.5], amplitude_values=[900.0, 800.0, 350.0, 0.0])
    g2.set(amplitude_times=[26.0], amplitude_values=[100.0])
    nest.Simulate(13.3)
    nest.Simulate(31.7)
    out: dict[str, Any] = {"amplitude_times": [list(map(float, g.get("amplitude_times"))),
                                               list(map(float, g2.get("amplitude_times")))]}
    for name, rec, key in (("V_m", mm, "V_m"), ("I", mm_i, "I")):
        e = rec.get("events")
        senders = np.asarray(e["senders"])
        out[name] = {str(s): {"times": np.asarray(e["times"])[senders == s].tolist(),
                              "values": np.asarray(e[key])[senders == s].tolist()}
                     for s in sorted(set(senders.tolist()))}
    e = spikes.get("events")
    out["spikes"] = {"senders": np.asarray(e["senders"]).tolist(),
                     "times": np.asarray(e["times"]).tolist()}
    return out


if __name__ == "__main__":
    import nest as pynest

    pynest.verbosity = pynest.VerbosityLevel.ERROR
    data = {"nest_version": pynest.__version__, **run(pynest)}
    path = Path(__file__).with_name("step_current_generator.json")
    path.write_text(json.dumps(data) + "\n")
    print(f"wrote {path}", file=sys.stderr)
