"""Live cross-check of the neuron models against NEST 3.10: the seeded random single-neuron
setups of ``tests/data/nest-3.10/neuron_models.py`` (iaf_psc_alpha, iaf_psc_exp,
iaf_psc_delta, iaf_cond_alpha, aeif_cond_alpha; singular propagators, V_min,
refractory_input, currents through receptor 1, bursts of several spikes within one step,
parameters set between runs), built with ``nest`` and with ``spikesim`` through the same
PyNEST calls, for more seeds than the stored reference. Spike times must be identical and
every recorded value equal to 1e-12 (relative); the conductance-based models, which both
integrate with GSL's adaptive RKF45 (spikesim: the same steps, ``models/gsl_odeiv.py``),
are held to the same tolerance (they are bit-identical in these cases).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

nest = pytest.importorskip("nest")

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
nest.verbosity = nest.VerbosityLevel.ERROR
_SCRIPT = Path(__file__).parents[1] / "data" / "nest-3.10" / "neuron_models.py"
_spec = importlib.util.spec_from_file_location("neuron_models_reference", _SCRIPT)
assert _spec is not None and _spec.loader is not None
cases = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cases)
SEEDS = range(20, 60)  # 0-19 are the stored reference (tests/validation)


@pytest.mark.parametrize("seed", SEEDS)
def test_neuron_model_matches_nest(seed: int) -> None:
    case = cases.random_case(seed)
    theirs = cases.run(nest, case)
    ours = cases.run(spikesim, case)
    assert set(ours) == set(theirs)
    np.testing.assert_array_equal(ours["spike_times"], theirs["spike_times"], err_msg=f"{case}")
    for key, ref in theirs.items():
        np.testing.assert_allclose(ours[key], ref, rtol=1e-12, atol=1e-12,
                                   err_msg=f"{key} of {case['name']}")


def test_models_have_nest_defaults() -> None:
    """Every parameter spikesim reports for the new models has NEST's default."""
    for model in ("iaf_psc_exp", "iaf_psc_delta", "iaf_cond_alpha", "aeif_cond_alpha"):
        ours = spikesim.GetDefaults(model)
        theirs = nest.GetDefaults(model)
        for key, value in ours.items():
            if key in ("model_id", "thread", "vp", "global_id", "thread_local_id"):
                continue
            assert key in theirs, f"{model}.{key} is not a NEST key"
            if isinstance(value, (int, float, bool, str)):
                assert theirs[key] == value, f"{model}.{key}: {value} vs {theirs[key]}"


def test_ignore_and_spike_matches_nest() -> None:
    """iaf_psc_delta's forced spikes, with offset and interval changed between runs."""
    trains = []
    for sim in (nest, spikesim):
        sim.ResetKernel()
        sim.resolution = 1.0
        n = sim.Create("iaf_psc_delta", {"ignore_and_spike": True, "I_e": 1000.0,
                                         "ignore_and_spike_offset": 1.0,
                                         "ignore_and_spike_interval": 2.0})
        sr = sim.Create("spike_recorder")
        sim.Connect(n, sr)
        sim.Simulate(10.0)
        n.set(ignore_and_spike_offset=3.0)
        sim.Simulate(10.0)
        n.set(ignore_and_spike_interval=4.0)
        sim.Simulate(10.0)
        trains.append(sr.events["times"].tolist())
    assert trains[1] == trains[0]


def _bursting_network(sim: object) -> tuple[list[float], list[int], list[float]]:
    """Bursting aeif_cond_alpha neurons (several spikes within one step) drive other aeif
    neurons through static synapses and iaf_psc_alpha through stdp_synapse: the bursts must
    reach recorders, targets and the STDP spike histories as NEST's separate events."""
    sim.ResetKernel()
    sim.resolution = 0.1
    sim.rng_seed = 3
    burst = {"t_ref": 0.0, "V_reset": -40.0, "b": 0.5}
    sources = sim.Create("aeif_cond_alpha", 12, params=burst)
    for k, n in enumerate(sources):
        n.set(I_e=300.0 + 150.0 * k)
    targets = sim.Create("aeif_cond_alpha", 4)
    plastic_targets = sim.Create("iaf_psc_alpha", 3, params={"I_e": 300.0})
    sim.Connect(sources, targets, syn_spec={"weight": 0.8, "delay": 1.0})
    sim.Connect(sources, plastic_targets,
                syn_spec={"synapse_model": "stdp_synapse", "weight": 20.0, "delay": 1.5})
    rec = sim.Create("spike_recorder")
    sim.Connect(sources + targets + plastic_targets, rec)
    sim.Simulate(60.0)
    events = rec.get("events")
    conns = sim.GetConnections(sources, plastic_targets)
    return (list(events["times"]), list(events["senders"]),
            list(conns.get("weight")))


def test_aeif_bursts_match_nest() -> None:
    theirs = _bursting_network(nest)
    ours = _bursting_network(spikesim)
    times = np.asarray(theirs[0])
    pairs = list(zip(theirs[1], theirs[0], strict=True))
    assert len(set(pairs)) < len(pairs) - 100  # neurons spike several times within a step
    order_t = np.lexsort((theirs[1], theirs[0]))
    order_o = np.lexsort((ours[1], ours[0]))
    np.testing.assert_array_equal(np.asarray(ours[0])[order_o], times[order_t])
    np.testing.assert_array_equal(np.asarray(ours[1])[order_o], np.asarray(theirs[1])[order_t])
    np.testing.assert_allclose(ours[2], theirs[2], rtol=1e-12)
