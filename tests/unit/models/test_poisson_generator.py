"""poisson_generator: deterministic and self-consistency ports of NEST 3.10 tests (§4).

Tests that depend on NEST's RNG stream (regression issue-1409, multiple_random_source_stepping)
are ported as self-consistency checks: the same seed gives the same spikes and splitting a run
does not change them. Distributional checks live in tests/statistical/test_poisson_stats.py.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import spikesim as nest


def pg_parrots(rate: float, n: int, pg_params: dict | None = None, delay: float = 1.0):
    pg = nest.Create("poisson_generator", params={"rate": rate, **(pg_params or {})})
    par = nest.Create("parrot_neuron", n)
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(pg, par, syn_spec={"delay": delay})
    nest.Connect(par, sr)
    return pg, par, sr


def stamps(sr: nest.NodeCollection, delay_steps: int = 10) -> tuple[np.ndarray, np.ndarray]:
    ev = sr.get("events")
    return np.asarray(ev["senders"]), np.asarray(ev["times"]) - delay_steps


def test_defaults_and_bad_rate() -> None:
    d = nest.GetDefaults("poisson_generator")
    assert d["rate"] == 0.0 and d["start"] == 0.0 and d["stop"] == sys.float_info.max
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"poisson_generator: rate must be >= 0 Hz, got -1\.0"):
        nest.Create("poisson_generator", params={"rate": -1.0})
    pg = nest.Create("poisson_generator")
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"stop \(1\.0 ms\) must be greater than or equal to start"):
        pg.set(start=5.0, stop=1.0)


def test_rate_zero_gives_no_spikes() -> None:
    _, _, sr = pg_parrots(0.0, 10)
    nest.Simulate(100.0)
    assert len(sr.get("events", "times")) == 0


def test_campbell_alpha() -> None:
    """Campbell's theorem: mean V = τm/C·ν·J·e·τs = 20 mV (|mean − 20| < 0.05)."""
    tau_m, tau_s, c_m, j = 5.0, 0.5, 1.0, 0.01
    rate = 1000.0 * 20.0 / (j * tau_m * math.e * tau_s)
    assert rate == pytest.approx(294304, rel=1e-5)
    ns = nest.Create("iaf_psc_alpha", 1000,
                     params={"tau_m": tau_m, "tau_syn_ex": tau_s, "E_L": 0.0, "V_th": 999.0,
                             "C_m": c_m, "V_m": 0.0, "V_reset": 0.0})
    pg = nest.Create("poisson_generator", params={"rate": rate})
    nest.Connect(pg, ns, syn_spec={"weight": j, "delay": 0.1})
    nest.Simulate(200.0)
    assert abs(np.mean(ns.get("V_m")) - 20.0) < 0.05


def test_stamp_window_start_stop_origin() -> None:
    """start 2, stop 3, origin 1: stamps 3.2 … 4.1, i.e. (origin+start+h, origin+stop+h]."""
    _, _, sr = pg_parrots(50000.0, 20, {"start": 2.0, "stop": 3.0, "origin": 1.0})
    nest.Simulate(10.0)
    _, st = stamps(sr)
    assert st.min() == 32 and st.max() == 41


def test_default_window_first_stamp_two_steps() -> None:
    """With start = 0 the first possible stamp is 2h."""
    _, _, sr = pg_parrots(100000.0, 20)
    nest.Simulate(3.0)
    _, st = stamps(sr)
    assert st.min() == 2


def test_independent_train_per_target() -> None:
    _, par, sr = pg_parrots(500.0, 2)
    nest.Simulate(200.0)
    snd, st = stamps(sr)
    a, b = st[snd == par[0].global_id], st[snd == par[1].global_id]
    assert len(a) > 50 and len(b) > 50
    assert not np.array_equal(a, b)


def test_rate_change_between_runs_applies_at_once() -> None:
    pg, _, sr = pg_parrots(0.0, 50)
    nest.Simulate(10.0)
    pg.rate = 100000.0
    nest.Simulate(5.0)
    pg.rate = 0.0
    nest.Simulate(10.0)
    _, st = stamps(sr)
    # steps 100 … 149 run at the high rate: stamps 101 … 150
    assert st.min() == 101 and st.max() == 150


def test_multiplicity_instead_of_separate_events() -> None:
    """At λ = 2 per step most events carry multiplicity > 1: rows share stamps."""
    _, _par, sr = pg_parrots(20000.0, 1)
    nest.Simulate(50.0)
    _, st = stamps(sr)
    _, counts = np.unique(st, return_counts=True)
    assert counts.max() >= 3
    assert len(st) == counts.sum()


def _counts_1409() -> np.ndarray:
    nest.ResetKernel()
    pgs = nest.Create("poisson_generator", 50, params={"rate": 2000.0})
    p = nest.Create("parrot_neuron")
    sr = nest.Create("spike_recorder")
    nest.Connect(pgs, p)
    nest.Connect(p, sr)
    nest.Simulate(100.0)
    return np.asarray(sr.get("events", "times"))


def test_regression_issue_1409_reproducible_default_seed() -> None:
    first = _counts_1409()
    assert len(first) > 9000
    for _ in range(4):
        np.testing.assert_array_equal(_counts_1409(), first)


def _train(seed: int, blocks: list[float], rate: float = 3000.0) -> np.ndarray:
    nest.ResetKernel()
    nest.rng_seed = seed
    _, _, sr = pg_parrots(rate, 5)
    for t in blocks:
        nest.Simulate(t)
    ev = sr.get("events")
    return np.stack([ev["senders"], ev["times"]])


def test_same_seed_same_spikes_other_seed_differs() -> None:
    a = _train(7, [50.0])
    np.testing.assert_array_equal(a, _train(7, [50.0]))
    assert not np.array_equal(a, _train(8, [50.0]))


def test_multiple_random_source_stepping() -> None:
    """Simulate(10) = 2 × Simulate(5) = 10 × Simulate(1), bit for bit."""
    one = _train(11, [10.0])
    assert one.shape[1] > 50
    np.testing.assert_array_equal(one, _train(11, [5.0, 5.0]))
    np.testing.assert_array_equal(one, _train(11, [1.0] * 10))
    np.testing.assert_array_equal(one, _train(11, [0.3, 2.2, 7.5]))


def test_runmanager_stepping_identical() -> None:
    one = _train(5, [20.0])
    nest.ResetKernel()
    nest.rng_seed = 5
    _, _, sr = pg_parrots(3000.0, 5)
    with nest.RunManager():
        for _ in range(20):
            nest.Run(1.0)
    ev = sr.get("events")
    np.testing.assert_array_equal(one, np.stack([ev["senders"], ev["times"]]))


def test_adding_a_connection_keeps_existing_streams() -> None:
    """Counter-based streams: a new target does not change the train of an existing one."""
    nest.rng_seed = 3
    _pg, _par, sr = pg_parrots(2000.0, 1)
    nest.Simulate(30.0)
    ref = np.asarray(sr.get("events", "times"))
    nest.ResetKernel()
    nest.rng_seed = 3
    pg, _par, sr = pg_parrots(2000.0, 1)
    extra = nest.Create("parrot_neuron")
    nest.Connect(pg, extra)
    nest.Simulate(30.0)
    np.testing.assert_array_equal(sr.get("events", "times"), ref)


def test_bad_seed() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"rng_seed must be an integer in \[1, 2\*\*32 - 1\], got 0"):
        nest.rng_seed = 0
    with pytest.raises(ValueError, match=r"rng_seed must be an integer .* got 1\.5"):
        nest.set(rng_seed=1.5)
    assert nest.rng_seed == 143202461
