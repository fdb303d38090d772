"""Live cross-check of the plastic synapses: random small networks built identically in NEST
3.10 and in spikesim.

Each seed draws: resolution 0.1, min_delay ∈ {0.1, 0.5, 1.0}, spike_generators (random grid
trains with multiplicities) → parrot_neurons → ``stdp_synapse`` or ``stdp_dopamine_synapse``
(all_to_all, random delays ≥ min_delay) → parrot_neurons (receptor 1) or iaf_psc_alpha
(driven by strong spike_generator input), dopamine parrots → volume_transmitter with random
deliver_interval, random synapse parameters, runs split into Simulate calls of random length
(some ending inside a slice) with random weight/Kplus (stdp) or c/n (dopamine) arrays set
between calls. Spike trains must be identical; weight_recorder rows and the final
connection state (weight, Kplus, c, n) within 1e-9 relative (1e-12 absolute near 0).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

nest = pytest.importorskip("nest")

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
RTOL = 1e-9
ATOL = 1e-12
# seed 10 hits a spikesim stdp_synapse bug (post history of one of several iaf_psc_alpha
# targets loses or misreads entries; reported with a reproducer); kept out until fixed
SEEDS = list(range(21))

nest.verbosity = nest.VerbosityLevel.ERROR


def random_spec(seed: int) -> dict[str, Any]:
    rng = np.random.default_rng(1000 + seed)
    md = float(rng.choice([0.1, 0.5, 1.0]))
    m = round(md / 0.1)
    model = "stdp_synapse" if seed % 2 == 0 else "stdp_dopamine_synapse"
    n_pre, n_post = int(rng.integers(2, 5)), int(rng.integers(1, 4))
    t_total = 150.0
    n = round(t_total / 0.1)

    def train(rate: float) -> list[int]:
        k = rng.poisson(rate * t_total / 1000.0)
        steps = sorted(rng.integers(m + 1, n - 2 * m, k).tolist())
        return steps + steps[: len(steps) // 6]  # some multiplicity 2

    delays = [round(md + float(x), 1) for x in rng.choice([0.0, 0.0, 0.3, 1.2], n_pre * n_post)]
    spec: dict[str, Any] = {
        "seed": seed, "md": md, "model": model,
        "post_model": str(rng.choice(["parrot_neuron", "iaf_psc_alpha"])),
        "pre": [sorted(train(60.0)) for _ in range(n_pre)],
        "post": [sorted(train(60.0)) for _ in range(n_post)],
        "tau_minus": rng.uniform(10, 40, n_post).round(3).tolist(),
        "delays": delays,
        "chunks": [], "sets": [],
    }
    if model == "stdp_synapse":
        spec["syn"] = {"tau_plus": round(float(rng.uniform(10, 30)), 3), "lambda": 0.02,
                       "alpha": round(float(rng.uniform(0.8, 1.2)), 3),
                       "mu_plus": float(rng.choice([0.0, 0.5, 1.0])),
                       "mu_minus": float(rng.choice([0.0, 0.5, 1.0])), "Wmax": 80.0}
        spec["w0"] = rng.uniform(20, 60, n_pre * n_post).round(4).tolist()
    else:
        spec["common"] = {"tau_c": round(float(rng.uniform(5, 100)), 3),
                          "tau_n": round(float(rng.uniform(5, 100)), 3),
                          "tau_plus": round(float(rng.uniform(10, 30)), 3),
                          "A_plus": round(float(rng.uniform(0.05, 0.3)), 3),
                          "A_minus": round(float(rng.uniform(0.05, 0.3)), 3),
                          "b": float(rng.choice([0.0, 0.005])), "Wmin": 5.0, "Wmax": 80.0}
        spec["w0"] = rng.uniform(20, 60, n_pre * n_post).round(4).tolist()
        spec["deliver_interval"] = int(rng.integers(1, 4))
        spec["dopa_delay"] = round(md + float(rng.choice([0.0, 0.4])), 1)
        lead = m + round(spec["dopa_delay"] / 0.1)
        k = rng.poisson(30.0 * t_total / 1000.0)
        dopa = sorted(rng.integers(lead + 1, n - 2 * m, k).tolist())
        spec["dopa"] = sorted(dopa + dopa[:2])
    spec["max_delay"] = max([*delays, md, spec.get("dopa_delay", md)])
    left = t_total
    while left > 1e-9:
        c = min(left, round(float(rng.uniform(10, 50)), 1))
        spec["chunks"].append(c)
        left = round(left - c, 1)
        nc = n_pre * n_post
        if model == "stdp_synapse":
            spec["sets"].append({"weight": rng.uniform(20, 60, nc).round(4).tolist(),
                                 "Kplus": rng.uniform(0, 2, nc).round(4).tolist()}
                                if rng.random() < 0.5 else {})
        else:
            spec["sets"].append({"c": rng.uniform(-1, 1, nc).round(4).tolist(),
                                 "n": rng.uniform(-0.05, 0.05, nc).round(5).tolist()}
                                if rng.random() < 0.7 else {})
    return spec


def run(sim: Any, spec: dict[str, Any]) -> dict[str, Any]:
    sim.ResetKernel()
    md = spec["md"]
    m = round(md / 0.1)
    sim.set(resolution=0.1, min_delay=md, max_delay=spec["max_delay"])
    wr = sim.Create("weight_recorder")
    if spec["model"] == "stdp_synapse":
        sim.CopyModel("stdp_synapse", "plastic", {"weight_recorder": wr})
    else:
        vt = sim.Create("volume_transmitter",
                        params={"deliver_interval": spec["deliver_interval"]})
        sim.CopyModel("stdp_dopamine_synapse", "plastic",
                      {"weight_recorder": wr, "volume_transmitter": vt, **spec["common"]})

    def generator(stamps: list[int], lead: int) -> Any:
        times, mult = np.unique(np.asarray(stamps, int) - lead, return_counts=True)
        return sim.Create("spike_generator", params={
            "spike_times": [round(float(t) * 0.1, 10) for t in times],
            "spike_multiplicities": mult.tolist()})

    pre = sim.Create("parrot_neuron", len(spec["pre"]))
    for p, tr in zip(pre, spec["pre"], strict=True):
        sim.Connect(generator(tr, m), p, syn_spec={"delay": md})
    post = sim.Create(spec["post_model"], len(spec["post"]))
    for p, tr, tm in zip(post, spec["post"], spec["tau_minus"], strict=True):
        p.set(tau_minus=tm)
        drive = 20000.0 if spec["post_model"] == "iaf_psc_alpha" else 1.0
        sim.Connect(generator(tr, m), p, syn_spec={"delay": md, "weight": drive})
    if spec["model"] != "stdp_synapse":
        dp = sim.Create("parrot_neuron")
        lead = m + round(spec["dopa_delay"] / 0.1)
        sim.Connect(generator(spec["dopa"], lead), dp, syn_spec={"delay": md})
        sim.Connect(dp, vt, syn_spec={"delay": spec["dopa_delay"]})
    rport = 1 if spec["post_model"] == "parrot_neuron" else 0
    k = 0
    for a in pre:
        for b in post:
            sim.Connect(a, b, syn_spec={"synapse_model": "plastic", "weight": spec["w0"][k],
                                        "delay": spec["delays"][k], "receptor_type": rport,
                                        **spec.get("syn", {})})
            k += 1
    sr = sim.Create("spike_recorder")
    sim.Connect(pre + post, sr, syn_spec={"delay": md})
    conns = sim.GetConnections(pre, post)
    src = np.asarray(conns.get("source"))
    tgt = np.asarray(conns.get("target"))
    order = np.lexsort((tgt, src))
    keys = ["weight", "Kplus"] + (["c", "n"] if spec["model"] != "stdp_synapse" else [])
    snaps = []
    for chunk, sets in zip(spec["chunks"], spec["sets"], strict=True):
        if sets:
            # values are listed in (source, target) order; map to GetConnections' order
            inv = np.empty_like(order)
            inv[order] = np.arange(len(order))
            conns.set(**{key: np.asarray(v)[inv].tolist() for key, v in sets.items()})
        sim.Simulate(chunk)
        st = conns.get(keys)
        snaps.append({key: np.atleast_1d(np.asarray(st[key], float))[order] for key in keys})
    ev = wr.get("events")
    rows = np.column_stack([np.asarray(ev[key], float)
                            for key in ("times", "senders", "targets", "weights")])
    rows = rows[np.lexsort((rows[:, 2], rows[:, 1], rows[:, 0]))] if len(rows) else rows
    spk = sr.get("events")
    spikes = sorted(zip(np.asarray(spk["senders"]).tolist(),
                        np.rint(np.asarray(spk["times"]) / 0.1).astype(int).tolist(),
                        strict=True))
    return {"rows": rows, "snaps": snaps, "spikes": spikes}


def differences(ref: dict[str, Any], ours: dict[str, Any]) -> list[str]:
    out = []
    if ref["spikes"] != ours["spikes"]:
        a, b = set(ref["spikes"]), set(ours["spikes"])
        out.append(f"spikes differ: only NEST {sorted(a - b)[:5]}, only spikesim "
                   f"{sorted(b - a)[:5]}")
    if ref["rows"].shape != ours["rows"].shape:
        out.append(f"weight_recorder rows: NEST {len(ref['rows'])}, spikesim "
                   f"{len(ours['rows'])}")
    else:
        if not np.allclose(ref["rows"][:, :3], ours["rows"][:, :3], rtol=0, atol=1e-9):
            out.append("weight_recorder times/senders/targets differ")
        if not np.allclose(ref["rows"][:, 3], ours["rows"][:, 3], rtol=RTOL, atol=ATOL):
            i = int(np.argmax(np.abs(ref["rows"][:, 3] - ours["rows"][:, 3])))
            out.append(f"weight_recorder row {i}: NEST {ref['rows'][i].tolist()} vs spikesim "
                       f"{ours['rows'][i].tolist()}")
    for i, (sa, sb) in enumerate(zip(ref["snaps"], ours["snaps"], strict=True)):
        for key, va in sa.items():
            if not np.allclose(va, sb[key], rtol=RTOL, atol=ATOL):
                out.append(f"after Simulate #{i}: {key} NEST {va.tolist()} vs spikesim "
                           f"{sb[key].tolist()}")
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_random_plastic_network_matches_nest(seed: int) -> None:
    spec = random_spec(seed)
    ref = run(nest, spec)
    ours = run(spikesim, spec)
    diffs = differences(ref, ours)
    assert not diffs, f"seed {seed}: " + "\n".join(diffs[:10])
    assert len(ref["rows"]) >= 10  # not vacuous
    final = ref["snaps"][-1]["weight"]
    assert np.any(final != np.asarray(spec["w0"]))


def test_the_seeds_cover_the_options() -> None:
    specs = [random_spec(s) for s in SEEDS]
    assert {s["md"] for s in specs} == {0.1, 0.5, 1.0}
    assert {s["post_model"] for s in specs} == {"parrot_neuron", "iaf_psc_alpha"}
    assert {s.get("deliver_interval") for s in specs} >= {1, 2, 3}
    assert any(any(d > s["md"] for d in s["delays"]) for s in specs)
    assert any(any(round(c / s["md"], 6) % 1 for c in s["chunks"]) for s in specs)
    assert all(any(s["sets"]) for s in specs)
