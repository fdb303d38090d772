"""A neuron driven by excitatory and inhibitory spike generators
=============================================================

Two ``spike_generator`` nodes fire at given times into one ``iaf_psc_alpha`` neuron: the
excitatory one through a positive weight (routed to ``I_syn_ex``), the inhibitory one through
a negative weight (routed to ``I_syn_in``), with different delays. A multimeter records V_m
and both synaptic currents; a spike recorder the output spikes. An ordinary PyNEST script:
``import nest`` instead of ``import spikesim as nest`` gives the same numbers on NEST 3.10.

    python examples/spike_generator_input.py                 # 400 ms
    python examples/spike_generator_input.py --quick         # 100 ms (also: SPIKESIM_QUICK=1)
    python examples/spike_generator_input.py --plot in.png   # also draw V_m and the currents
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import spikesim as nest


def main() -> None:
    """Build, run, summarise and (if asked) plot."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", default=bool(os.environ.get("SPIKESIM_QUICK")),
                    help="simulate 100 ms instead of 400 ms")
    ap.add_argument("--plot", metavar="PATH", help="write V_m and the currents to this image")
    args = ap.parse_args()
    t_sim = 100.0 if args.quick else 400.0

    nest.verbosity = nest.VerbosityLevel.WARNING
    nest.ResetKernel()
    nest.resolution = 0.1

    neuron = nest.Create("iaf_psc_alpha", params={"I_e": 200.0, "tau_syn_ex": 1.0,
                                                  "tau_syn_in": 3.0})
    # bursts of excitation every 25 ms; inhibition in between, and in the second half also
    # together with the excitation
    exc_times = np.round(np.concatenate([t + np.arange(0.0, 3.0, 0.5)
                                         for t in np.arange(10.0, t_sim, 25.0)]), 1)
    inh_times = np.round(np.concatenate([np.arange(20.0, t_sim, 25.0),
                                         np.arange(t_sim / 2 + 10.0, t_sim, 25.0)]), 1)
    excitatory = nest.Create("spike_generator", params={"spike_times": exc_times})
    inhibitory = nest.Create("spike_generator", params={"spike_times": np.sort(inh_times)})
    nest.Connect(excitatory, neuron, syn_spec={"weight": 450.0, "delay": 1.0})
    nest.Connect(inhibitory, neuron, syn_spec={"weight": -1500.0, "delay": 2.5})

    multimeter = nest.Create("multimeter", params={"interval": 0.1,
                                                   "record_from": ["V_m", "I_syn_ex",
                                                                   "I_syn_in"]})
    spikes = nest.Create("spike_recorder")
    nest.Connect(multimeter, neuron)
    nest.Connect(neuron, spikes)

    nest.Simulate(t_sim)

    ev = multimeter.events
    out = np.asarray(spikes.events["times"])
    print(f"simulated {t_sim:g} ms: {len(exc_times)} excitatory and {len(inh_times)} "
          f"inhibitory input spikes, {len(out)} output spikes at {np.round(out, 1).tolist()}")
    print(f"V_m in [{np.min(ev['V_m']):.2f}, {np.max(ev['V_m']):.2f}] mV, "
          f"peak I_syn_ex {np.max(ev['I_syn_ex']):.1f} pA, "
          f"peak I_syn_in {np.min(ev['I_syn_in']):.1f} pA")

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax_v, ax_i) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
        nest.voltage_trace.from_device(multimeter, ax=ax_v)
        ax_v.plot(out, np.full(len(out), np.max(ev["V_m"]) + 1.0), "k|", label="spikes")
        ax_i.plot(ev["times"], ev["I_syn_ex"], label="I_syn_ex")
        ax_i.plot(ev["times"], ev["I_syn_in"], label="I_syn_in")
        ax_i.set_xlabel("time (ms)")
        ax_i.set_ylabel("current (pA)")
        ax_i.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        plt.close(fig)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
