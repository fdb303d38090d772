"""First-call JIT cost of spikesim: a tiny simulation in fresh processes, cold vs warm cache.

Each measurement starts a new Python process that imports spikesim, builds a small network
(iaf_psc_alpha, poisson_generator, parrot_neuron, spike_generator, dc_generator,
spike_recorder, multimeter, static synapses) and simulates 20 ms twice. Reported per
process: the import time, the first ``Simulate`` (compilation or cache load + run) and the
second ``Simulate`` (run only).

* cold: ``NUMBA_CACHE_DIR`` points at an empty folder, so Numba compiles everything;
* warm: a second process with the same folder loads the cached machine code.

    python benchmarks/jit_compile.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from typing import Any

CHILD = r"""
import json, time
t0 = time.perf_counter()
import spikesim as nest
t1 = time.perf_counter()
nest.verbosity = nest.VerbosityLevel.ERROR
nest.ResetKernel()
nest.set(resolution=0.1, rng_seed=3)
n = nest.Create("iaf_psc_alpha", 10, params={"I_e": 300.0})
pg = nest.Create("poisson_generator", params={"rate": 5000.0})
parrots = nest.Create("parrot_neuron", 5)
sg = nest.Create("spike_generator", params={"spike_times": [1.0, 2.0, 3.0]})
dc = nest.Create("dc_generator", params={"amplitude": 100.0})
sr = nest.Create("spike_recorder")
mm = nest.Create("multimeter", params={"record_from": ["V_m", "I_syn_ex"]})
nest.Connect(pg, parrots)
nest.Connect(parrots, n, syn_spec={"weight": 50.0, "delay": 1.5})
nest.Connect(sg + dc, n)
nest.Connect(n, n, {"rule": "fixed_indegree", "indegree": 3}, {"weight": -20.0})
nest.Connect(n + parrots, sr)
nest.Connect(mm, n)
t2 = time.perf_counter()
nest.Simulate(20.0)
t3 = time.perf_counter()
nest.Simulate(20.0)
t4 = time.perf_counter()
print("RESULT" + json.dumps({"import_s": t1 - t0, "first_simulate_s": t3 - t2,
                             "second_simulate_s": t4 - t3, "n_events": int(sr.n_events)}))
"""


def child(cache_dir: str) -> dict[str, Any]:
    """Run the tiny simulation in a fresh process using ``cache_dir``; its timings."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True,
                         check=True, timeout=900)
    wall = time.perf_counter() - start
    line = next(x for x in out.stdout.splitlines() if x.startswith("RESULT"))
    return {**json.loads(line[len("RESULT"):]), "process_s": wall}


def run() -> dict[str, dict[str, Any]]:
    """Cold and warm measurements; prints them and returns them."""
    with tempfile.TemporaryDirectory(prefix="spikesim-numba-") as cache:
        cold = child(cache)
        warm = child(cache)
    print("\nFirst-call JIT (tiny simulation in a fresh process)")
    for name, r in (("cold cache", cold), ("warm cache", warm)):
        print(f"  {name}: import {r['import_s']:.2f} s, first Simulate "
              f"{r['first_simulate_s']:.2f} s, second Simulate "
              f"{r['second_simulate_s'] * 1000:.1f} ms, whole process {r['process_s']:.2f} s")
    compile_s = cold["first_simulate_s"] + cold["import_s"] - warm["first_simulate_s"] \
        - warm["import_s"]
    print(f"  compile time (cold - warm, import + first Simulate): {compile_s:.2f} s")
    return {"cold": cold, "warm": warm}


if __name__ == "__main__":
    run()
