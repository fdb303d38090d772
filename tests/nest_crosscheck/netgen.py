"""Random small networks described as plain data, and one PyNEST script that runs them.

``random_spec(seed)`` draws a network description from a seeded numpy generator: resolution,
slice length (``min_delay`` above the resolution in most cases, sometimes set by hand below
the smallest delay), heterogeneous ``iaf_psc_alpha`` parameters (including tau_m == tau_syn
and finite ``V_min``), ``spike_generator`` inputs (multiplicities and spike weights),
``dc_generator`` inputs with start/stop/origin windows, recurrent connections made by a
connection rule, ``SetStatus`` calls between ``Simulate`` chunks, and a multimeter interval.

``run_network(sim, spec, graph)`` is the same script for ``nest`` and ``spikesim``. Random
connection rules draw different graphs in the two simulators (their RNGs differ), so the
recurrent graph is made once by one simulator (the *donor*, alternating by seed) and copied
into the other connection by connection; the comparison then checks the dynamics exactly.
``differences(ref, ours)`` lists what differs between two runs (spike trains on the grid,
multimeter samples within ``TOL``/``RTOL``, the kernel's delay extrema and time).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

RECORDABLES = ["V_m", "I_syn_ex", "I_syn_in"]
TOL = 1e-9  # mV, pA
RTOL = 1e-13  # large currents (1e4 pA): summation order moves the last bits
RULES = [
    "all_to_all", "one_to_one", "fixed_indegree", "fixed_outdegree", "fixed_total_number",
    "pairwise_bernoulli",
]


def _grid(x: float, h: float) -> float:
    """``x`` rounded to the time grid of ``h`` (an exact multiple in tics)."""
    return round(round(x / h) * h, 6)


def random_spec(seed: int) -> dict[str, Any]:
    """A random network description (plain Python data) for one seed."""
    rng = np.random.default_rng(seed)
    h = float(rng.choice([0.1, 0.1, 0.2, 0.05, 0.5]))
    dmin_steps = int(rng.integers(1, 16)) if h < 0.5 else int(rng.integers(1, 5))
    dmin = round(dmin_steps * h, 6)
    n = int(rng.integers(2, 25))

    def delays(k: int) -> list[float]:
        steps = dmin_steps + rng.integers(0, 3 * dmin_steps + 10, size=k)
        # some delays off the grid (never below dmin): NEST rounds them to the nearest step.
        # exact halves included: both round ties as NEST does (0.35 ms at h = 0.1 is 4 steps)
        frac = rng.choice([0.0, 0.0, 0.0, 0.0, 0.25, 0.4, 0.5, -0.25, -0.4, -0.5], size=k)
        frac = np.where(steps > dmin_steps, frac, 0.0)
        return [round(float(d), 6) for d in (steps + frac) * h]

    C_m = rng.uniform(80.0, 400.0, n)
    tau_m = rng.uniform(4.0, 30.0, n)
    tau_syn_ex = rng.uniform(0.2, 5.0, n)
    tau_syn_in = rng.uniform(0.2, 8.0, n)
    same = rng.random(n) < 0.2
    tau_syn_ex[same] = tau_m[same]
    same_in = rng.random(n) < 0.1
    tau_syn_in[same_in] = tau_m[same_in]
    E_L = rng.uniform(-75.0, -60.0, n)
    V_th = E_L + rng.uniform(5.0, 20.0, n)
    V_reset = E_L - rng.uniform(0.0, 10.0, n)
    V_m = rng.uniform(V_reset, V_th)
    t_ref = rng.choice([0.0, 0.5, 1.0, 2.0, 2.3, 3.14], n)
    I_e = np.where(rng.random(n) < 0.5, rng.uniform(0.0, 1.5, n) * C_m / tau_m * (V_th - E_L),
                   rng.uniform(-50.0, 100.0, n))
    V_min = np.where(rng.random(n) < 0.3, V_reset - rng.uniform(0.5, 5.0, n), -math.inf)
    neurons = {
        "C_m": C_m, "tau_m": tau_m, "tau_syn_ex": tau_syn_ex, "tau_syn_in": tau_syn_in,
        "E_L": E_L, "V_th": V_th, "V_reset": V_reset, "V_m": V_m, "t_ref": t_ref, "I_e": I_e,
        "V_min": V_min,
    }
    neurons = {k: [float(x) for x in v] for k, v in neurons.items()}

    t_end = float(_grid(rng.uniform(30.0, 120.0), h))
    n_chunks = int(rng.integers(1, 5))
    cuts = np.sort(rng.choice(np.arange(1, round(t_end / h)), n_chunks - 1, replace=False))
    edges = [0, *cuts.tolist(), round(t_end / h)]
    chunks = [round((b - a) * h, 6) for a, b in itertools.pairwise(edges)]
    between = {}
    for i in range(1, n_chunks):
        if rng.random() < 0.6:
            who = sorted(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False).tolist())
            key = str(rng.choice(["I_e", "I_e", "E_L", "V_m", "frozen"]))
            if key == "frozen":  # freeze some, thaw the others (their input waits meanwhile)
                between[i] = {"nodes": who, "key": key,
                              "values": [bool(v) for v in rng.random(len(who)) < 0.5]}
                continue
            if key == "I_e":
                vals = rng.uniform(-100.0, 800.0, len(who))
            elif key == "E_L":
                # keep V_reset < V_th: move E_L only a little
                vals = np.asarray(neurons["E_L"])[who] + rng.uniform(-3.0, 3.0, len(who))
            else:
                vals = np.asarray(neurons["V_reset"])[who] + rng.uniform(0.0, 3.0, len(who))
            between[i] = {"nodes": who, "key": key, "values": [float(v) for v in vals]}

    gens = []
    for _ in range(int(rng.integers(1, 6))):
        k = int(rng.integers(1, 25))
        steps = np.sort(rng.integers(1, round(t_end / h) + 5, size=k))
        g: dict[str, Any] = {"spike_times": [round(float(s) * h, 6) for s in steps]}
        if rng.random() < 0.3:
            g["spike_multiplicities"] = [int(m) for m in rng.integers(1, 4, size=k)]
        if rng.random() < 0.2:
            g["spike_weights"] = [float(w) for w in rng.uniform(-2.0, 2.0, size=k)]
        targets = sorted(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False).tolist())
        g["targets"] = targets
        g["weights"] = [float(w) for w in rng.choice([-1.0, 1.0, 1.0], len(targets))
                        * rng.uniform(20.0, 600.0, len(targets))]
        g["delays"] = delays(len(targets))
        gens.append(g)

    dcs = []
    for _ in range(int(rng.integers(0, 3))):
        start = _grid(rng.uniform(0.0, t_end / 2), h)
        dc = {
            "amplitude": float(rng.uniform(-200.0, 600.0)),
            "start": start,
            "stop": _grid(start + rng.uniform(1.0, t_end), h),
            "origin": _grid(rng.choice([0.0, rng.uniform(0.0, 10.0)]), h),
        }
        targets = sorted(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False).tolist())
        dcs.append({"params": dc, "targets": targets, "delays": delays(len(targets)),
                    "weight": float(rng.choice([1.0, 0.5, -1.0]))})

    rule = str(rng.choice(RULES))
    conn: dict[str, Any] = {"rule": rule}
    if rule == "fixed_indegree":
        conn["indegree"] = int(rng.integers(1, n + 1))
    elif rule == "fixed_outdegree":
        conn["outdegree"] = int(rng.integers(1, n + 1))
    elif rule == "fixed_total_number":
        conn["N"] = int(rng.integers(1, 3 * n))
    elif rule == "pairwise_bernoulli":
        conn["p"] = float(rng.uniform(0.05, 0.5))
    if rule != "one_to_one":
        conn["allow_autapses"] = bool(rng.random() < 0.5)
        # NEST refuses allow_multapses=False for fixed_total_number (NotImplemented)
        if rule in ("fixed_indegree", "fixed_outdegree"):
            conn["allow_multapses"] = bool(rng.random() < 0.5)
    if not conn.get("allow_multapses", True):
        # more partners than there are is an error in spikesim, an endless loop in NEST 3.10
        most = n - (0 if conn.get("allow_autapses", True) else 1)
        for key in ("indegree", "outdegree"):
            if key in conn:
                conn[key] = min(conn[key], most)
    w_scale = float(rng.uniform(5.0, 150.0))

    # Hand-set slice length: min_delay below the smallest delay (delivery still exact).
    kernel_delays = None
    if rng.random() < 0.25:
        md_steps = int(rng.integers(1, dmin_steps + 1))
        # any value: NEST's read-back (0.7 ms at h = 0.1 reads 0.6) is reproduced
        kernel_delays = {"min_delay": round(md_steps * h, 6), "max_delay": 100.0}

    return {
        "seed": seed,
        "resolution": h,
        "dmin": dmin,
        "kernel_delays": kernel_delays,
        "n": n,
        "neurons": neurons,
        "t_end": t_end,
        "chunks": chunks,
        "between": between,
        "gens": gens,
        "dcs": dcs,
        "conn": conn,
        "w_scale": w_scale,
        "recurrent_delays": delays(4 * n * n),
        "recurrent_weights": [float(w) for w in rng.choice([-4.0, 1.0, 1.0, 1.0], 4 * n * n)
                              * rng.uniform(0.2, 1.0, 4 * n * n)],
        "mm_interval": round(h * int(rng.choice([1, 1, 1, 2, 3, 7])), 6),
        "donor": "nest" if seed % 2 == 0 else "spikesim",
    }


def make_graph(sim: Any, spec: dict[str, Any]) -> dict[str, np.ndarray]:
    """Let ``sim`` draw the recurrent graph with the spec's rule; return its edge list.

    The weights and delays are the spec's values, assigned in connection order, so the two
    simulators get the same numbers whichever one draws the graph.
    """
    sim.ResetKernel()
    sim.set(resolution=spec["resolution"], rng_seed=spec["seed"] + 1)
    pop = sim.Create("iaf_psc_alpha", spec["n"])
    sim.Connect(pop, pop, spec["conn"])
    conns = sim.GetConnections(pop, pop)
    src = np.atleast_1d(np.asarray(conns.get("source"), np.int64)) - pop[0].global_id
    tgt = np.atleast_1d(np.asarray(conns.get("target"), np.int64)) - pop[0].global_id
    if len(conns) == 0:
        src = tgt = np.zeros(0, np.int64)
    m = len(src)
    weights = np.asarray(spec["recurrent_weights"][:m]) * spec["w_scale"]
    delay_list = np.asarray(spec["recurrent_delays"][:m])
    return {"source": src, "target": tgt, "weight": weights, "delay": delay_list}


def run_network(sim: Any, spec: dict[str, Any], graph: dict[str, np.ndarray]) -> dict[str, Any]:
    """Build and run the described network on ``sim`` (``nest`` or ``spikesim``).

    Returns the spikes as (sender index, step) pairs and the multimeter traces, both up to
    ``t_end`` (one extra flush run delivers the multimeter samples of the last slice).
    """
    h = spec["resolution"]
    sim.ResetKernel()
    sim.set(resolution=h)
    if spec["kernel_delays"]:
        sim.set(**spec["kernel_delays"])
    dmin = spec["dmin"]
    params = spec["neurons"]
    n = spec["n"]
    # half of the parameters through Create, the rest through set() with one dict per node
    first = {k: params[k] for k in ("C_m", "tau_m", "tau_syn_ex", "tau_syn_in", "E_L")}
    pop = sim.Create("iaf_psc_alpha", n, params=first)
    rest = ("V_th", "V_reset", "V_m", "t_ref", "I_e", "V_min")
    pop.set([{k: params[k][i] for k in rest} for i in range(n)])
    mm = sim.Create("multimeter", params={"interval": spec["mm_interval"],
                                          "record_from": RECORDABLES})
    sr = sim.Create("spike_recorder")
    sim.Connect(mm, pop, syn_spec={"delay": dmin})
    sim.Connect(pop, sr, syn_spec={"delay": dmin})
    for g in spec["gens"]:
        sg = sim.Create("spike_generator", params={
            k: g[k] for k in ("spike_times", "spike_multiplicities", "spike_weights") if k in g})
        for t, w, d in zip(g["targets"], g["weights"], g["delays"], strict=True):
            sim.Connect(sg, pop[t], syn_spec={"weight": w, "delay": d})
    for dc in spec["dcs"]:
        gen = sim.Create("dc_generator", params=dc["params"])
        for t, d in zip(dc["targets"], dc["delays"], strict=True):
            sim.Connect(gen, pop[t], syn_spec={"weight": dc["weight"], "delay": d})
    for s, t, w, d in zip(graph["source"], graph["target"], graph["weight"], graph["delay"],
                          strict=True):
        sim.Connect(pop[int(s)], pop[int(t)], syn_spec={"weight": float(w), "delay": float(d)})

    for i, chunk in enumerate(spec["chunks"]):
        change = spec["between"].get(i)
        if change:
            for node, value in zip(change["nodes"], change["values"], strict=True):
                pop[node].set({change["key"]: value})
        sim.Simulate(chunk)
    kernel = {"min_delay": sim.min_delay, "max_delay": sim.max_delay,
              "biological_time": sim.biological_time}
    sim.Simulate(math.ceil(sim.min_delay + 1.0))

    first_id = pop[0].global_id
    t_max_steps = round(spec["t_end"] / h)
    ev = sr.events
    steps = np.rint(np.asarray(ev["times"], float) / h).astype(np.int64)
    senders = np.asarray(ev["senders"], np.int64) - first_id
    keep = steps <= t_max_steps
    spikes = sorted(zip(senders[keep].tolist(), steps[keep].tolist(), strict=True))

    mev = mm.events
    msteps = np.rint(np.asarray(mev["times"], float) / h).astype(np.int64)
    msenders = np.asarray(mev["senders"], np.int64) - first_id
    keep = msteps <= t_max_steps
    order = np.lexsort((msteps[keep], msenders[keep]))
    traces = {"senders": msenders[keep][order], "steps": msteps[keep][order]}
    for key in RECORDABLES:
        traces[key] = np.asarray(mev[key], float)[keep][order]
    return {"spikes": spikes, "traces": traces, "kernel": kernel}


def differences(ref: dict[str, Any], ours: dict[str, Any]) -> list[str]:
    """Human-readable list of what differs between NEST's run (``ref``) and spikesim's."""
    out = []
    for key, value in ref["kernel"].items():
        if not np.isclose(value, ours["kernel"][key], rtol=0, atol=1e-12):
            out.append(f"kernel {key}: NEST {value} vs spikesim {ours['kernel'][key]}")
    a, b = set(ref["spikes"]), set(ours["spikes"])
    if a != b:
        out.append(f"spikes only in NEST (node, step): {sorted(a - b)[:10]}; "
                   f"only in spikesim: {sorted(b - a)[:10]}")
    elif ref["spikes"] != ours["spikes"]:
        out.append("spike multiplicities differ")
    rt, ot = ref["traces"], ours["traces"]
    for key in ("senders", "steps"):
        if not np.array_equal(rt[key], ot[key]):
            out.append(f"multimeter {key} differ: NEST {len(rt[key])} samples, "
                       f"spikesim {len(ot[key])}")
            return out
    for key in RECORDABLES:
        err = np.abs(rt[key] - ot[key]) - RTOL * np.abs(rt[key])
        if err.size and not err.max() <= TOL:
            i = int(np.argmax(err))
            err = np.abs(rt[key] - ot[key])
            out.append(f"{key}: max |diff| {err.max():.3g} at node {rt['senders'][i]} step "
                       f"{rt['steps'][i]} (NEST {rt[key][i]!r}, spikesim {ot[key][i]!r})")
    return out
