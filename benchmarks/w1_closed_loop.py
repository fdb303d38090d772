"""W1 closed loop: control steps per second, NEST 3.10 vs spikesim, in one run.

Network (resolution 0.1 ms): 64 ``poisson_generator`` → 64 ``parrot_neuron`` (one_to_one) →
2 ``iaf_psc_alpha`` (all_to_all, static synapses), each output neuron recorded by its own
``spike_recorder``. One control step = set the 64 rates, advance 50 ms, read the two spike
counts and clear them (``n_events = 0``). Two ways of advancing are timed:

* ``Simulate(50.0)`` per step;
* ``Run(50.0)`` per step inside one ``with RunManager():`` block.

The rates are the same pre-drawn sequence for both simulators. Printed: control steps per
second for each simulator and variant, and the ratio spikesim / NEST.

The plastic variant (issue 3) replaces the static synapses by ``stdp_dopamine_synapse``
(volume transmitter, ``n`` set on all 128 connections every step); it runs only when
spikesim's ``synapse_models`` contains ``stdp_dopamine_synapse``.

``--thesis`` is the R-STDP controller's workload (docs/study.md): rates up to 300 Hz and an
initial weight of 200 pA per synapse (the lighter default: up to 100 Hz, 20 pA), so the
output neurons fire often and every post spike goes through the plastic synapses.

    python benchmarks/w1_closed_loop.py                 # 2000 steps per variant
    python benchmarks/w1_closed_loop.py --steps 200     # shorter
    python benchmarks/w1_closed_loop.py --only spikesim
    python benchmarks/w1_closed_loop.py --thesis --steps 400
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import has_synapse_models, print_table, ratio, reset, simulators, timed

N_IN = 64
STEP_MS = 50.0
WEIGHT = 20.0          # pA per input spike; with rates in [0, 100] Hz the outputs fire
MAX_RATE = 100.0       # Hz
THESIS_WEIGHT, THESIS_MAX_RATE = 200.0, 300.0  # the R-STDP controller's workload
PLASTIC_MODEL = "w1_dopa_synapse"


def rate_schedule(n_steps: int, seed: int = 2024, max_rate: float = MAX_RATE) -> np.ndarray:
    """The rates (Hz) of the 64 generators for every step, shape (n_steps, 64)."""
    return np.random.default_rng(seed).uniform(0.0, max_rate, (n_steps, N_IN))


def build(sim: Any, plastic: bool = False, weight: float = WEIGHT) -> dict[str, Any]:
    """The W1 network on ``sim``; returns the handles a control step needs."""
    reset(sim)
    gens = sim.Create("poisson_generator", N_IN)
    parrots = sim.Create("parrot_neuron", N_IN)
    outputs = sim.Create("iaf_psc_alpha", 2)
    recorders = sim.Create("spike_recorder", 2)
    sim.Connect(gens, parrots, "one_to_one")
    sim.Connect(outputs, recorders, "one_to_one")
    handles: dict[str, Any] = {"gens": gens, "recorders": recorders, "conns": None}
    if plastic:
        vt = sim.Create("volume_transmitter")
        sim.CopyModel("stdp_dopamine_synapse", PLASTIC_MODEL, {
            "volume_transmitter": vt, "A_plus": 1.0, "A_minus": 1.0, "tau_c": 1000.0,
            "tau_n": 200.0, "tau_plus": 20.0, "b": 0.0, "Wmin": 0.0, "Wmax": 3000.0})
        sim.Connect(parrots, outputs, "all_to_all",
                    syn_spec={"synapse_model": PLASTIC_MODEL, "weight": weight, "delay": 1.0})
        handles["conns"] = sim.GetConnections(parrots, outputs, synapse_model=PLASTIC_MODEL)
    else:
        sim.Connect(parrots, outputs, "all_to_all",
                    syn_spec={"weight": weight, "delay": 1.0})
    return handles


def control_steps(sim: Any, h: dict[str, Any], rates: np.ndarray, use_run: bool,
                  dopamine: np.ndarray | None = None) -> np.ndarray:
    """Run one control step per row of ``rates``; returns the spike counts, shape (n, 2).

    With ``Simulate`` the counts are read and cleared (``n_events = 0``). Inside a
    ``RunManager`` NEST refuses to change recorder parameters, so there the count of a step
    is the difference of ``n_events`` to the step before (same script for both simulators).
    """
    gens, recorders, conns = h["gens"], h["recorders"], h["conns"]
    counts = np.zeros((len(rates), 2), np.int64)
    before = np.asarray(recorders.get("n_events"), np.int64)
    for k, row in enumerate(rates):
        gens.set(rate=row.tolist())
        if conns is not None and dopamine is not None:
            conns.set(n=dopamine[k])
        if use_run:
            sim.Run(STEP_MS)
            now = np.asarray(recorders.get("n_events"), np.int64)
            counts[k] = now - before
            before = now
        else:
            sim.Simulate(STEP_MS)
            counts[k] = recorders.get("n_events")
            recorders.set(n_events=0)
    return counts


def measure(sim: Any, rates: np.ndarray, use_run: bool, plastic: bool = False,
            weight: float = WEIGHT) -> dict[str, Any]:
    """Steps per second of one simulator and variant.

    Not timed: building the network and one warm-up step (Numba compilation or cache load,
    NEST's first Prepare).
    """
    h = build(sim, plastic, weight)
    dopamine = None
    if plastic:
        n_conn = len(h["conns"])
        dopamine = np.random.default_rng(7).uniform(-0.05, 0.05, (len(rates) + 1, n_conn))
    if use_run:
        with sim.RunManager():
            control_steps(sim, h, rates[:1], True, dopamine)
            seconds, counts = timed(lambda: control_steps(sim, h, rates, True, dopamine))
    else:
        control_steps(sim, h, rates[:1], False, dopamine)
        seconds, counts = timed(lambda: control_steps(sim, h, rates, False, dopamine))
    return {"steps_per_s": len(rates) / seconds, "seconds": seconds,
            "mean_count": counts.mean(axis=0)}


def run(steps: int = 2000, which: str = "both", plastic: bool | None = None,
        thesis: bool = False) -> list[dict[str, Any]]:
    """Measure every simulator and variant (``thesis``: the controller's workload); print
    the table; return the rows."""
    sims = simulators(which)
    rates = rate_schedule(steps, max_rate=THESIS_MAX_RATE if thesis else MAX_RATE)
    weight = THESIS_WEIGHT if thesis else WEIGHT
    results = []
    variants = [("static", "Simulate", False, False), ("static", "RunManager+Run", True, False)]
    spikesim = sims.get("spikesim")
    plastic_ok = spikesim is not None and has_synapse_models(spikesim, "stdp_dopamine_synapse")
    if plastic is not False:
        if plastic_ok:
            variants += [("plastic", "Simulate", False, True),
                         ("plastic", "RunManager+Run", True, True)]
        else:
            print("W1 plastic (stdp_dopamine_synapse): not available yet")
    for synapses, mode, use_run, is_plastic in variants:
        row: dict[str, Any] = {"synapses": synapses, "mode": mode}
        for name, sim in sims.items():
            r = measure(sim, rates, use_run, is_plastic, weight)
            row[name] = r["steps_per_s"]
            row[f"{name}_counts"] = r["mean_count"]
            print(f"W1 {synapses:7s} {mode:15s} {name:8s}: {r['steps_per_s']:9.1f} steps/s "
                  f"({r['seconds']:.2f} s for {steps} steps; mean counts per step "
                  f"{np.round(r['mean_count'], 2).tolist()})", flush=True)
            if use_run and not np.any(r["mean_count"]):
                print(f"   note: {name} produced no output spikes inside RunManager: NEST 3.10 "
                      "applies a poisson_generator rate set between Run calls only at the next "
                      "Prepare, so its generators stay at the initial rate 0 Hz here")
        results.append(row)
    workload = "thesis workload" if thesis else "lighter workload"
    print_table(f"W1 closed loop ({workload}), {steps} control steps of {STEP_MS:g} ms "
                "(steps/s)",
                ["synapses", "mode", "NEST 3.10", "spikesim", "spikesim/NEST"],
                [[r["synapses"], r["mode"], f"{r.get('nest', 0):.1f}",
                  f"{r.get('spikesim', 0):.1f}", ratio(r.get("spikesim"), r.get("nest"))]
                 for r in results])
    return results


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2000, help="closed-loop steps of 50 ms")
    ap.add_argument("--only", choices=["both", "nest", "spikesim"], default="both",
                    help="which simulators to time (default both)")
    ap.add_argument("--no-plastic", action="store_true", help="skip the plastic variant")
    ap.add_argument("--thesis", action="store_true",
                    help="the R-STDP controller's workload: rates up to 300 Hz, weight 200 pA")
    args = ap.parse_args()
    run(args.steps, args.only, plastic=False if args.no_plastic else None, thesis=args.thesis)


if __name__ == "__main__":
    main()
