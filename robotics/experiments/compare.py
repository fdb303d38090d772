"""R-STDP against DQN on scenario 1, over seeds: ``python -m robotics compare --seeds N``.

The thesis's first claim is that R-STDP learns lane keeping far more efficiently than deep
Q-learning. This command runs both on scenario 1 (R-STDP with the height band and with FCN
Grid, the DQN with the ``thesis`` preset and optionally ``original``), each (row, seed) an
independent train + test job in its own process, run folders ``OUT/<row>/seed<k>/`` (the
R-STDP rows have the same layout as ``python -m robotics table``, so ``--out`` may point at
a table's folder and its finished runs are reused). It writes ``OUT/compare.md`` and
``OUT/compare.png``.

The controllers step at different rates (R-STDP every 50 ms, the DQN every 0.5 s), so the
milestones are compared in *environment time*: simulated seconds of driving. Cost per
decision is given three ways: wall time of a training step (sensor, perception, controller
and learning), the controller's own wall time per decision (``RSTDPNetwork.step`` with
plasticity frozen, ``DQN.predict``), and its work: synaptic events for the SNN (the expected
Poisson → parrot and parrot → motor deliveries of the decision's rates; motor spikes only
reach the two recorders) against the multiply-accumulates of the Q network's forward pass.
"""

from __future__ import annotations

import itertools
import json
import math
import statistics
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robotics._extras import needs_extra
from robotics.experiments.dqn_config import DQN_PRESETS
from robotics.experiments.sweep import RunSpec, run_specs
from robotics.experiments.table import median_range

__all__ = ["ROWS", "comparison_specs", "decision_cost", "format_comparison", "plot_comparison",
           "run_comparison"]

#: Comparison rows: name → (controller, preset).
ROWS: dict[str, tuple[str, str]] = {
    "s1_height": ("rstdp", "s1_height"),
    "s1_fcn_grid": ("rstdp", "s1_fcn_grid"),
    **{f"dqn_{name}": ("dqn", name) for name in DQN_PRESETS},
}
LABELS = {"s1_height": "R-STDP, height band (4×4)", "s1_fcn_grid": "R-STDP, FCN Grid (8×8)",
          "dqn_thesis": "DQN, thesis preset", "dqn_original": "DQN, original-code preset"}
_PROBE_DECISIONS = 400


def comparison_specs(rows: Sequence[str], rstdp_steps: int | None = None,
                     dqn_steps: int | None = None) -> list[RunSpec]:
    """The sweep configurations of the comparison's rows, the long DQN rows first."""
    specs = []
    for row in rows:
        controller, preset = ROWS[row]
        steps = dqn_steps if controller == "dqn" else rstdp_steps
        specs.append(RunSpec(name=row, controller=controller, preset=preset, steps=steps))
    return sorted(specs, key=lambda spec: spec.controller != "dqn")


def run_comparison(out: Path, *, seeds: int = 3, rows: Sequence[str] | None = None,
                   rstdp_steps: int | None = None, dqn_steps: int | None = None,
                   jobs: int | None = None, report_only: bool = False) -> Path:
    """Run every (row, seed) job on ``jobs`` processes; write ``compare.md`` and ``.png``.

    ``rows`` defaults to the two R-STDP rows and the DQN thesis preset. With ``report_only``
    nothing is trained: the report is made from the finished runs in ``OUT``.
    """
    rows = list(rows or ("s1_height", "s1_fcn_grid", "dqn_thesis"))
    for row in rows:
        if row not in ROWS:
            raise ValueError(f"comparison row {row!r} is not known; rows: {', '.join(ROWS)}")
    if seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {seeds}")
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, list[dict[str, Any]]] = {row: [] for row in rows}
    if not report_only:
        print(f"Comparison: {len(rows)} rows × {seeds} seeds = {len(rows) * seeds} runs -> "
              f"{out}", flush=True)
        run_specs(out, comparison_specs(rows, rstdp_steps, dqn_steps), range(seeds), jobs=jobs)
    for row in rows:
        for path in sorted((out / row).glob("seed*/metrics.json")):
            metrics = json.loads(path.read_text())
            if metrics.get("test") and int(metrics["seed"]) < seeds:
                results[row].append(metrics)
    costs = {row: decision_cost(out, row, runs) for row, runs in results.items() if runs}
    text = format_comparison(results, costs)
    path = out / "compare.md"
    path.write_text(text)
    (out / "compare.json").write_text(json.dumps({"runs": results, "costs": costs}, indent=1))
    try:
        figure = plot_comparison(out, results)
        print(f"Figure: {figure}")
    except ImportError as exc:
        print(f"figure skipped: {exc}")
    print(text)
    return path


