"""aeif_cond_alpha without NEST: parameter rules, NEST's instability test, and bursts of
several spikes of one neuron within one step (recorded and counted as that many spikes,
however many rows that takes). Its dynamics are matched against NEST in
tests/validation/test_neuron_model_replay.py and tests/nest_crosscheck/test_neuron_models.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import spikesim
from spikesim.errors import BadProperty, NumericalInstability

BURST = {"t_ref": 0.0, "V_reset": -40.0, "b": 0.5, "I_e": 900.0}


@pytest.fixture(autouse=True)
def _reset() -> None:
    spikesim.ResetKernel()


@pytest.mark.parametrize(("params", "named"), [
    ({"V_reset": 0.0}, "V_reset"),
    ({"V_th": 1.0}, "V_peak"),
    ({"Delta_T": -1.0}, "Delta_T"),
    ({"Delta_T": 0.01, "V_peak": 50.0, "V_th": -50.0}, "Delta_T"),
    ({"C_m": 0.0}, "C_m"),
    ({"tau_w": 0.0}, "tau_w"),
    ({"t_ref": -0.1}, "t_ref"),
    ({"gsl_error_tol": 0.0}, "gsl_error_tol"),
    ({"g_ex": -1.0}, "g_ex"),
])
def test_bad_parameters_are_refused(params: dict[str, float], named: str) -> None:
    with pytest.raises(BadProperty, match=named):
        spikesim.Create("aeif_cond_alpha", params=params)


def test_delta_t_zero_spikes_at_v_th() -> None:
    """With Delta_T = 0 the neuron is an adaptive iaf: it spikes at V_th, not V_peak."""
    n = spikesim.Create("aeif_cond_alpha", params={"Delta_T": 0.0, "I_e": 1000.0})
    mm = spikesim.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    rec = spikesim.Create("spike_recorder")
    spikesim.Connect(mm, n)
    spikesim.Connect(n, rec)
    spikesim.Simulate(50.0)
    assert rec.n_events > 0
    assert mm.events["V_m"].max() < n.get("V_th")


def test_numerical_instability_is_reported() -> None:
    """NEST's test (V_m < -1000 mV) ends the run with an error naming the neuron."""
    n = spikesim.Create("aeif_cond_alpha", params={"I_e": -1e7})
    with pytest.raises(NumericalInstability, match=str(n.global_id)):
        spikesim.Simulate(5.0)


def test_bursts_are_recorded_spike_by_spike() -> None:
    """Several spikes of one neuron in one step: one recorder row each, counted by the
    kernel's spike counter, with room made for more rows than the buffers held."""
    neurons = spikesim.Create("aeif_cond_alpha", 400, params=BURST)
    recorders = spikesim.Create("spike_recorder", 3)
    spikesim.Connect(neurons, recorders)
    spikesim.Simulate(20.0)
    counted = spikesim.GetKernelStatus("local_spike_counter")
    for rec in recorders:
        ev = rec.events
        assert len(ev["times"]) == rec.n_events == counted
        pairs = set(zip(ev["senders"].tolist(), ev["times"].tolist(), strict=True))
        assert len(pairs) < len(ev["times"])  # some neuron spiked twice within a step


def test_bursts_split_runs_identical() -> None:
    """Twenty runs of 1 ms give the same bursts as one run of 20 ms."""
    trains = []
    for chunks in ([20.0], [1.0] * 20):
        spikesim.ResetKernel()
        n = spikesim.Create("aeif_cond_alpha", 5, params=BURST)
        rec = spikesim.Create("spike_recorder")
        spikesim.Connect(n, rec)
        for t in chunks:
            spikesim.Simulate(t)
        trains.append((rec.events["senders"].tolist(), rec.events["times"].tolist()))
    assert trains[0] == trains[1]
    assert np.diff(trains[0][1]).min() == 0.0
