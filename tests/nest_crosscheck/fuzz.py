"""Differential fuzzing against live NEST 3.10: random networks (``netgen``) in both simulators.

Usage::

    python tests/nest_crosscheck/fuzz.py --seeds 0:2700 [--shrink] [--out DIR] [--jobs N] [-v]
    python tests/nest_crosscheck/fuzz.py --seeds 17 23 -v

``--seeds`` takes seeds and ranges ``START:STOP`` (STOP excluded). Each seed's network is run
in NEST and in spikesim (the recurrent graph drawn by the seed's donor and copied) and
compared with ``netgen.differences``; an exception in either simulator is a finding too. For
every mismatch the case is written to ``DIR/seedS.json`` and ``DIR/seedS.py`` (see
``shrink.save_case``); with ``--shrink`` it is also reduced to a minimal case with the same
kind of outcome, written to ``DIR/seedS-min.json`` and ``DIR/seedS-min.py``. ``-v`` prints
one line per seed. The exit status is 1 when anything mismatched.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import nest
from netgen import differences, make_graph, random_spec, run_network
from shrink import Graph, Shrunk, Spec, describe, save_case, shrink

import spikesim

nest.verbosity = nest.VerbosityLevel.ERROR
OK = "ok"


@dataclass
class SeedResult:
    """What one seed gave: the kind of outcome, its details, and the (minimal) case."""

    seed: int
    kind: str
    details: list[str]
    seconds: float
    spec: Spec
    graph: Graph | None
    minimal: Shrunk | None = None
    minimal_details: tuple[str, ...] = ()


def parse_seeds(tokens: list[str]) -> list[int]:
    """Seeds from tokens such as ``7`` and ``0:300``."""
    seeds: list[int] = []
    for token in tokens:
        if ":" in token:
            start, stop = token.split(":")
            seeds.extend(range(int(start), int(stop)))
        else:
            seeds.append(int(token))
    return seeds


def _run(sim: Any, spec: Spec, graph: Graph) -> dict[str, Any] | Exception:
    try:
        return run_network(sim, spec, graph)
    except Exception as error:  # a refusal by one simulator only is a mismatch
        return error


def outcome(spec: Spec, graph: Graph) -> tuple[str, list[str]]:
    """Run the case in both simulators: the kind of outcome and what differs.

    The kind is ``ok``, ``differ``, or which simulator raised what (``NEST raised
    BadProperty``, ``spikesim raised ValueError``, both when both did).
    """
    ref, ours = _run(nest, spec, graph), _run(spikesim, spec, graph)
    errors = [(name, r) for name, r in (("NEST", ref), ("spikesim", ours))
              if isinstance(r, Exception)]
    if errors:
        kind = " and ".join(f"{name} raised {type(e).__name__}" for name, e in errors)
        return kind, [f"{name}: {type(e).__name__}: {e}" for name, e in errors]
    diffs = differences(ref, ours)
    return ("differ" if diffs else OK), diffs


def check_seed(seed: int, minimise: bool) -> SeedResult:
    """Compare one seed; shrink it (keeping the kind of outcome) if asked and it mismatched."""
    start = time.perf_counter()
    spec = random_spec(seed)
    donor = nest if spec["donor"] == "nest" else spikesim
    try:
        graph = make_graph(donor, spec)
    except Exception as error:
        kind = f"make_graph on {spec['donor']} raised {type(error).__name__}"
        return SeedResult(seed, kind, [str(error)], time.perf_counter() - start, spec, None)
    kind, details = outcome(spec, graph)
    result = SeedResult(seed, kind, details, time.perf_counter() - start, spec, graph)
    if minimise and kind != OK:
        result.minimal = shrink(spec, graph, lambda s, g: outcome(s, g)[0] == kind)
        result.minimal_details = tuple(outcome(result.minimal.spec, result.minimal.graph)[1])
        result.seconds = time.perf_counter() - start
    return result


def headline(result: SeedResult) -> str:
    """One line about a seed and its outcome."""
    spec = result.spec
    return (f"seed {result.seed}: {result.kind} (rule {spec['conn']['rule']}, "
            f"h {spec['resolution']}, n {spec['n']}, {result.seconds:.2f} s)")


def report(result: SeedResult, out: Path) -> list[str]:
    """Write the case files of a mismatch; the lines to print about it."""
    seed = result.seed
    lines = [headline(result), *("    " + d for d in result.details)]
    if result.graph is None:
        return lines
    save_case(out / f"seed{seed}", result.spec, result.graph, result.details)
    lines.append(f"    case: {out / f'seed{seed}.json'}")
    if result.minimal:
        m = result.minimal
        save_case(out / f"seed{seed}-min", m.spec, m.graph, list(result.minimal_details))
        lines += [f"    minimal ({m.tries} tries, {len(m.steps)} steps): "
                  + describe(m.spec, m.graph),
                  *("      " + d for d in result.minimal_details),
                  f"    minimal case: {out / f'seed{seed}-min.json'}"]
    return lines


def main(argv: list[str] | None = None) -> int:
    """Run the seeds, print progress, the mismatches and a summary."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", nargs="+", required=True, help="seeds and START:STOP ranges")
    ap.add_argument("--shrink", action="store_true", help="reduce each mismatch to a minimal case")
    ap.add_argument("--out", type=Path, default=Path("fuzz-cases"), help="folder for the cases")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per seed")
    options = ap.parse_args(argv)
    seeds = parse_seeds(options.seeds)
    options.out.mkdir(parents=True, exist_ok=True)
    check = functools.partial(check_seed, minimise=options.shrink)
    start = time.perf_counter()
    last_progress = start
    bad: list[SeedResult] = []
    with (ProcessPoolExecutor(options.jobs, mp_context=get_context("spawn"))
          if options.jobs > 1 else contextlib.nullcontext()) as pool:
        results = pool.map(check, seeds) if pool else map(check, seeds)
        for done, result in enumerate(results, 1):
            if result.kind != OK:
                bad.append(result)
                print("\n".join(report(result, options.out)), flush=True)
            elif options.verbose:
                print(headline(result), flush=True)
            now = time.perf_counter()
            if now - last_progress > 30 or done == len(seeds):
                last_progress = now
                print(f"[{done}/{len(seeds)} seeds, {len(bad)} mismatches, "
                      f"{now - start:.0f} s]", flush=True)
    kinds = Counter(r.kind for r in bad)
    print(f"\n{len(seeds)} seeds, {len(bad)} mismatches"
          + "".join(f", {k}: {c}" for k, c in kinds.items())
          + f", {time.perf_counter() - start:.0f} s")
    for r in bad:
        line = f"  seed {r.seed}: {r.kind}"
        if r.minimal:
            line += (f"; minimal: {describe(r.minimal.spec, r.minimal.graph)}; "
                     f"{options.out / f'seed{r.seed}-min.json'}")
        print(line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