# --- cost per decision ------------------------------------------------------------------------
def decision_cost(out: Path, row: str, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Controller wall time and work per decision, measured on the first seed's trained run.

    Cached in ``OUT/<row>/decision_cost.json``.
    """
    cache = out / row / "decision_cost.json"
    if cache.exists():
        return json.loads(cache.read_text())
    run = out / row / f"seed{runs[0]['seed']}"
    rstdp = runs[0].get("controller", "rstdp") == "rstdp"
    cost = _snn_cost(run) if rstdp else _dqn_cost(run)
    cache.write_text(json.dumps(cost, indent=1))
    return cost


def _snn_cost(run: Path) -> dict[str, Any]:
    """SNN: mean wall time of a frozen ``step`` and expected synaptic events per decision, on
    the states of a scripted centre-line lap (:func:`robotics.experiments.calibrate.lap_states`).
    """
    from robotics.control.rstdp import RSTDPNetwork
    from robotics.experiments.calibrate import lap_states
    from robotics.experiments.config import load_config

    config = load_config(run / "config.toml")
    states = lap_states(config, every=1)
    picks = states[np.linspace(0, len(states) - 1, _PROBE_DECISIONS).astype(int)]
    network = RSTDPNetwork(config.network_config(), seed=0)
    network.load(run / "network.npz")
    network.plastic = False
    network.step(picks[0], 0.0)  # loads the compiled kernels
    spikes = 0
    t0 = time.perf_counter()
    for state in picks:
        spikes += sum(network.step(state, 0.0))
    wall = (time.perf_counter() - t0) / len(picks)
    step_s = config.network_config().step_ms / 1e3
    input_spikes = float(np.mean([network.rates(s).sum() * step_s for s in picks]))
    # every input spike is delivered once to its parrot and once to each motor neuron
    events = input_spikes * (1 + 2)
    return {"controller": "rstdp", "decision_ms": 1e3 * wall, "work_per_decision": events,
            "work_unit": "synaptic events", "input_spikes": input_spikes,
            "motor_spikes": spikes / len(picks),
            "synapses": config.n_inputs * 3}


def _dqn_cost(run: Path) -> dict[str, Any]:
    """DQN: mean wall time of a greedy ``predict`` and the forward pass's MACs."""
    with needs_extra(__name__):
        import torch

    from robotics.control.dqn import LaneDQN
    from robotics.experiments.config import load_config
    from robotics.experiments.dqn_config import DQNConfig

    config = load_config(run / "config.toml", DQNConfig)
    torch.set_num_threads(config.torch_threads)
    model = LaneDQN.load(run / "model.zip", device="cpu")
    rng = np.random.default_rng(0)
    n_in = config.grid_shape[0] * config.grid_shape[1]
    obs = (rng.random((_PROBE_DECISIONS, n_in)) < 0.1).astype(np.float32)
    model.predict(obs[0], deterministic=True)
    t0 = time.perf_counter()
    for o in obs:
        model.predict(o, deterministic=True)
    wall = (time.perf_counter() - t0) / len(obs)
    widths = [n_in, *config.net_arch, 3]
    macs = sum(a * b for a, b in itertools.pairwise(widths))
    return {"controller": "dqn", "decision_ms": 1e3 * wall, "work_per_decision": float(macs),
            "work_unit": "multiply-accumulates", "parameters": int(
                sum(p.numel() for p in model.q_net.parameters()))}


# --- report -----------------------------------------------------------------------------------
def _median_range(values: list[float | None], fmt: str) -> str:
    """:func:`~robotics.experiments.table.median_range`, shown while any seed has a value."""
    return median_range(values, fmt, need_majority=False)


def _env_time(metrics: dict[str, Any], key: str) -> float | None:
    step = metrics["train"][key]
    return None if step is None else step * metrics["train"].get("step_s", 0.05)


def format_comparison(results: dict[str, list[dict[str, Any]]],
                      costs: dict[str, dict[str, Any]]) -> str:
    """The Markdown report of :func:`run_comparison`."""
    lines = [
        "# R-STDP against DQN, scenario 1: median [min–max] over seeds",
        "",
        "| controller | seeds | env time to first lap (s) | env time to stable (s) | "
        "steps to first lap | steps to stable | training steps | train wall (s) | "
        "test e (m) | test RMS (m) | test laps done |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row, runs in results.items():
        if not runs:
            continue
        t = [r["train"] for r in runs]
        lines.append(
            f"| {LABELS.get(row, row)} | {len(runs)} | "
            f"{_median_range([_env_time(r, 'first_lap_step') for r in runs], '.0f')} | "
            f"{_median_range([_env_time(r, 'stable_step') for r in runs], '.0f')} | "
            f"{_median_range([x['first_lap_step'] for x in t], '.0f')} | "
            f"{_median_range([x['stable_step'] for x in t], '.0f')} | "
            f"{_median_range([x['steps'] for x in t], '.0f')} | "
            f"{_median_range([x['wall_s'] for x in t], '.0f')} | "
            f"{_median_range([r['test']['mean_abs_error_m'] for r in runs], '.3f')} | "
            f"{_median_range([r['test']['rms_error_m'] for r in runs], '.3f')} | "
            f"{sum(bool(r['test']['lap_completed']) for r in runs)}/{len(runs)} |")
    lines += ["", "## Cost per decision", "",
              "| controller | decision every (s) | train wall per decision (ms) | "
              "controller wall per decision (ms) | work per decision |",
              "|---|---|---|---|---|"]
    for row, runs in results.items():
        if not runs or row not in costs:
            continue
        c = costs[row]
        step_s = runs[0]["train"].get("step_s", 0.05)
        per_step = [1e3 * r["train"]["wall_s"] / max(r["train"]["steps"], 1) for r in runs]
        lines.append(f"| {LABELS.get(row, row)} | {step_s:g} | {_median_range(per_step, '.2f')} "
                     f"| {c['decision_ms']:.3f} | {c['work_per_decision']:,.0f} "
                     f"{c['work_unit']} |")
    lines += [
        "",
        "Environment time is simulated driving time: a step is 50 ms for R-STDP and 0.5 s "
        "for the DQN. \"Stable\" is the step after which no training episode left the lane "
        "(null while an episode still fails); the FCN preset caps its training episodes at "
        "1 300 steps, so it has no training lap. Test laps: one per driving direction, "
        "plasticity frozen / greedy policy, no step cap. The controller's wall time and "
        "work per decision are measured on the first seed's trained run: for R-STDP on the "
        "states of a scripted centre-line lap (synaptic events expected from the rates), for "
        "the DQN on random sparse grids (its cost does not depend on the input).",
        "",
    ]
    return "\n".join(lines)


def plot_comparison(out: Path, results: dict[str, list[dict[str, Any]]]) -> Path:
    """``OUT/compare.png``: lap fraction of every training episode against environment time
    (log scale, every seed), and environment time to stable lane keeping per controller."""
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise ImportError('the comparison figure needs matplotlib: pip install "spikesim[plot]"')
    import csv

    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=[2.2, 1.0])
    colours = {"s1_height": "tab:green", "s1_fcn_grid": "tab:blue", "dqn_thesis": "tab:red",
               "dqn_original": "tab:purple"}
    names, medians, lows, highs = [], [], [], []
    for row, runs in results.items():
        if not runs:
            continue
        colour = colours.get(row, "0.4")
        for i, metrics in enumerate(runs):
            step_s = metrics["train"].get("step_s", 0.05)
            path = out / row / f"seed{metrics['seed']}" / "episodes.csv"
            with path.open(newline="") as fh:
                episodes = list(csv.DictReader(fh))
            t = [int(e["end_step"]) * step_s for e in episodes]
            frac = [min(float(e["lap_fraction"]), 1.0) for e in episodes]
            left.plot(t, frac, color=colour, lw=0.8, alpha=0.7, marker=".", ms=3,
                      label=LABELS.get(row, row) if i == 0 else None)
        stable = [s for s in (_env_time(r, "stable_step") for r in runs) if s is not None]
        names.append(LABELS.get(row, row).replace(", ", "\n"))
        if stable:
            med = statistics.median(stable)
            medians.append(med)
            lows.append(med - min(stable))
            highs.append(max(stable) - med)
        else:
            medians.append(float("nan"))
            lows.append(0.0)
            highs.append(0.0)
    left.set_xscale("log")
    left.set_xlabel("environment time at the end of the episode (s, log)")
    left.set_ylabel("fraction of the lap driven")
    left.set_title("Training episodes, every seed")
    left.legend(fontsize=8, loc="upper left")
    x = np.arange(len(names))
    right.bar(x, medians, yerr=[lows, highs], capsize=4,
              color=[colours.get(r, "0.4") for r in results if results[r]])
    right.set_xticks(x, names, fontsize=7)
    finite = [m for m in medians if math.isfinite(m) and m > 0]
    if finite:
        right.set_yscale("log")
    else:
        right.set_ylim(0.0, 1.0)
        right.set_yticks([])
    for xi, med in zip(x, medians, strict=True):
        if not math.isfinite(med):
            right.text(xi, min(finite) if finite else 0.5, "never\nstable", ha="center",
                       va="bottom", fontsize=8)
    right.set_ylabel("environment time to stable (s, log)")
    right.set_title("Median [min–max] over seeds")
    path = out / "compare.png"
    fig.savefig(path, dpi=120)
    return path
