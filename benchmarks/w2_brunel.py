"""W2 Brunel network: build time, simulate time and synaptic events/s, NEST 3.10 vs spikesim.

The network of ``examples/brunel_network.py`` (iaf_psc_alpha, NE = 4 NI, CE = 0.1 NE,
CI = 0.1 NI, fixed_indegree, delay 1.5 ms, one poisson_generator giving every neuron its own
train, g = 5, eta = 2, J = 0.1 mV), 1 s at h = 0.1 ms, at N = 2 500 and 12 500. Both run
single-threaded unless ``--threads`` says otherwise. All neurons are recorded by one
spike_recorder (in both simulators).

Delivered synaptic events are counted per simulator on its own graph:
``sum over neurons (spikes of the neuron x its number of outgoing neuron->neuron
connections)`` plus the Poisson events (expected number: rate x T x N, one independent train
per neuron; its relative error is below 1e-3 here). Events to the spike_recorder are not
counted. ``events/s = events / simulate time``.

W3 (issue 3) is the same network with E->E ``stdp_synapse`` (``w3_brunel_stdp.py``); it uses
``build(..., ee_synapse=...)`` from here.

    python benchmarks/w2_brunel.py                 # N = 2500 and 12500
    python benchmarks/w2_brunel.py --small         # N = 2500 only
    python benchmarks/w2_brunel.py --n 5000 --time 500 --only spikesim
    python benchmarks/w2_brunel.py --n 50000 --indegree 1000 --only spikesim   # + peak RSS
    python benchmarks/w2_brunel.py --n 12500 --only spikesim --threads 2
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from _common import print_table, ratio, reset, simulators, timed
from brunel_network import psp_peak_per_pA

DELAY = 1.5
G = 5.0
ETA = 2.0
EPSILON = 0.1
TAU_SYN = 0.5
C_M = 250.0
TAU_M = 20.0
THETA = 20.0
J = 0.1


def build(sim: Any, n_total: int, seed: int = 1,
          ee_synapse: tuple[str, dict[str, Any]] | None = None,
          indegree: int | None = None, threads: int = 1) -> dict[str, Any]:
    """The Brunel network on ``sim`` with ``threads`` threads.

    ``ee_synapse`` = (synapse model, its CopyModel parameters) replaces the static
    excitatory synapse on E->E connections (W3 uses ``stdp_synapse``). ``indegree`` K fixes
    the in-degree instead of 10 % of the population (CE = 0.8 K, CI = 0.2 K; the external
    rate follows CE as in the model, so the regime stays asynchronous irregular).
    """
    reset(sim, 0.1, seed, threads)
    NI = n_total // 5
    NE = 4 * NI
    CE = int(EPSILON * NE) if indegree is None else int(0.8 * indegree)
    CI = int(EPSILON * NI) if indegree is None else indegree - CE
    J_ex = J / psp_peak_per_pA(TAU_M, C_M, TAU_SYN)
    J_in = -G * J_ex
    nu_th = THETA * C_M / (J_ex * CE * np.exp(1.0) * TAU_M * TAU_SYN)
    p_rate = 1000.0 * ETA * nu_th * CE
    sim.SetDefaults("iaf_psc_alpha", {
        "C_m": C_M, "tau_m": TAU_M, "tau_syn_ex": TAU_SYN, "tau_syn_in": TAU_SYN, "t_ref": 2.0,
        "E_L": 0.0, "V_reset": 0.0, "V_m": 0.0, "V_th": THETA})
    nodes_ex = sim.Create("iaf_psc_alpha", NE)
    nodes_in = sim.Create("iaf_psc_alpha", NI)
    noise = sim.Create("poisson_generator", params={"rate": p_rate})
    spikes = sim.Create("spike_recorder")
    sim.CopyModel("static_synapse", "excitatory", {"weight": J_ex, "delay": DELAY})
    sim.CopyModel("static_synapse", "inhibitory", {"weight": J_in, "delay": DELAY})
    neurons = nodes_ex + nodes_in
    sim.Connect(noise, neurons, syn_spec="excitatory")
    sim.Connect(neurons, spikes)
    if ee_synapse is None:
        sim.Connect(nodes_ex, neurons, {"rule": "fixed_indegree", "indegree": CE}, "excitatory")
    else:
        model, params = ee_synapse
        sim.CopyModel(model, "excitatory_plastic", {"weight": J_ex, "delay": DELAY, **params})
        sim.Connect(nodes_ex, nodes_ex, {"rule": "fixed_indegree", "indegree": CE},
                    "excitatory_plastic")
        sim.Connect(nodes_ex, nodes_in, {"rule": "fixed_indegree", "indegree": CE}, "excitatory")
    sim.Connect(nodes_in, neurons, {"rule": "fixed_indegree", "indegree": CI}, "inhibitory")
    return {"neurons": neurons, "NE": NE, "NI": NI, "spikes": spikes, "p_rate": p_rate,
            "J_ex": J_ex}


def outdegrees(sim: Any, neurons: Any, chunk: int = 1000) -> np.ndarray:
    """Number of neuron->neuron connections leaving each neuron (read in chunks of sources)."""
    first = neurons[0].global_id
    out = np.zeros(len(neurons), np.int64)
    for start in range(0, len(neurons), chunk):
        stop = min(start + chunk, len(neurons))  # NEST refuses slice ends past the end
        conns = sim.GetConnections(source=neurons[start:stop], target=neurons)
        if len(conns) == 0:
            continue
        src = np.atleast_1d(np.asarray(conns.get("source"), np.int64)) - first
        out += np.bincount(src, minlength=len(neurons))
    return out


def measure(sim: Any, n_total: int, t_sim: float = 1000.0,
            ee_synapse: tuple[str, dict[str, Any]] | None = None,
            indegree: int | None = None, threads: int = 1) -> dict[str, Any]:
    """Build and simulate once; times, rates and delivered synaptic events."""
    build_s, net = timed(lambda: build(sim, n_total, ee_synapse=ee_synapse, indegree=indegree,
                                       threads=threads))
    sim_s, _ = timed(lambda: sim.Simulate(t_sim))
    ev = net["spikes"].events
    neurons = net["neurons"]
    first = neurons[0].global_id
    per_neuron = np.bincount(np.asarray(ev["senders"], np.int64) - first,
                             minlength=len(neurons))
    degrees = outdegrees(sim, neurons)
    recurrent = int(per_neuron @ degrees)
    poisson = net["p_rate"] * t_sim / 1000.0 * len(neurons)
    events = recurrent + poisson
    NE = net["NE"]
    return {
        "build_s": build_s, "sim_s": sim_s, "events": events, "recurrent_events": recurrent,
        "poisson_events": poisson, "events_per_s": events / sim_s,
        "rate_ex": per_neuron[:NE].sum() / NE / t_sim * 1000.0,
        "rate_in": per_neuron[NE:].sum() / net["NI"] / t_sim * 1000.0,
        "connections": int(degrees.sum()),
    }


def warm_up(sim: Any, ee_synapse: tuple[str, dict[str, Any]] | None = None,
            threads: int = 1) -> None:
    """A tiny Brunel run so that spikesim's first-call JIT (or cache load) is not timed."""
    build(sim, 100, ee_synapse=ee_synapse, threads=threads)
    sim.Simulate(10.0)


