"""One neuron with a constant input current (PyNEST's ``one_neuron.py``)
=====================================================================

An ``iaf_psc_alpha`` neuron receives ``I_e = 376 pA``, enough to make it fire regularly; a
voltmeter records its membrane potential. This is an ordinary PyNEST script: replace
``import spikesim as nest`` by ``import nest`` and it runs on NEST 3.10 with the same numbers.

    python examples/one_neuron.py                   # 1 s, prints the firing summary
    python examples/one_neuron.py --quick           # 100 ms (also: SPIKESIM_QUICK=1)
    python examples/one_neuron.py --plot v_m.png    # also draw the voltage trace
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
                    help="simulate 100 ms instead of 1000 ms")
    ap.add_argument("--plot", metavar="PATH", help="write the voltage trace to this image file")
    args = ap.parse_args()
    t_sim = 100.0 if args.quick else 1000.0

    nest.verbosity = nest.VerbosityLevel.WARNING
    nest.ResetKernel()

    neuron = nest.Create("iaf_psc_alpha")
    neuron.I_e = 376.0
    voltmeter = nest.Create("voltmeter")
    spikes = nest.Create("spike_recorder")
    nest.Connect(voltmeter, neuron)
    nest.Connect(neuron, spikes)

    nest.Simulate(t_sim)

    v_m = np.asarray(voltmeter.events["V_m"])
    times = np.asarray(spikes.events["times"])
    print(f"simulated {t_sim:g} ms: {len(times)} spikes "
          f"({len(times) / t_sim * 1000.0:.1f} spikes/s), first at "
          f"{times[0] if len(times) else float('nan'):.1f} ms")
    print(f"V_m between {v_m.min():.2f} and {v_m.max():.2f} mV ({len(v_m)} samples)")

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ax = nest.voltage_trace.from_device(voltmeter)
        ax.figure.savefig(args.plot, dpi=120)
        plt.close(ax.figure)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
