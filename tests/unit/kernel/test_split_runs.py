"""Splitting a simulation, min_delay independence and the Prepare/Run/Cleanup cycle.

Ports of NEST 3.10 neurons/test_iaf_psc_alpha_mindelay.py, regressions/test_ticket_80_175_179.py
and stimulating/test_split_simulation.py (nest-testsuite §1), plus self-consistency of a small
random network (split runs bit-identical to one run).
"""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest

MINDELAY_V = [-70.0, -70.0, -66.55725, -63.07837, -59.93054, -57.08227, -70.0, -70.0,
              -69.60199, -65.83337]
MIN_DELAYS = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 1.0, 2.0]


def _mindelay_network(vm_delay: float):
    dc = nest.Create("dc_generator", params={"amplitude": 1000.0})
    n = nest.Create("iaf_psc_alpha")
    vm = nest.Create("voltmeter")
    nest.Connect(dc, n, syn_spec={"delay": 2.0})
    nest.Connect(vm, n, syn_spec={"delay": vm_delay})
    return vm


def _check_mindelay(vm: nest.NodeCollection) -> None:
    ev = vm.get("events")
    np.testing.assert_allclose(ev["times"], np.arange(1, 11), atol=1e-12)
    np.testing.assert_allclose(ev["V_m"], MINDELAY_V, rtol=1e-7)


@pytest.mark.parametrize("min_delay", MIN_DELAYS)
def test_mindelay_create(min_delay: float) -> None:
    """min_delay from a throwaway connection."""
    a, b = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(a, b, syn_spec={"delay": min_delay})
    vm = _mindelay_network(vm_delay=max(min_delay, 1.0))
    assert nest.min_delay == pytest.approx(min_delay)
    nest.Simulate(10.5)
    _check_mindelay(vm)


@pytest.mark.parametrize("min_delay", MIN_DELAYS)
def test_mindelay_set(min_delay: float) -> None:
    """min_delay set with nest.set(min_delay, max_delay=2)."""
    nest.set(min_delay=min_delay, max_delay=2.0)
    vm = _mindelay_network(vm_delay=min_delay)
    nest.Simulate(10.5)
    assert nest.min_delay == pytest.approx(min_delay)
    _check_mindelay(vm)


@pytest.mark.parametrize("min_delay", MIN_DELAYS)
def test_mindelay_simblocks(min_delay: float) -> None:
    """21 × Simulate(0.5): the same ten samples, all present."""
    nest.set(min_delay=min_delay, max_delay=2.0)
    vm = _mindelay_network(vm_delay=min_delay)
    for _ in range(21):
        nest.Simulate(0.5)
    _check_mindelay(vm)


def _ticket_80(blocks: list[float]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    nest.ResetKernel()
    n1 = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    vm = nest.Create("voltmeter", params={"interval": 0.1, "stop": 100.0})
    sr = nest.Create("spike_recorder")
    n2 = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    nest.Connect(vm, n1 + n2)
    nest.Connect(n1 + n2, sr)
    for t in blocks:
        nest.Simulate(t)
    ev, sp = vm.get("events"), sr.get("events")
    return ([ev["V_m"][ev["senders"] == g] for g in (n1.global_id, n2.global_id)],
            [sp["times"][sp["senders"] == g] for g in (n1.global_id, n2.global_id)])


def test_ticket_80_175_179() -> None:
    """Recorders independent of blocking and of where devices were created."""
    expected = 4.8 + 6.8 * np.arange(15)
    assert expected[-1] == pytest.approx(100.0)
    ref_v, ref_s = _ticket_80([102.0])
    for s in ref_s:
        np.testing.assert_allclose(s, expected, atol=1e-9)
    np.testing.assert_array_equal(ref_v[0], ref_v[1])
    assert len(ref_v[0]) == 1000
    for blocks in ([51.0, 51.0], [0.1] * 20 + [100.0], [10.0] * 10 + [2.0], [33.3, 33.4, 35.3]):
        v, s = _ticket_80(blocks)
        for a, b in zip(v + s, ref_v + ref_s, strict=True):
            np.testing.assert_array_equal(a, b)


def test_split_simulation_run_vs_simulate() -> None:
    """stimulating/test_split_simulation.py: 100 × Run(100) = Simulate(10000)."""
    def spikes(split: bool) -> np.ndarray:
        nest.ResetKernel()
        n = nest.Create("iaf_psc_alpha", params={"I_e": 376.0})
        sr = nest.Create("spike_recorder")
        nest.Connect(n, sr)
        if split:
            with nest.RunManager():
                for _ in range(100):
                    nest.Run(100.0)
        else:
            nest.Simulate(10000.0)
        return np.asarray(sr.get("events", "times"))

    one = spikes(False)
    assert len(one) > 100
    np.testing.assert_array_equal(one, spikes(True))


def _random_network(seed: int, blocks: list[float]) -> tuple[np.ndarray, np.ndarray, float]:
    """A small Brunel-like network: poisson drive, random delays, fixed_indegree."""
    nest.ResetKernel()
    nest.rng_seed = seed
    ex = nest.Create("iaf_psc_alpha", 40, params={"V_m": nest.random.uniform(-70.0, -56.0)})
    inh = nest.Create("iaf_psc_alpha", 10)
    pg = nest.Create("poisson_generator", params={"rate": 15000.0})
    parrots = nest.Create("parrot_neuron", 5)
    sg = nest.Create("spike_generator", params={"spike_times": [3.0, 7.5, 12.0]})
    sr = nest.Create("spike_recorder")
    mm = nest.Create("multimeter", params={"record_from": ["V_m", "I_syn_in"], "interval": 0.5})
    nest.Connect(pg, ex + inh, syn_spec={"weight": 20.0, "delay": 1.5})
    nest.Connect(pg, parrots)
    nest.Connect(parrots, ex, {"rule": "fixed_outdegree", "outdegree": 8},
                 {"weight": 30.0, "delay": nest.random.uniform(0.5, 3.0)})
    nest.Connect(ex, ex + inh, {"rule": "fixed_indegree", "indegree": 4},
                 {"weight": 40.0, "delay": nest.random.uniform(1.5, 4.0)})
    nest.Connect(inh, ex + inh, {"rule": "pairwise_bernoulli", "p": 0.3},
                 {"weight": -120.0, "delay": 1.5})
    nest.Connect(sg, ex[:5], syn_spec={"weight": 500.0})
    nest.Connect(ex + inh + parrots, sr)
    nest.Connect(mm, ex[:3])
    for t in blocks:
        nest.Simulate(t)
    ev = sr.get("events")
    m = mm.get("events")
    spikes = np.stack([ev["senders"], ev["times"]])
    trace = np.stack([m["senders"], m["times"], m["V_m"], m["I_syn_in"]])
    return spikes, trace, nest.biological_time


def test_random_network_split_runs_bit_identical() -> None:
    s1, t1, b1 = _random_network(17, [60.0])
    assert s1.shape[1] > 100
    for blocks in ([30.0, 30.0], [0.1, 0.4, 9.5, 25.0, 25.0], [1.0] * 60):
        s2, t2, b2 = _random_network(17, blocks)
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(t1, t2)
        assert b1 == pytest.approx(b2)


def test_random_network_seed_reproducible() -> None:
    a = _random_network(23, [20.0])
    b = _random_network(23, [20.0])
    c = _random_network(24, [20.0])
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])