def run(sizes: list[int], t_sim: float = 1000.0, which: str = "both",
        ee_synapse: tuple[str, dict[str, Any]] | None = None,
        label: str = "W2", indegree: int | None = None, threads: int = 1
        ) -> list[dict[str, Any]]:
    """Measure every simulator and size; print a table; return the rows."""
    sims = simulators(which)
    for sim in sims.values():
        warm_up(sim, ee_synapse, threads)
    rows = []
    for n in sizes:
        row: dict[str, Any] = {"n": n}
        for name, sim in sims.items():
            r = measure(sim, n, t_sim, ee_synapse, indegree, threads)
            row[name] = r
            print(f"{label} N={n:6d} {name:8s}: build {r['build_s']:6.2f} s, simulate "
                  f"{r['sim_s']:7.2f} s, rates E {r['rate_ex']:5.1f} / I {r['rate_in']:5.1f} Hz, "
                  f"{r['events'] / 1e6:7.1f} M events ({r['poisson_events'] / 1e6:.1f} M Poisson), "
                  f"{r['events_per_s'] / 1e6:6.1f} M events/s", flush=True)
        rows.append(row)
    table = []
    for row in rows:
        nest_r, ours = row.get("nest"), row.get("spikesim")

        def f(r: dict[str, Any] | None, key: str, scale: float = 1.0, fmt: str = ".2f") -> str:
            return format(r[key] / scale, fmt) if r else "-"

        table.append([row["n"], f(nest_r, "build_s"), f(ours, "build_s"), f(nest_r, "sim_s"),
                      f(ours, "sim_s"), f(nest_r, "events_per_s", 1e6, ".1f"),
                      f(ours, "events_per_s", 1e6, ".1f"),
                      ratio(ours and ours["events_per_s"], nest_r and nest_r["events_per_s"])])
    print_table(f"{label} Brunel network, {t_sim:g} ms at h = 0.1 ms, {threads} thread(s)",
                ["N", "build NEST s", "build spikesim s", "sim NEST s", "sim spikesim s",
                 "NEST Mev/s", "spikesim Mev/s", "spikesim/NEST"], table)
    return rows


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--small", action="store_true", help="only N = 2500")
    ap.add_argument("--n", type=int, nargs="*", help="network sizes (default 2500 12500)")
    ap.add_argument("--time", type=float, default=1000.0, help="simulated time (ms)")
    ap.add_argument("--only", choices=["both", "nest", "spikesim"], default="both",
                    help="which simulators to time (default both)")
    ap.add_argument("--indegree", type=int, default=None,
                    help="fixed in-degree K instead of 10 %% of the population (N = 50 000 "
                         "with K = 1 000: 50 M synapses)")
    ap.add_argument("--threads", type=int, default=1,
                    help="local_num_threads of both simulators (default 1; NEST's results "
                         "then differ from its single-threaded ones, spikesim's do not)")
    args = ap.parse_args()
    sizes = args.n or ([2500] if args.small else [2500, 12500])
    rows = run(sizes, args.time, args.only, indegree=args.indegree, threads=args.threads)
    if args.only != "both":  # one simulator in this process: its peak memory
        import resource

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        n_syn = rows[-1][args.only]["connections"]
        print(f"peak RSS of this process ({args.only}): {peak / 2**30:.2f} GiB, "
              f"{peak / n_syn:.1f} B per neuron-neuron synapse of the last size")


if __name__ == "__main__":
    main()
