"""Run one seed's random network in NEST and spikesim and print what differs.

Usage: ``python tests/nest_crosscheck/netgen_compare.py SEED [SEED ...]`` (needs NEST 3.10).
"""

from __future__ import annotations

import json
import sys
import time

import nest
from netgen import random_spec
from test_random_networks import crosscheck

nest.verbosity = nest.VerbosityLevel.ERROR


def main(argv: list[str]) -> int:
    """Compare the given seeds; print the spec of each failing one."""
    failing = 0
    for arg in argv:
        seed = int(arg)
        start = time.perf_counter()
        ref, ours, diffs = crosscheck(seed)
        spec = random_spec(seed)
        took = time.perf_counter() - start
        print(f"seed {seed}: rule {spec['conn']['rule']}, h {spec['resolution']}, n {spec['n']}, "
              f"{len(ref['spikes'])} spikes (NEST) / {len(ours['spikes'])} (spikesim), "
              f"min_delay {ref['kernel']['min_delay']}, {took:.2f} s: "
              + ("OK" if not diffs else "DIFFERENT"))
        for line in diffs:
            print("   ", line)
        if diffs:
            failing += 1
            if "-v" in sys.argv:
                print(json.dumps(spec, indent=1))
    return 1 if failing else 0


if __name__ == "__main__":
    sys.exit(main([a for a in sys.argv[1:] if a != "-v"]))
