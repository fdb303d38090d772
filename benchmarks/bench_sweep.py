"""Throughput of the local sweep runner: N independent runs on N processes against one run.

    python benchmarks/bench_sweep.py                 # N = all cores, the s1_height preset
    python benchmarks/bench_sweep.py --jobs 2 --steps 20000 --preset s1_height

First one run alone (``--jobs 1``), then N copies of the same run (same configuration and
seed, so the same work) on N processes, each a whole train + test job as ``python -m
robotics sweep`` runs it (process start, kernel cache load, training, test laps, figures).
Throughput is runs per hour; the scaling is ``N · T1 / TN`` (N when perfect; we aim at
≥ 0.9·N). The machine's own scaling is measured beside it (N processes of a pure-Python
loop): on a shared virtual machine it can be far below N, and no runner can beat it. Run it
on an otherwise idle machine: another load shares the cores and lowers both figures.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robotics.experiments.sweep import RunSpec, run_specs

_SPIN = ("import time\nt = time.perf_counter()\nx = 0\nfor i in range(20_000_000):\n"
         "    x += i\nprint(time.perf_counter() - t)")


def machine_scaling(n: int) -> float:
    """The machine's own N-process scaling: a pure-Python loop alone and N at once."""
    def spin(k: int) -> float:
        procs = [subprocess.Popen([sys.executable, "-c", _SPIN], stdout=subprocess.PIPE,
                                  text=True) for _ in range(k)]
        return max(float(p.communicate()[0]) for p in procs)

    return n * spin(1) / spin(n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="N (default: cores)")
    ap.add_argument("--steps", type=int, default=20_000, help="training steps of every run")
    ap.add_argument("--preset", default="s1_height", help="the R-STDP preset of every run")
    args = ap.parse_args()
    copies = [RunSpec(name=f"copy{i}", preset=args.preset, steps=args.steps)
              for i in range(args.jobs)]
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        # warm the kernel cache for this source tree, so neither measurement compiles
        run_specs(Path(tmp) / "warm", [RunSpec(name="warm", preset=args.preset, steps=20,
                                               values={"test_episode_steps": 20})], [0],
                  jobs=1, echo=lambda _: None)
        t0 = time.perf_counter()
        [one] = run_specs(Path(tmp) / "one", copies[:1], [0], jobs=1, echo=lambda _: None)
        t_one = time.perf_counter() - t0
        t0 = time.perf_counter()
        many = run_specs(Path(tmp) / "many", copies, [0], jobs=args.jobs, echo=lambda _: None)
        t_many = time.perf_counter() - t0
    if one.status != "done" or any(r.status != "done" for r in many):
        raise SystemExit("a run failed; see the logs")
    scaling = args.jobs * t_one / t_many
    machine = machine_scaling(args.jobs)
    print(f"{args.preset}, {args.steps} training steps + test laps per run")
    print(f"1 run on 1 process:      {t_one:7.1f} s  ({3600 / t_one:6.1f} runs/h)")
    print(f"{args.jobs} runs on {args.jobs} processes: {t_many:7.1f} s  "
          f"({3600 * args.jobs / t_many:6.1f} runs/h)")
    print(f"scaling N·T1/TN = {scaling:.2f} of {args.jobs} ({scaling / args.jobs:.0%}); per "
          f"job: {', '.join(f'{r.wall_s:.1f} s' for r in many)}")
    print(f"the machine's own scaling (a pure-Python loop in {args.jobs} processes, measured "
          f"right after): {machine:.2f} of {args.jobs}; the runner reaches "
          f"{scaling / machine:.0%} of it")


if __name__ == "__main__":
    main()