def test_runmanager_with_parameter_changes_equals_simulate() -> None:
    """Closed-loop style: set rates between Run calls equals Simulate with the same changes."""
    def run(use_manager: bool) -> np.ndarray:
        nest.ResetKernel()
        pgs = nest.Create("poisson_generator", 4)
        ps = nest.Create("parrot_neuron", 4)
        n = nest.Create("iaf_psc_alpha", params={"I_e": 200.0})
        sr = nest.Create("spike_recorder")
        nest.Connect(pgs, ps, "one_to_one")
        nest.Connect(ps, n, syn_spec={"weight": 80.0})
        nest.Connect(ps + n, sr)
        rates = [[100.0, 2000.0, 50.0, 0.0], [3000.0, 0.0, 0.0, 10.0], [500.0] * 4]
        if use_manager:
            with nest.RunManager():
                for r in rates * 3:
                    pgs.rate = r
                    nest.Run(20.0)
        else:
            for r in rates * 3:
                pgs.rate = r
                nest.Simulate(20.0)
        ev = sr.get("events")
        return np.stack([ev["senders"], ev["times"]])

    a = run(True)
    assert a.shape[1] > 50
    np.testing.assert_array_equal(a, run(False))


# --------------------------------------------------------------------------- phases
def test_run_without_prepare() -> None:
    with pytest.raises(nest.NESTErrors.KernelStateError,
                       match=r"Run\(\) called without Prepare\(\)"):
        nest.Run(1.0)


def test_prepare_twice() -> None:
    nest.Prepare()
    with pytest.raises(nest.NESTErrors.KernelStateError, match=r"Prepare\(\) called twice"):
        nest.Prepare()
    nest.Cleanup()


@pytest.mark.parametrize("call", ["Create", "Connect"])
def test_no_structural_change_inside_runmanager(call: str) -> None:
    n = nest.Create("iaf_psc_alpha", 2)
    with nest.RunManager():
        nest.Run(1.0)
        with pytest.raises(nest.NESTErrors.KernelStateError,
                           match=rf"{call}\(\) cannot be called between Prepare\(\) and "
                                 r"Cleanup\(\); leave the RunManager block"):
            if call == "Create":
                nest.Create("iaf_psc_alpha")
            else:
                nest.Connect(n[0], n[1])
        nest.Run(1.0)
    assert nest.biological_time == pytest.approx(2.0)
    assert nest.network_size == 2


def test_set_delay_inside_runmanager_refused() -> None:
    n = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(n[0], n[1])
    with nest.RunManager(), pytest.raises(nest.NESTErrors.KernelStateError,
                                          match="cannot be called between Prepare"):
        nest.GetConnections().set(delay=1.0)


def test_prepare_run_cleanup_explicit() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(n, sr)
    nest.Prepare()
    assert nest.GetKernelStatus("prepared") is True
    nest.Run(5.0)
    nest.Run(5.0)
    nest.Cleanup()
    assert nest.GetKernelStatus("prepared") is False
    np.testing.assert_allclose(sr.get("events", "times"), [4.8])


def test_reset_kernel_restores_everything() -> None:
    nest.set(resolution=0.2, rng_seed=5)
    nest.SetDefaults("iaf_psc_alpha", {"I_e": 5.0})
    nest.CopyModel("iaf_psc_alpha", "my_iaf")
    nest.Create("iaf_psc_alpha", 3)
    nest.Simulate(1.0)
    nest.ResetKernel()
    assert nest.resolution == 0.1 and nest.rng_seed == 143202461
    assert nest.biological_time == 0.0 and nest.network_size == 0
    assert nest.GetDefaults("iaf_psc_alpha", "I_e") == 0.0
    assert "my_iaf" not in nest.node_models
    assert nest.Create("iaf_psc_alpha").global_id == 1
