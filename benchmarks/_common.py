"""Shared helpers of the benchmark scripts: both simulators in one process, timing, tables.

NEST 3.10 and spikesim are independent modules, so one process can import both
(``import nest`` and ``import spikesim``) and run the same workload on each. NEST runs
single-threaded (``local_num_threads = 1``) everywhere.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any


def simulators(which: str = "both") -> dict[str, Any]:
    """The simulator modules to benchmark: ``{"nest": nest, "spikesim": spikesim}``.

    ``which`` is "both", "nest" or "spikesim". NEST is skipped (with a note) when it is not
    importable.
    """
    out: dict[str, Any] = {}
    if which in ("both", "nest"):
        try:
            os.environ.setdefault("PYNEST_QUIET", "1")
            import nest

            nest.verbosity = nest.VerbosityLevel.ERROR
            out["nest"] = nest
        except ImportError:
            print("NEST is not importable: pip install 'spikesim[nest]' to compare against it")
    if which in ("both", "spikesim"):
        import spikesim

        spikesim.verbosity = spikesim.VerbosityLevel.ERROR
        out["spikesim"] = spikesim
    return out


def has_synapse_models(sim: Any, *names: str) -> bool:
    """Whether ``sim`` (a simulator module) knows all the given synapse models."""
    return all(name in sim.synapse_models for name in names)


def timed(fn: Callable[[], Any]) -> tuple[float, Any]:
    """Run ``fn``; return (wall seconds, result)."""
    start = time.perf_counter()
    result = fn()
    return time.perf_counter() - start, result


def reset(sim: Any, resolution: float = 0.1, seed: int = 12345, threads: int = 1) -> None:
    """Fresh kernel: resolution, seed, thread count (one unless told)."""
    sim.ResetKernel()
    sim.set(resolution=resolution, rng_seed=seed, local_num_threads=threads)


def ratio(ours: float | None, theirs: float | None) -> str:
    """``ours / theirs`` formatted, or "n/a"."""
    if not ours or not theirs:
        return "n/a"
    return f"{ours / theirs:.1f}x"


def print_table(title: str, header: list[str], rows: list[list[Any]]) -> None:
    """A plain fixed-width table."""
    cells = [[str(c) for c in row] for row in [header, *rows]]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    print(f"\n{title}")
    for k, row in enumerate(cells):
        print("  " + "  ".join(c.rjust(w) if i else c.ljust(w)
                               for i, (c, w) in enumerate(zip(row, widths, strict=True))))
        if k == 0:
            print("  " + "  ".join("-" * w for w in widths))
