"""Table 5.1 of the thesis, reproduced over seeds: ``python -m robotics table --seeds 5``.

Each (preset, seed) pair is one independent train + test job in its own process (spikesim
has one kernel per process), run on all cores as a sweep (:mod:`robotics.experiments.sweep`,
the same runs as ``python -m robotics sweep sweeps/table51.toml``); its run folder is
``OUT/<preset>/seed<k>/``. A run whose ``metrics.json`` already holds a test section is not
run again and an unfinished one resumes from its checkpoint, so an interrupted table
resumes; ``--report`` writes the table from the finished runs without running anything.
The table (``OUT/table51.md``) gives, per row, the median over seeds with the range
(min–max) in brackets, next to the thesis's numbers.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robotics.experiments.config import PRESETS, parse_overrides, preset_config
from robotics.experiments.sweep import RunSpec, run_specs

__all__ = ["THESIS_TABLE_5_1", "format_table", "median_range", "run_table", "table_specs"]

#: The thesis's Table 5.1 and chapter 5: e and "MSE" (m), the learning milestones.
THESIS_TABLE_5_1: dict[str, dict[str, Any]] = {
    "s1_height": {"label": "S1 height (4×4)", "e": 0.023, "rms": 0.036,
                  "learning": "lap at episode 7, stable after ~12 000 steps"},
    "s1_grid": {"label": "S1 grid (4×8)", "e": 0.069, "rms": 0.083,
                "learning": "lap at episode 10, stable from episode 14, ~40 000 steps"},
    "s1_fcn_grid": {"label": "S1 FCN Grid (8×8)", "e": 0.025, "rms": 0.036,
                    "learning": "stable from ~6 000 steps, episode 18"},
    "s1_fcn_laplacian": {"label": "S1 FCN Laplacian (8×8)", "e": 0.031, "rms": 0.041,
                         "learning": "stable from ~10 000 steps, episode 24"},
    "s1_right_lane": {"label": "S1 right lane (FCN Grid)", "e": 0.016, "rms": 0.025,
                      "learning": "stable from ~12 000 steps, episode 11"},
    "s2_fcn_grid": {"label": "S2 figure eight (FCN Grid)", "e": 0.042, "rms": 0.052,
                    "learning": "stable from ~8 000 steps, episode 16"},
    "s3_fcn_grid": {"label": "S3 square (FCN Grid)", "e": 0.016, "rms": 0.019,
                    "learning": "stable from ~8 000 steps, episode 13"},
}


def table_specs(rows: Sequence[str], steps: int | None = None,
                overrides: Sequence[str] = ()) -> list[RunSpec]:
    """The sweep configurations of the table's rows: each row's preset, ``steps`` and the
    ``--set`` overrides."""
    values = parse_overrides(list(overrides))
    return [RunSpec(name=name, preset=name, steps=steps, values=values) for name in rows]


def run_table(out: Path, *, seeds: int = 5, rows: Sequence[str] | None = None,
              steps: int | None = None, jobs: int | None = None,
              overrides: Sequence[str] = (), report_only: bool = False) -> Path:
    """Run every (row, seed) job on ``jobs`` processes and write ``OUT/table51.md``.

    The jobs are a sweep (:func:`robotics.experiments.sweep.run_specs`): seed by seed, so a
    table stopped early still has every row; finished runs are skipped, a failed one is
    retried once. With ``report_only`` nothing is run: the table is made from the finished
    runs (those with a test section) already in ``OUT``.
    """
    rows = list(rows or PRESETS)
    for name in rows:
        preset_config(name)  # a clear error for an unknown name, before any work
    if seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {seeds}")
    out.mkdir(parents=True, exist_ok=True)
    # the table lists the rows in the thesis's order
    results: dict[str, list[dict[str, Any]]] = {name: [] for name in PRESETS if name in rows}
    if report_only:
        for name in results:
            for path in sorted((out / name).glob("seed*/metrics.json")):
                metrics = json.loads(path.read_text())
                if metrics.get("test"):
                    results[name].append(metrics)
    else:
        print(f"Table 5.1: {len(rows)} rows × {seeds} seeds = {len(rows) * seeds} runs -> "
              f"{out}", flush=True)
        jobs_done = run_specs(out, table_specs(rows, steps, overrides), range(seeds), jobs=jobs)
        for job in sorted(jobs_done, key=lambda job: job.seed):
            if job.status == "done":
                results[job.spec.name].append(job.metrics)
    table = format_table(results)
    path = out / "table51.md"
    path.write_text(table)
    (out / "table51.json").write_text(json.dumps(results, indent=1))
    print(table)
    return path


def median_range(values: list[float | None], fmt: str, *, need_majority: bool = True) -> str:
    """Median [min–max] of the non-null values, with (k/N) when some are null; '—' when
    most are null (``need_majority``) or all are."""
    present = [v for v in values if v is not None and math.isfinite(v)]
    if not present or (need_majority and len(present) * 2 <= len(values)):
        return f"— ({len(present)}/{len(values)})"
    text = format(statistics.median(present), fmt)
    if len(present) > 1:
        text += f" [{format(min(present), fmt)}–{format(max(present), fmt)}]"
    if len(present) < len(values):
        text += f" ({len(present)}/{len(values)})"
    return text


def _or_dash(value: Any) -> str:
    return "—" if value is None else str(value)


def format_table(results: dict[str, list[dict[str, Any]]]) -> str:
    """The Markdown table of :func:`run_table` from each row's list of metrics."""
    lines = [
        "# Table 5.1, R-STDP rows: median [min–max] over seeds",
        "",
        "| run | seeds | e (m) | thesis e | RMS (m) | thesis \"MSE\" | first lap (step) | "
        "stable from (step) | episodes | test laps done | thesis learning |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, runs in results.items():
        thesis = THESIS_TABLE_5_1.get(name, {"label": name, "e": None, "rms": None,
                                             "learning": ""})
        e = [r["test"]["mean_abs_error_m"] for r in runs]
        rms = [r["test"]["rms_error_m"] for r in runs]
        first = [r["train"]["first_lap_step"] for r in runs]
        stable = [r["train"]["stable_step"] for r in runs]
        episodes = [r["train"]["episodes"] for r in runs]
        laps = sum(bool(r["test"]["lap_completed"]) for r in runs)
        lines.append(
            f"| {thesis['label']} | {len(runs)} | {median_range(e, '.3f')} | "
            f"{_or_dash(thesis['e'])} | {median_range(rms, '.3f')} | {_or_dash(thesis['rms'])} | "
            f"{median_range(first, '.0f')} | "
            f"{median_range(stable, '.0f')} | {median_range(episodes, '.0f')} | "
            f"{laps}/{len(runs)} | {thesis['learning']} |")
    lines += [
        "",
        "e is the mean |d| over one test lap per driving direction with plasticity frozen, "
        "RMS the root mean square of d (the thesis's \"MSE\" column); a step is 50 ms. "
        "(k/N) counts the seeds that reached a milestone. \"Stable from\" is the step after "
        "which no training episode left the lane.",
        "",
        "Our runs are stepped synchronously and seeded: the network, the sensor and the "
        "robot advance in lock step, so every run repeats exactly. The thesis's runs were "
        "paced by a wall clock (V-REP/ROS with NEST), where late or dropped messages add "
        "noise to the state and the timing; its numbers are single runs.",
        "",
    ]
    return "\n".join(lines)
