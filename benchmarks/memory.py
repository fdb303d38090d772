"""Memory per synapse of the W2 Brunel network, one simulator per process.

Builds the network of ``w2_brunel.py`` (N neurons, 10 % connectivity or a fixed in-degree,
static synapses), then simulates 1 ms so that the connection tables are in their
steady-state form (spikesim builds its delivery tables at the first ``Simulate``, NEST its
target tables). Printed: the resident set size (RSS) after warm-up (the baseline), after
``Connect``, after the first ``Simulate``, the peak (``ru_maxrss``), and per
neuron→neuron synapse the steady-state bytes ((RSS after Simulate − baseline) / synapses)
and the peak over the baseline as a multiple of the steady state.

    python benchmarks/memory.py --only spikesim            # N = 12 500
    python benchmarks/memory.py --only nest
    python benchmarks/memory.py --only spikesim --n 50000 --indegree 1000
"""

from __future__ import annotations

import argparse
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import simulators
from w2_brunel import build, warm_up


def rss() -> int:
    """Resident set size of this process now (bytes)."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * resource.getpagesize()


def peak() -> int:
    """Peak resident set size of this process so far (bytes)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=["nest", "spikesim"], required=True,
                    help="the simulator to measure (one per process: RSS is per process)")
    ap.add_argument("--n", type=int, default=12500, help="neurons (default 12 500)")
    ap.add_argument("--indegree", type=int, default=None,
                    help="fixed in-degree K instead of 10 %% of the population")
    args = ap.parse_args()
    sim = simulators(args.only)[args.only]
    warm_up(sim)
    base = rss()
    net = build(sim, args.n, indegree=args.indegree)
    connected = rss()
    sim.Simulate(1.0)
    steady = rss()
    top = peak()
    neurons = net["neurons"]
    n_syn = sum(int(sim.GetDefaults(m)["num_connections"])
                for m in ("excitatory", "inhibitory")) - len(neurons)  # less the noise
    gib = 2**30
    print(f"{args.only}: N = {args.n}, {n_syn / 1e6:.2f} M neuron->neuron synapses")
    print(f"  RSS baseline {base / gib:.2f} GiB, after Connect {connected / gib:.2f} GiB, "
          f"after the first Simulate {steady / gib:.2f} GiB, peak {top / gib:.2f} GiB")
    per_syn = (steady - base) / n_syn
    print(f"  steady state: {per_syn:.1f} B per synapse; peak above the baseline "
          f"{(top - base) / gib:.2f} GiB = {(top - base) / max(steady - base, 1):.2f}x the "
          "steady state")


if __name__ == "__main__":
    main()
