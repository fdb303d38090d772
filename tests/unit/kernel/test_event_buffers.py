"""Recorder buffers that outgrow their first capacity (1024 rows) inside one run.

The compiled loop writes events into preallocated columns and stops to let them grow
(spike recorders), reserves room up front (multimeters) or per slice (weight recorders,
stimulators connected straight to spike recorders). Each test knows how many rows to expect
and checks that one long run equals the same run split into many pieces.
"""

from __future__ import annotations

import numpy as np

import spikesim as nest

N_SPIKES = 1500  # above the first capacity of every event column


def _generator_times() -> tuple[np.ndarray, np.ndarray]:
    """Spike times (ms, on the 0.1 ms grid) and multiplicities 1-3."""
    steps = np.arange(1, N_SPIKES + 1) * 3
    mult = 1 + np.arange(N_SPIKES) % 3
    return np.round(steps * 0.1, 10), mult


def _events(rec: nest.NodeCollection) -> dict[str, np.ndarray]:
    return {k: np.asarray(v) for k, v in rec.get("events").items()}


def _simulate(total: float, pieces: int) -> None:
    for _ in range(pieces):
        nest.Simulate(total / pieces)


def _parrot_network() -> tuple[nest.NodeCollection, nest.NodeCollection]:
    times, mult = _generator_times()
    sg = nest.Create("spike_generator", params={
        "spike_times": np.repeat(times, mult).tolist()})
    parrot = nest.Create("parrot_neuron")
    rec_parrot = nest.Create("spike_recorder")
    rec_direct = nest.Create("spike_recorder")
    nest.Connect(sg, parrot, syn_spec={"delay": 1.0})
    nest.Connect(parrot, rec_parrot)
    nest.Connect(sg, rec_direct)  # a stimulator straight into a recorder
    return rec_parrot, rec_direct


def test_spike_recorder_rows_beyond_capacity() -> None:
    """Every unit of multiplicity is one row: Σ multiplicities rows, at the right times."""
    times, mult = _generator_times()
    results = []
    for pieces in (1, 40):
        nest.ResetKernel()
        rec_parrot, rec_direct = _parrot_network()
        _simulate(times[-1] + 2.0, pieces)
        results.append((_events(rec_parrot), _events(rec_direct)))
        parrot_ev, direct_ev = results[-1]
        assert len(parrot_ev["times"]) == mult.sum() > 2048
        np.testing.assert_allclose(parrot_ev["times"], np.repeat(times, mult) + 1.0, atol=1e-9)
        np.testing.assert_allclose(direct_ev["times"], np.repeat(times, mult), atol=1e-9)
        assert rec_parrot.get("n_events") == mult.sum()
    for a, b in zip(results[0], results[1], strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])


def test_poisson_into_recorder_and_neuron_split_runs() -> None:
    """A poisson generator feeding a recorder and a parrot: one run equals ten."""
    results = []
    for pieces in (1, 10):
        nest.ResetKernel()
        nest.rng_seed = 5
        pg = nest.Create("poisson_generator", params={"rate": 20000.0})
        parrot = nest.Create("parrot_neuron")
        rec_direct, rec_parrot = nest.Create("spike_recorder", 2)
        nest.Connect(pg, rec_direct)
        nest.Connect(pg, parrot)
        nest.Connect(parrot, rec_parrot)
        _simulate(200.0, pieces)
        results.append((_events(rec_direct), _events(rec_parrot)))
        assert len(results[-1][0]["times"]) > 2048
    for a, b in zip(results[0], results[1], strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])


def test_multimeter_rows_beyond_capacity() -> None:
    """Two neurons sampled every step for 150 ms: the samples up to the last slice boundary
    (149 ms with min_delay 1 ms, as NEST shows them), every time present."""
    nest.ResetKernel()
    neurons = nest.Create("iaf_psc_alpha", 2, params={"I_e": 400.0})
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    nest.Connect(mm, neurons)
    nest.Simulate(150.0)
    ev = _events(mm)
    assert len(ev["times"]) == 2 * 1490
    np.testing.assert_allclose(np.unique(ev["times"]), np.arange(1, 1491) * 0.1, atol=1e-9)


def test_weight_recorder_rows_beyond_capacity() -> None:
    """One row per transmitted pre spike and connection; one run equals 30."""
    times, _ = _generator_times()
    results = []
    for pieces in (1, 30):
        nest.ResetKernel()
        wr = nest.Create("weight_recorder")
        nest.CopyModel("stdp_synapse", "recorded_stdp", {"weight_recorder": wr})
        sg = nest.Create("spike_generator", params={"spike_times": times.tolist()})
        parrot = nest.Create("parrot_neuron")
        post = nest.Create("iaf_psc_alpha", 2)
        nest.Connect(sg, parrot)
        nest.Connect(parrot, post, syn_spec={"synapse_model": "recorded_stdp",
                                             "weight": 5.0})
        for _ in range(pieces):  # reading between the runs keeps views of the columns
            nest.Simulate((times[-1] + 3.0) / pieces)
            assert wr.get("n_events") == len(wr.get("events")["times"])
        ev = _events(wr)
        assert len(ev["times"]) == 2 * N_SPIKES
        assert wr.get("n_events") == 2 * N_SPIKES
        results.append(ev)
    for key in results[0]:
        np.testing.assert_array_equal(results[0][key], results[1][key])
