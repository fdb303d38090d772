"""W3: the Brunel network with E->E ``stdp_synapse``, NEST 3.10 vs spikesim (issue 3).

The network of ``w2_brunel.py`` with every E->E connection an ``stdp_synapse`` (pair-based,
multiplicative: ``alpha`` 1, ``lambda`` 0.01, ``mu_plus`` = ``mu_minus`` = 1,
``Wmax`` = 2 J_ex, initial weight J_ex, delay 1.5 ms); E->I and I->* stay static. Same
measurements as W2 (build, simulate, delivered synaptic events/s). Runs only when spikesim's
``synapse_models`` contains ``stdp_synapse``; otherwise prints "not available yet".

    python benchmarks/w3_brunel_stdp.py              # N = 12500 (NEST takes minutes)
    python benchmarks/w3_brunel_stdp.py --n 2500
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import w2_brunel
from _common import has_synapse_models, simulators


def stdp_params() -> dict[str, Any]:
    """CopyModel parameters of the plastic E->E synapse (weights relative to J_ex)."""
    j_ex = w2_brunel.J / w2_brunel.psp_peak_per_pA(w2_brunel.TAU_M, w2_brunel.C_M,
                                                   w2_brunel.TAU_SYN)
    return {"alpha": 1.0, "lambda": 0.01, "mu_plus": 1.0, "mu_minus": 1.0, "tau_plus": 20.0,
            "Wmax": 2.0 * j_ex}


def run(sizes: list[int], t_sim: float = 1000.0, which: str = "both") -> list[dict[str, Any]]:
    """Run W3 if spikesim has stdp_synapse; else print "not available yet" and return []."""
    spikesim = simulators("spikesim")["spikesim"]
    if not has_synapse_models(spikesim, "stdp_synapse"):
        print("W3 Brunel with E->E stdp_synapse: not available yet")
        return []
    return w2_brunel.run(sizes, t_sim, which, ee_synapse=("stdp_synapse", stdp_params()),
                         label="W3")


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="*", default=[12500],
                    help="network sizes (neurons) to run (default 12500)")
    ap.add_argument("--time", type=float, default=1000.0, help="simulated time (ms)")
    ap.add_argument("--only", choices=["both", "nest", "spikesim"], default="both",
                    help="which simulators to time (default both)")
    args = ap.parse_args()
    run(args.n, args.time, args.only)


if __name__ == "__main__":
    main()
