"""Run NEST 3.10's own ``pynest/examples`` unchanged, under NEST and under spikesim.

The examples that use only spikesim's models are run twice from a NEST source checkout:
``python EXAMPLE`` (the real NEST) and ``python -m spikesim run EXAMPLE`` (``import nest``
gives spikesim), with matplotlib's Agg backend. The script prints, per example, whether
both finished and the lines each printed that hold numbers (rates, spike counts, times), so
they can be read side by side; it writes them to ``OUT/examples.md``. Poisson noise makes the
rates of noisy examples differ within their statistical spread: spikesim's random streams
are its own.

Usage::

    python tests/nest_suite/examples.py --nest-source /tmp/nest-simulator --out out/examples
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

EXAMPLES = ("one_neuron", "one_neuron_with_noise", "twoneurons", "testiaf", "balancedneuron",
            "repeated_stimulation", "CampbellSiegert", "plot_weight_matrices",
            "brunel_alpha_nest")
_NUMBER = re.compile(r"\d")


def extract(source: Path, tag: str, dest: Path) -> list[Path]:
    """The example files at ``tag`` of a NEST checkout (a git folder or a work tree)."""
    dest.mkdir(parents=True, exist_ok=True)
    git_dir = source / ".git" if (source / ".git").exists() else source
    files = []
    for name in EXAMPLES:
        path = dest / f"{name}.py"
        if (source / "pynest" / "examples" / path.name).exists():
            path.write_text((source / "pynest" / "examples" / path.name).read_text())
        else:
            text = subprocess.run(["git", f"--git-dir={git_dir}", "show",
                                   f"{tag}:pynest/examples/{path.name}"], capture_output=True,
                                  text=True, check=True).stdout
            path.write_text(text)
        files.append(path)
    return files


def run(example: Path, spikesim: bool, timeout: int) -> tuple[bool, float, list[str]]:
    """Run one example; return (finished, wall seconds, its printed lines with numbers)."""
    command = [sys.executable, *(["-m", "spikesim", "run"] if spikesim else []), example.name]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    t0 = time.perf_counter()
    try:
        done = subprocess.run(command, cwd=example.parent, capture_output=True, text=True,
                              timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return False, time.perf_counter() - t0, ["(timed out)"]
    lines = [line.strip() for line in done.stdout.splitlines()
             if _NUMBER.search(line) and not line.startswith(("[INFO]", "[spikesim]"))
             and "NEST" not in line and not line.startswith(("Version:", "Built"))]
    if done.returncode:
        lines.append(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "")
    return done.returncode == 0, time.perf_counter() - t0, lines[-8:]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nest-source", type=Path, required=True, help="NEST source checkout")
    ap.add_argument("--tag", default="v3.10", help="git tag of the examples (default v3.10)")
    ap.add_argument("--out", type=Path, default=Path("out/examples"), help="output folder")
    ap.add_argument("--timeout", type=int, default=900, help="seconds per run")
    args = ap.parse_args(argv)
    report = ["# NEST 3.10's pynest examples under NEST and under spikesim", ""]
    finished = 0
    for example in extract(args.nest_source, args.tag, args.out):
        results = {who: run(example, who == "spikesim", args.timeout)
                   for who in ("NEST", "spikesim")}
        finished += results["spikesim"][0]
        report += [f"## {example.stem}", ""]
        for who, (ok, wall, lines) in results.items():
            report.append(f"- {who}: {'finished' if ok else 'FAILED'} in {wall:.1f} s")
            report += [f"    {line}" for line in lines]
        report.append("")
        print(f"{example.stem}: " + ", ".join(f"{who} {'ok' if r[0] else 'FAILED'}"
                                              for who, r in results.items()), flush=True)
    report.insert(1, f"{finished} of {len(EXAMPLES)} run unchanged under spikesim.")
    (args.out / "examples.md").write_text("\n".join(report) + "\n")
    print("\n".join(report))
    return 0 if finished == len(EXAMPLES) else 1


if __name__ == "__main__":
    sys.exit(main())
