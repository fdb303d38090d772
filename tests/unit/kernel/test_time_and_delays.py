"""Kernel time grid and delays: nest-models.md §1 and the NEST 3.10 tests of nest-testsuite §8."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import spikesim as nest
from spikesim.kernel.timeconv import TimeGrid


def two_neurons():
    return nest.Create("iaf_psc_alpha", 2)


# --------------------------------------------------------------------------- tics and rounding
def test_time_grid_defaults() -> None:
    assert nest.resolution == 0.1
    assert nest.tics_per_ms == 1000.0
    assert nest.tics_per_step == 100
    assert nest.ms_per_tic == 0.001


@pytest.mark.parametrize(("h", "t_ref", "steps"), [
    (0.1, 0.3, 3), (0.1, 0.25, 3), (0.1, 0.04, 1), (0.1, 0.3000004, 3), (0.2, 0.5, 3),
    (0.1, 0.0, 0), (0.1, 2.0, 20),
])
def test_duration_rounds_up(h: float, t_ref: float, steps: int) -> None:
    assert TimeGrid(h).duration_steps(t_ref) == steps


@pytest.mark.parametrize(("h", "delay", "steps"), [
    (0.2, 1.25, 6), (0.1, 0.05, 1), (0.1, 0.06, 1), (0.1, 0.04, 0), (1.0, 1.5, 2),
    (1.0, 1.49, 1), (0.1, 3.3, 33),
])
def test_delay_rounds_to_nearest_half_up(h: float, delay: float, steps: int) -> None:
    assert TimeGrid(h).delay_steps(delay) == steps


def test_reported_times_are_tics_times_ms_per_tic() -> None:
    g = TimeGrid(0.1)
    assert g.steps_to_ms(137) == 13700 * 0.001 == 13.700000000000001
    n = two_neurons()
    nest.Connect(n[0], n[1], syn_spec={"delay": 3.3})
    assert nest.GetConnections().delay == 3.3000000000000003


def test_delay_rounding_in_connection() -> None:
    nest.resolution = 0.2
    n = two_neurons()
    nest.Connect(n[0], n[1], syn_spec={"delay": 1.25})
    assert nest.GetConnections().delay == pytest.approx(1.2, abs=1e-12)


def test_resolution_not_whole_tics() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"resolution 0\.00015 ms is not a whole number of tics "
                             r"\(tics_per_ms = 1000\.0\)"):
        nest.resolution = 0.00015
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"resolution must be a positive number of ms, got -0\.1"):
        nest.resolution = -0.1
    assert nest.resolution == 0.1


def test_tics_per_ms_with_resolution() -> None:
    nest.set(tics_per_ms=10000.0, resolution=0.0001)
    assert nest.resolution == pytest.approx(0.0001) and nest.tics_per_step == 1
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="tics_per_ms must be set together with resolution"):
        nest.set(tics_per_ms=1000.0)


def test_resolution_fixed_after_create_and_simulate() -> None:
    nest.Simulate(1.0)
    with pytest.raises(nest.NESTErrors.KernelException,
                       match="Network has been simulated: time representation cannot be "
                             "changed"):
        nest.resolution = 0.2
    nest.ResetKernel()
    nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.KernelException,
                       match="Nodes have already been created: time representation cannot be "
                             "changed"):
        nest.resolution = 0.2


def test_simulate_time_must_be_multiple_of_resolution() -> None:
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match=r"The simulation time must be a multiple of the simulation "
                             r"resolution \(got 1\.05 ms, resolution 0\.1 ms\)"):
        nest.Simulate(1.05)
    with pytest.raises(nest.NESTErrors.BadParameter,
                       match=r"Simulate: t must be finite and >= 0 ms, got -1\.0"):
        nest.Simulate(-1.0)
    with pytest.raises(nest.NESTErrors.BadParameter, match="t must be a number of ms, got 'a'"):
        nest.Simulate("a")
    assert nest.biological_time == 0.0


def test_biological_time_advances() -> None:
    nest.Simulate(12.3)
    assert nest.biological_time == pytest.approx(12.3, abs=1e-12)
    nest.Simulate(0.0)
    assert nest.biological_time == pytest.approx(12.3, abs=1e-12)


# --------------------------------------------------------------------------- NEST §8 tests
def test_delay_check() -> None:
    """connect/test_delay_check.py."""
    nest.SetDefaults("static_synapse", {"delay": 2.0})
    assert (nest.min_delay, nest.max_delay) == (0.1, 0.1)
    n = two_neurons()
    nest.Connect(n[0], n[1])
    assert (nest.min_delay, nest.max_delay) == (2.0, 2.0)
    nest.Connect(n[0], n[1], syn_spec={"delay": 1.0})
    assert (nest.min_delay, nest.max_delay) == (1.0, 2.0)
    nest.Connect(n[0], n[1], syn_spec={"delay": 6.0})
    assert (nest.min_delay, nest.max_delay) == (1.0, 6.0)
    nest.GetConnections()[0].set(delay=0.1)
    assert nest.min_delay == pytest.approx(0.1) and nest.max_delay == 6.0


def test_min_max_delay() -> None:
    """other/test_min_max_delay.py."""
    n = nest.Create("iaf_psc_alpha", 4)
    for i, d in enumerate((2.5, 314.1, 311.6)):
        nest.Connect(n[i], n[i + 1], syn_spec={"delay": d})
    assert nest.min_delay == pytest.approx(2.5) and nest.max_delay == pytest.approx(314.1)


def test_set_delay_extrema() -> None:
    """synapses/test_set_delay_extrema.py."""
    nest.set(resolution=0.1, min_delay=0.1, max_delay=2.0)
    n = nest.Create("iaf_psc_alpha", 3)
    nest.Connect(n[0], n[1], syn_spec={"delay": 0.5})
    nest.Connect(n[1], n[2], syn_spec={"delay": 1.0})
    nest.Simulate(1.0)
    assert nest.min_delay == pytest.approx(0.1) and nest.max_delay == pytest.approx(2.0)


def test_default_delays_weights() -> None:
    """connect/test_default_delays_weights.py."""
    n = two_neurons()
    nest.Connect(n[0], n[1])
    c = nest.GetConnections()
    assert c.weight == 1.0 and c.delay == 1.0
    nest.Connect(n[1], n[0], syn_spec={"weight": 15.5, "delay": 23.4})
    c = nest.GetConnections(n[1])
    assert c.weight == 15.5 and c.delay == pytest.approx(23.4)
    nest.SetDefaults("static_synapse", {"weight": 17.3, "delay": 10.1})
    nest.Connect(n[0], n[0])
    c = nest.GetConnections(n[0], n[0])
    assert c.weight == 17.3 and c.delay == pytest.approx(10.1)


def test_delay_after_resolution_change_finer() -> None:
    """connect/test_delay_after_res_change.py::test_change_to_high_resolution."""
    nest.set(resolution=0.1, min_delay=2.1, max_delay=12.3)
    nest.resolution = 0.001
    nest.SetDefaults("static_synapse", {"delay": 3.5})
    assert nest.min_delay == pytest.approx(2.1) and nest.max_delay == pytest.approx(12.3)
    assert nest.GetDefaults("static_synapse")["delay"] == pytest.approx(3.5)


def test_delay_after_resolution_change_coarser_extrema() -> None:
    """min_delay rounds down and max_delay up when the resolution becomes coarser."""
    nest.set(resolution=0.1, min_delay=2.1, max_delay=12.3)
    nest.resolution = 1.0
    assert nest.min_delay == 2.0 and nest.max_delay == 13.0


def test_change_tics_per_ms_keeps_delays() -> None:
    nest.set(tics_per_ms=10000.0, resolution=0.001, min_delay=2.1, max_delay=12.3)
    nest.SetDefaults("static_synapse", {"delay": 3.5})
    assert nest.min_delay == pytest.approx(2.1) and nest.max_delay == pytest.approx(12.3)
    assert nest.GetDefaults("static_synapse")["delay"] == pytest.approx(3.5)


def test_ticket_949_delay_below_resolution() -> None:
    n = two_neurons()
    with pytest.raises(nest.NESTErrors.BadDelay,
                       match=r"Delay 0\.04 ms is invalid: Delay must be greater than or equal "
                             r"to resolution \(0\.1 ms\)"):
        nest.Connect(n[0], n[1], syn_spec={"delay": 0.04})
    assert nest.num_connections == 0
    nest.Connect(n[0], n[1], syn_spec={"delay": 0.05})
    assert nest.GetConnections().delay == pytest.approx(0.1)


def test_bad_delay_values() -> None:
    n = two_neurons()
    with pytest.raises(nest.NESTErrors.BadDelay,
                       match="a delay must be a finite number of ms"):
        nest.Connect(n[0], n[1], syn_spec={"delay": float("inf")})
    with pytest.raises(nest.NESTErrors.BadDelay, match="Delay must be greater than or equal"):
        nest.SetDefaults("static_synapse", {"delay": 0.04})
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"static_synapse: delay must be > 0 ms, got 0\.0"):
        nest.SetDefaults("static_synapse", {"delay": 0.0})
    assert nest.GetDefaults("static_synapse", "delay") == 1.0


@pytest.mark.statistical
def test_ticket_903_delays_rounded_not_up() -> None:
    """h = 1.0, delays from U(1.1, 1.9): only 1 and 2 steps, about half each.

    False-failure rate chosen up front: two-sided binomial test at α = 1e-4.
    """
    nest.resolution = 1.0
    n = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(n[0], n[1], {"rule": "fixed_total_number", "N": 2000},
                 {"delay": nest.random.uniform(1.1, 1.9)})
    d = np.asarray(nest.GetConnections().delay)
    assert set(np.unique(d)) == {1.0, 2.0}
    assert stats.binomtest(int(np.sum(d == 1.0)), len(d), 0.5).pvalue > 1e-4


# --------------------------------------------------------------------------- extrema rules
def test_extrema_fixed_after_simulate() -> None:
    n = two_neurons()
    nest.Connect(n[0], n[1], syn_spec={"delay": 1.0})
    nest.Simulate(1.0)
    with pytest.raises(nest.NESTErrors.BadDelay,
                       match=r"Delay 2\.0 ms lies outside the delay range \[1\.0, 1\.0\] ms "
                             r"\(fixed after the first simulation\)"):
        nest.Connect(n[0], n[1], syn_spec={"delay": 2.0})
    with pytest.raises(nest.NESTErrors.BadDelay, match="outside the delay range"):
        nest.GetConnections()[0].set(delay=0.5)
    assert nest.GetConnections().delay == 1.0
    with pytest.raises(nest.NESTErrors.KernelException,
                       match="min_delay and max_delay cannot be changed after the network has "
                             "been simulated"):
        nest.set(min_delay=0.5)


def test_explicit_extrema_refuse_outside_delays() -> None:
    nest.set(min_delay=0.5, max_delay=2.0)
    n = two_neurons()
    with pytest.raises(nest.NESTErrors.BadDelay, match=r"\(set explicitly\)"):
        nest.Connect(n[0], n[1], syn_spec={"delay": 3.0})
    with pytest.raises(nest.NESTErrors.BadDelay, match=r"\(set explicitly\)"):
        nest.Connect(n[0], n[1], syn_spec={"delay": 0.2})
    nest.Connect(n[0], n[1], syn_spec={"delay": 1.0})
    assert (nest.min_delay, nest.max_delay) == (0.5, 2.0)


def test_set_extrema_errors() -> None:
    with pytest.raises(nest.NESTErrors.BadDelay,
                       match=r"max_delay \(0\.2 ms\) must be >= min_delay \(0\.5 ms\)"):
        nest.set(min_delay=0.5, max_delay=0.2)
    with pytest.raises(nest.NESTErrors.BadDelay,
                       match=r"min_delay 0\.01 ms is invalid: it must be at least the "
                             r"resolution \(0\.1 ms\)"):
        nest.set(min_delay=0.01, max_delay=1.0)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="Both min_delay and max_delay have to be specified"):
        nest.set(max_delay=2.0)
    n = two_neurons()
    nest.Connect(n[0], n[1], syn_spec={"delay": 3.0})
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"Connections already exist\. Please call ResetKernel first"):
        nest.set(min_delay=0.5, max_delay=4.0)


@pytest.mark.parametrize(("h", "lo", "hi", "read_lo", "read_hi"), [
    (0.2, 0.7, 2.0, 0.6, 2.0), (0.1, 0.89, 2.0, 0.8, 2.0), (0.3, 0.9, 6.9, 0.9, 7.2),
    (0.3, 0.9, 7.0, 0.9, 7.2), (0.25, 0.6, 3.1, 0.5, 3.25), (0.2, 0.6, 2.0, 0.6, 2.0),
    (0.3, 9.3, 9.3, 9.3, 9.3), (0.3, 17.1, 17.1, 17.1, 17.1), (0.3, 37.2, 37.2, 37.2, 37.2),
])
def test_explicit_extrema_round_as_nest(h, lo, hi, read_lo, read_hi) -> None:
    """NEST 3.10 read-backs (live NEST): min_delay rounds down, max_delay up (ms_stamp)."""
    nest.set(resolution=h)
    nest.set(min_delay=lo, max_delay=hi)
    assert nest.min_delay == pytest.approx(read_lo) and nest.max_delay == pytest.approx(read_hi)


def test_set_delay_keeps_the_extrema_as_a_high_water_mark() -> None:
    """As NEST: set(delay=...) widens the extrema but never narrows them."""
    n = two_neurons()
    nest.Connect(n[0], n[1], syn_spec={"delay": 2.0})
    nest.GetConnections().set(delay=0.1)
    assert (nest.min_delay, nest.max_delay) == (0.1, 2.0)
    nest.GetConnections().set(delay=4.0)
    assert (nest.min_delay, nest.max_delay) == (0.1, 4.0)


@pytest.mark.parametrize("delay", [0.1, 0.7, 1.0, 2.3, 5.0])
def test_arrival_is_stamp_plus_delay(delay: float) -> None:
    """Parrot output time = input stamp + delay, for delays around min_delay."""
    nest.set(min_delay=0.1, max_delay=5.0)
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 1.3]})
    p = nest.Create("parrot_neuron")
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(sg, p, syn_spec={"delay": delay})
    nest.Connect(p, sr)
    nest.Simulate(10.0)
    d = round(delay / 0.1)
    np.testing.assert_array_equal(sr.get("events", "times"), [10 + d, 13 + d])


def test_ring_buffer_wraparound_long_run() -> None:
    """Many spikes through mixed delays: every spike arrives exactly once at stamp + delay."""
    times = np.round(np.arange(0.1, 200.0, 0.7), 1)
    sg = nest.Create("spike_generator", params={"spike_times": times})
    ps = nest.Create("parrot_neuron", 3)
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    for p, d in zip(ps, (0.1, 1.7, 4.2), strict=True):
        nest.Connect(sg, p, syn_spec={"delay": d})
    nest.Connect(ps, sr)
    nest.Simulate(210.0)
    ev = sr.get("events")
    base = np.round(times / 0.1).astype(int)
    for p, d in zip(ps.tolist(), (1, 17, 42), strict=True):
        np.testing.assert_array_equal(ev["times"][ev["senders"] == p], base + d)


def test_longest_delay_is_16_bit() -> None:
    """Delays are stored as 16-bit step counts: 32767 steps connect, one more is refused
    with the limit in ms, never wrapped."""
    a, b = nest.Create("parrot_neuron", 2)
    nest.Connect(a, b, syn_spec={"delay": 3276.7})
    with pytest.raises(nest.NESTErrors.BadDelay, match=r"3276.8 ms is too long.*32767 steps"):
        nest.Connect(a, b, syn_spec={"delay": 3276.8})
    conns = nest.GetConnections(a, b)
    with pytest.raises(nest.NESTErrors.BadDelay, match="too long"):
        conns.set(delay=5000.0)
    assert conns.get("delay") == pytest.approx(3276.7, abs=1e-9)  # NEST: 3276.7000000000003
