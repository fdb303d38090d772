"""Run every benchmark (W1 closed loop, W2 Brunel, W1 plastic and W3 when available, JIT cost)
and print one summary table with the spikesim / NEST ratios.

    python benchmarks/run_all.py            # full: 2000 W1 steps, W2 at N = 2500 and 12500
    python benchmarks/run_all.py --small    # W2/W3 at N = 2500 only, 500 W1 steps
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import jit_compile
import w1_closed_loop
import w2_brunel
import w3_brunel_stdp
from _common import print_table, ratio

TARGETS = {"W1": 25.0, "W1 plastic": 25.0, "W2": 2.0, "W3": 2.0}


def main() -> None:
    """Run everything; print the summary."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--small", action="store_true", help="quicker: N = 2500, 500 W1 steps")
    ap.add_argument("--steps", type=int, default=None, help="W1 control steps")
    ap.add_argument("--no-jit", action="store_true", help="skip the JIT measurement")
    args = ap.parse_args()
    steps = args.steps or (500 if args.small else 2000)
    sizes = [2500] if args.small else [2500, 12500]

    summary: list[list[Any]] = []
    print("=== W1 closed loop ===")
    for row in w1_closed_loop.run(steps):
        name = "W1" if row["synapses"] == "static" else "W1 plastic"
        summary.append([f"{name} ({row['mode']})", "control steps/s",
                        f"{row.get('nest', 0):.1f}", f"{row.get('spikesim', 0):.1f}",
                        ratio(row.get("spikesim"), row.get("nest")), f">= {TARGETS[name]:g}x"])
    print("\n=== W2 Brunel ===")
    for row in w2_brunel.run(sizes):
        summary.append(_brunel_row("W2", row))
    print("\n=== W3 Brunel with E->E stdp_synapse ===")
    w3 = w3_brunel_stdp.run(sizes)
    for row in w3:
        summary.append(_brunel_row("W3", row))
    if not w3:
        summary.append(["W3", "-", "-", "-", "not available yet", ""])
    if not args.no_jit:
        print("\n=== spikesim first-call JIT ===")
        jit = jit_compile.run()
        summary.append(["JIT, tiny simulation", "first Simulate s (cold / warm cache)", "-",
                        f"{jit['cold']['first_simulate_s']:.1f} / "
                        f"{jit['warm']['first_simulate_s']:.2f}", "", ""])
    print_table("Summary (NEST 3.10 single-threaded vs spikesim, same process)",
                ["workload", "unit", "NEST 3.10", "spikesim", "spikesim/NEST", "target"],
                summary)


def _brunel_row(label: str, row: dict[str, Any]) -> list[Any]:
    nest_r, ours = row.get("nest"), row.get("spikesim")
    return [f"{label} N={row['n']}", "M synaptic events/s",
            f"{nest_r['events_per_s'] / 1e6:.1f}" if nest_r else "-",
            f"{ours['events_per_s'] / 1e6:.1f}" if ours else "-",
            ratio(ours and ours["events_per_s"], nest_r and nest_r["events_per_s"]),
            f">= {TARGETS[label]:g}x"]


if __name__ == "__main__":
    main()
