"""The Brunel (2000) balanced random network (PyNEST's ``brunel_alpha_nest.py``)
=============================================================================

``NE = 4 NI`` excitatory and inhibitory ``iaf_psc_alpha`` neurons; each neuron receives
``CE = 0.1 NE`` excitatory and ``CI = 0.1 NI`` inhibitory connections (``fixed_indegree``),
all with delay 1.5 ms; inhibitory weights are ``-g`` times the excitatory ones. An external
``poisson_generator`` gives every neuron an independent Poisson train of rate
``eta * nu_th * CE``. The excitatory weight is chosen so that one PSP peaks at ``J = 0.1 mV``.
Prints the mean excitatory and inhibitory firing rates and the build and simulation times.

An ordinary PyNEST script: with ``import nest`` instead of ``import spikesim as nest`` it runs
on NEST 3.10 (the Poisson trains, and so the spikes, differ; the rates agree statistically).

    python examples/brunel_network.py                  # N = 2500 neurons, 1 s
    python examples/brunel_network.py --quick          # N = 500, 200 ms (or SPIKESIM_QUICK=1)
    python examples/brunel_network.py --n 12500 --plot raster.png
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.special import lambertw

import spikesim as nest


def psp_peak_per_pA(tau_m: float, C_m: float, tau_syn: float) -> float:
    """Peak of the PSP (mV) of an alpha current with unit amplitude (1 pA), as in PyNEST."""
    a = tau_m / tau_syn
    b = 1.0 / tau_syn - 1.0 / tau_m
    t_max = 1.0 / b * (-lambertw(-np.exp(-1.0 / a) / a, k=-1).real - 1.0 / a)
    return float(np.exp(1.0) / (tau_syn * C_m * b)
                 * ((np.exp(-t_max / tau_m) - np.exp(-t_max / tau_syn)) / b
                    - t_max * np.exp(-t_max / tau_syn)))


def main() -> None:
    """Build the network, simulate it and print the rates and timings."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", default=bool(os.environ.get("SPIKESIM_QUICK")),
                    help="small network (N = 500) and 200 ms")
    ap.add_argument("--n", type=int, default=None, help="number of neurons (multiple of 5)")
    ap.add_argument("--time", type=float, default=None, help="simulated time in ms")
    ap.add_argument("--seed", type=int, default=1, help="rng_seed")
    ap.add_argument("--plot", metavar="PATH", help="write a raster plot of 50 E neurons")
    args = ap.parse_args()
    n_total = args.n or (500 if args.quick else 2500)
    simtime = args.time or (200.0 if args.quick else 1000.0)

    dt = 0.1           # resolution (ms)
    delay = 1.5        # synaptic delay (ms)
    g = 5.0            # ratio inhibitory / excitatory weight
    eta = 2.0          # external rate relative to threshold rate
    epsilon = 0.1      # connection probability
    NI = n_total // 5
    NE = 4 * NI
    CE = int(epsilon * NE)
    CI = int(epsilon * NI)
    tau_syn = 0.5
    C_m = 250.0
    tau_m = 20.0
    theta = 20.0
    J = 0.1            # PSP amplitude (mV)
    J_ex = J / psp_peak_per_pA(tau_m, C_m, tau_syn)
    J_in = -g * J_ex
    nu_th = theta * C_m / (J_ex * CE * np.exp(1.0) * tau_m * tau_syn)
    p_rate = 1000.0 * eta * nu_th * CE

    nest.verbosity = nest.VerbosityLevel.WARNING
    nest.ResetKernel()
    start_build = time.perf_counter()
    nest.SetKernelStatus({"resolution": dt, "rng_seed": args.seed, "print_time": False,
                          "local_num_threads": 1})
    nest.SetDefaults("iaf_psc_alpha", {
        "C_m": C_m, "tau_m": tau_m, "tau_syn_ex": tau_syn, "tau_syn_in": tau_syn,
        "t_ref": 2.0, "E_L": 0.0, "V_reset": 0.0, "V_m": 0.0, "V_th": theta})
    nodes_ex = nest.Create("iaf_psc_alpha", NE)
    nodes_in = nest.Create("iaf_psc_alpha", NI)
    noise = nest.Create("poisson_generator", params={"rate": p_rate})
    espikes = nest.Create("spike_recorder")
    ispikes = nest.Create("spike_recorder")

    nest.CopyModel("static_synapse", "excitatory", {"weight": J_ex, "delay": delay})
    nest.CopyModel("static_synapse", "inhibitory", {"weight": J_in, "delay": delay})
    nest.Connect(noise, nodes_ex + nodes_in, syn_spec="excitatory")
    nest.Connect(nodes_ex, espikes, syn_spec="excitatory")
    nest.Connect(nodes_in, ispikes, syn_spec="excitatory")
    nest.Connect(nodes_ex, nodes_ex + nodes_in, {"rule": "fixed_indegree", "indegree": CE},
                 "excitatory")
    nest.Connect(nodes_in, nodes_ex + nodes_in, {"rule": "fixed_indegree", "indegree": CI},
                 "inhibitory")
    build_time = time.perf_counter() - start_build

    start_sim = time.perf_counter()
    nest.Simulate(simtime)
    sim_time = time.perf_counter() - start_sim

    rate_ex = espikes.n_events / simtime * 1000.0 / NE
    rate_in = ispikes.n_events / simtime * 1000.0 / NI
    n_syn = nest.num_connections
    print("Brunel network simulation (spikesim)")
    print(f"Number of neurons : {NE + NI} (NE = {NE}, NI = {NI}; CE = {CE}, CI = {CI})")
    print(f"Number of synapses: {n_syn}")
    print(f"       Excitatory : {int(CE * (NE + NI))}")
    print(f"       Inhibitory : {int(CI * (NE + NI))}")
    print(f"Simulated time    : {simtime:g} ms (resolution {dt} ms)")
    print(f"Excitatory rate   : {rate_ex:.2f} Hz")
    print(f"Inhibitory rate   : {rate_in:.2f} Hz")
    print(f"Building time     : {build_time:.2f} s")
    compiled = nest.compilations()
    note = f" (includes compiling {compiled} Numba kernels)" if compiled else ""
    print(f"Simulation time   : {sim_time:.2f} s{note}")

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ev = espikes.events
        first = nodes_ex[0].global_id
        sel = np.asarray(ev["senders"]) < first + 50
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(np.asarray(ev["times"])[sel], np.asarray(ev["senders"])[sel], "k.", ms=2)
        ax.set_xlabel("time (ms)")
        ax.set_ylabel("neuron id")
        ax.set_title(f"Brunel network, N = {NE + NI}: E {rate_ex:.1f} Hz, I {rate_in:.1f} Hz")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        plt.close(fig)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
