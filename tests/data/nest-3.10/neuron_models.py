"""Reference data of iaf_psc_alpha, iaf_psc_exp, iaf_psc_delta, iaf_cond_alpha and
aeif_cond_alpha from NEST 3.10: ``neuron_models.json`` (run with NEST 3.10 installed: ``python neuron_models.py``; ~3 s).

Each case is one neuron with seeded random parameters (τ_m = τ_syn in some: NEST's singular
propagators; V_min, refractory_input; g_L and conductance time constants for iaf_cond_alpha
and aeif_cond_alpha, which NEST integrates with GSL's adaptive RKF45; adaptation and spike
parameters of aeif_cond_alpha, some with V_reset above V_th and no refractory time, so that
it bursts several spikes within one step), 60 spike_generator inputs of both signs, a
dc_generator (through receptor 1 on some iaf_psc_exp), a multimeter recording every
recordable at every step, a spike recorder, and the run split into three Simulate calls with
I_e changed after the first. The script is an ordinary PyNEST script; the live cross-check
(tests/nest_crosscheck/test_neuron_models.py) uses its functions with both simulators.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
MODELS = ("iaf_psc_alpha", "iaf_psc_exp", "iaf_psc_delta", "iaf_cond_alpha", "aeif_cond_alpha")
#: the cases stored in neuron_models.json
REFERENCE_SEEDS = range(20)


def random_case(seed: int) -> dict[str, Any]:
    """A seeded random single-neuron setup (the model cycles with the seed)."""
    rng = np.random.default_rng(7000 + seed)
    model = MODELS[seed % len(MODELS)]
    h = float(rng.choice([0.1, 0.05, 0.2]))
    params: dict[str, Any] = {
        "tau_m": round(float(rng.uniform(5, 30)), 2),
        "C_m": round(float(rng.uniform(100, 400)), 1),
        "t_ref": round(float(rng.choice([0.0, 0.5, 2.0, 3.3])), 1),
        "E_L": round(float(rng.uniform(-75, -60)), 2),
        "I_e": round(float(rng.uniform(150, 700)), 1),
    }
    params["V_th"] = params["E_L"] + round(float(rng.uniform(8, 20)), 2)
    params["V_reset"] = params["E_L"] - round(float(rng.uniform(0, 5)), 2)
    if model in ("iaf_cond_alpha", "aeif_cond_alpha"):
        del params["tau_m"]  # the membrane time constant is C_m / g_L
        params["g_L"] = round(float(rng.uniform(10, 30)), 3)
        params["tau_syn_ex"] = round(float(rng.uniform(0.1, 3)), 3)
        params["tau_syn_in"] = round(float(rng.uniform(0.5, 5)), 3)
        w_scale = 15.0
        if model == "aeif_cond_alpha":
            params["a"] = round(float(rng.uniform(0, 8)), 3)
            params["b"] = round(float(rng.uniform(0, 100)), 2)
            params["tau_w"] = round(float(rng.uniform(30, 300)), 2)
            params["Delta_T"] = float(rng.choice([0.0, 0.5, 2.0]))
            params["V_peak"] = params["V_th"] + round(float(rng.uniform(5, 30)), 2)
            if seed % 2:  # bursts: reset above the threshold, no refractory time
                params["t_ref"] = 0.0
                params["Delta_T"] = 2.0
                params["V_reset"] = params["V_th"] + round(float(rng.uniform(5, 8)), 2)
                params["I_e"] = round(float(rng.uniform(2000, 5000)), 1)
                params["b"] = round(float(rng.uniform(0, 2)), 2)
    elif model != "iaf_psc_delta":
        tau = round(float(rng.uniform(0.5, 5)), 2)
        params["tau_syn_ex"] = params["tau_m"] if seed % 4 == 0 else tau
        params["tau_syn_in"] = round(float(rng.uniform(0.5, 5)), 2)
        w_scale = 300.0
    else:
        params["refractory_input"] = bool(seed % 2)
        params["V_min"] = params["E_L"] - 3.0 if seed % 5 == 0 else -1.7976931348623157e308
        w_scale = 4.0
    if model == "iaf_psc_alpha" and seed % 5 == 1:
        params["V_min"] = params["E_L"] - 2.0
    steps = np.sort(rng.integers(1, round(200 / h), 60))
    times = np.round(steps * h, 10).tolist()
    return {
        "name": f"{model}_seed{seed}", "model": model, "h": h, "params": params,
        "times": times, "weights": rng.uniform(-w_scale, w_scale, len(times)).round(3).tolist(),
        "dc": round(float(rng.uniform(-100, 300)), 1),
        "dc_receptor": int(seed % 2) if model == "iaf_psc_exp" else 0,
        "chunks": [int(x) for x in rng.integers(1, 600, 3)],
        "set_between": {"I_e": round(float(rng.uniform(0, 800)), 1)},
    }


def run(sim: Any, case: dict[str, Any]) -> dict[str, Any]:
    """Build and run ``case`` with the PyNEST module ``sim``; the spike times and the
    multimeter's events (every recordable)."""
    sim.ResetKernel()
    sim.resolution = case["h"]
    neuron = sim.Create(case["model"], params=case["params"])
    gens = sim.Create("spike_generator", len(case["times"]))
    for g, t, w in zip(gens, case["times"], case["weights"], strict=True):
        g.set(spike_times=[t])
        sim.Connect(g, neuron, syn_spec={"weight": w, "delay": case["h"]})
    dc = sim.Create("dc_generator", params={"amplitude": case["dc"], "start": 20.0,
                                            "stop": 150.0})
    sim.Connect(dc, neuron, syn_spec={"receptor_type": case["dc_receptor"]})
    rec = sim.Create("spike_recorder")
    sim.Connect(neuron, rec)
    recordables = sorted(sim.GetDefaults(case["model"], "recordables"))
    mm = sim.Create("multimeter", params={"record_from": recordables,
                                          "interval": case["h"]})
    sim.Connect(mm, neuron)
    for k, steps in enumerate(case["chunks"]):
        sim.Simulate(round(steps * case["h"], 10))
        if k == 0:
            neuron.set(case["set_between"])
    events = mm.get("events")
    return {"spike_times": [float(t) for t in rec.get("events")["times"]],
            **{key: [float(v) for v in events[key]] for key in ("times", *recordables)}}


def main() -> None:
    import nest

    nest.set_verbosity("M_ERROR")
    cases = []
    for seed in REFERENCE_SEEDS:
        case = random_case(seed)
        cases.append({**case, "nest_version": nest.__version__, "result": run(nest, case)})
    with open(os.path.join(HERE, "neuron_models.json"), "w") as fh:
        json.dump({"cases": cases}, fh, indent=1)


if __name__ == "__main__":
    main()
