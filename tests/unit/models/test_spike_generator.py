"""spike_generator: ports of NEST 3.10 stimulating/test_spike_generator.py (nest-testsuite §3)."""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest


def record_direct(params: dict, t_sim: float = 10.0, delay: float = 1.0) -> np.ndarray:
    """Stamps (steps) that a spike_recorder sees straight from the generator."""
    sg = nest.Create("spike_generator", params=params)
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(sg, sr, syn_spec={"delay": delay})
    nest.Simulate(t_sim)
    return np.asarray(sr.get("events", "times"))


def test_defaults() -> None:
    d = nest.GetDefaults("spike_generator")
    assert list(d["spike_times"]) == [] and list(d["spike_weights"]) == []
    assert list(d["spike_multiplicities"]) == []
    assert d["precise_times"] is False and d["allow_offgrid_times"] is False
    assert d["shift_now_spikes"] is False


def test_check_spike_time_zero_error() -> None:
    sg = nest.Create("spike_generator")
    with pytest.raises(nest.NESTErrors.BadProperty, match="spike time cannot be set to 0"):
        sg.set(spike_times=[0.0])


def test_spike_generator_precise_time_false() -> None:
    sg = nest.Create("spike_generator")
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"Time point 4\.33 is not representable in current resolution"):
        sg.set(spike_times=[4.33])


def test_spike_not_res_multiple() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"Time point 1\.05 is not representable in current resolution"):
        nest.Create("spike_generator", params={"spike_times": [1.0, 1.05, 3.0001]})


@pytest.mark.parametrize(("times", "offgrid", "expected"), [
    ([2.9999, 4.3001], False, [30, 43]),
    ([1.0, 1.9999, 3.0001], False, [10, 20, 30]),
    ([1.0, 1.05, 3.0001], True, [10, 11, 30]),
])
def test_spike_generator_grid_rounding(times: list, offgrid: bool, expected: list) -> None:
    stamps = record_direct({"spike_times": times, "start": 0.0, "stop": 6.0,
                            "allow_offgrid_times": offgrid})
    np.testing.assert_array_equal(stamps, expected)


def test_spike_time_at_simulation_end_time() -> None:
    sg = nest.Create("spike_generator")
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(sg, sr)
    nest.Simulate(10.0)
    sg.spike_times = [10.0001]
    nest.Simulate(10.0)
    assert len(sr.get("events", "times")) == 0


def test_with_shift_now_spikes() -> None:
    sg = nest.Create("spike_generator", params={"shift_now_spikes": True})
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(sg, sr)
    nest.Simulate(10.0)
    sg.spike_times = [10.0001, 11.0001]
    nest.Simulate(10.0)
    np.testing.assert_array_equal(sr.get("events", "times"), [101, 110])


@pytest.mark.parametrize("other", ["allow_offgrid_times", "shift_now_spikes"])
def test_precise_times_exclusive(other: str) -> None:
    sg = nest.Create("spike_generator")
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="precise_times cannot be combined with allow_offgrid_times or "
                             "shift_now_spikes"):
        sg.set({"precise_times": True, other: True})


def test_precise_times_not_supported() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="precise_times=True is not supported"):
        nest.Create("spike_generator", params={"precise_times": True})


def test_set_and_get() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [0.1, 10.0, 10.5, 10.50001]})
    np.testing.assert_allclose(sg.get("spike_times"), [0.1, 10.0, 10.5, 10.5], rtol=0,
                               atol=1e-12)
    sg.set(allow_offgrid_times=True, spike_times=[10.55])
    np.testing.assert_allclose(sg.get("spike_times"), [10.6], atol=1e-12)
    sg2 = nest.Create("spike_generator", params={"shift_now_spikes": True, "spike_times": [0.0]})
    np.testing.assert_allclose(sg2.get("spike_times"), [0.1], atol=1e-12)


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5, 1.0])
def test_window_start_exclusive_stop_inclusive(h: float) -> None:
    """Grid port of ..._precise_times_different_resolution: stamps in (start, stop]."""
    nest.resolution = h
    times = [t for t in (1.0, 5.0, 6.0, 9.0) if round(t / h) * h == pytest.approx(t)]
    sg = nest.Create("spike_generator", params={"start": 5.0, "stop": 6.0, "spike_times": times})
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, sr)
    nest.Simulate(12.0)
    np.testing.assert_allclose(sr.get("events", "times"), [6.0])


def test_window_relative_to_origin() -> None:
    """spike_times and the window are relative to origin."""
    stamps = record_direct({"spike_times": [1.0, 2.0, 3.0], "origin": 5.0, "start": 1.0,
                            "stop": 3.0}, t_sim=12.0)
    np.testing.assert_array_equal(stamps, [70, 80])


def test_origin_change_rewinds() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 2.0]})
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(sg, sr)
    nest.Simulate(5.0)
    sg.origin = 5.0
    nest.Simulate(5.0)
    np.testing.assert_array_equal(sr.get("events", "times"), [10, 20, 60, 70])


def test_spike_arrival_is_time_plus_delay() -> None:
    """A spike at 2.0 with delay 1.0 leaves V_m at −70 up to and including 3.0."""
    sg = nest.Create("spike_generator", params={"spike_times": [2.0]})
    n = nest.Create("iaf_psc_alpha")
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    nest.Connect(sg, n, syn_spec={"weight": 100.0, "delay": 1.0})
    nest.Connect(vm, n)
    nest.Simulate(5.0)
    ev = vm.get("events")
    t, v = np.asarray(ev["times"]), np.asarray(ev["V_m"])
    assert np.all(v[t <= 3.0 + 1e-9] == -70.0)
    assert v[np.isclose(t, 3.1)][0] == pytest.approx(-69.9974, rel=1e-6)


def test_equal_times_are_separate_events() -> None:
    stamps = record_direct({"spike_times": [1.0, 1.0, 2.0]})
    np.testing.assert_array_equal(stamps, [10, 10, 20])


def test_spike_weights_multiply_connection_weight() -> None:
    """Weight factor −1 turns an excitatory connection into an inhibitory event."""
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 2.0],
                                                "spike_weights": [2.0, -1.0]})
    a = nest.Create("iaf_psc_alpha")
    b = nest.Create("iaf_psc_alpha")
    sg_ref = nest.Create("spike_generator", params={"spike_times": [1.0]})
    sg_inh = nest.Create("spike_generator", params={"spike_times": [2.0]})
    nest.Connect(sg, a, syn_spec={"weight": 50.0})
    nest.Connect(sg_ref, b, syn_spec={"weight": 100.0})
    nest.Connect(sg_inh, b, syn_spec={"weight": -50.0})
    nest.Simulate(6.0)
    assert a.get("V_m") == pytest.approx(b.get("V_m"), rel=1e-14)
    assert a.get("I_syn_in") < 0.0


def test_multiplicities_recorded_as_rows() -> None:
    stamps = record_direct({"spike_times": [1.0, 2.0], "spike_multiplicities": [3, 1]})
    np.testing.assert_array_equal(stamps, [10, 10, 10, 20])


@pytest.mark.parametrize(("params", "match"), [
    ({"spike_times": [1.0, 2.0], "spike_weights": [1.0]},
     r"spike_weights must be empty or have one entry per spike \(2\), got 1"),
    ({"spike_times": [1.0], "spike_multiplicities": [1, 2]},
     r"spike_multiplicities must be empty or have one entry per spike \(1\), got 2"),
    ({"spike_times": [1.0], "spike_multiplicities": [-1]},
     "spike_multiplicities must be >= 0"),
    ({"spike_times": [2.0, 1.0]}, "spike_times must be sorted in non-decreasing order"),
    ({"spike_times": [1.0, float("inf")]}, "spike time inf is not finite"),
    ({"spike_times": [1.0, float("nan")]}, "spike_times must not contain nan"),
    ({"start": 3.0, "stop": 2.0},
     r"stop \(2\.0 ms\) must be greater than or equal to start \(3\.0 ms\)"),
])
def test_bad_properties(params: dict, match: str) -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match=match):
        nest.Create("spike_generator", params=params)
    assert nest.GetKernelStatus("network_size") == 0


def test_spike_multiplicities_must_be_integers() -> None:
    with pytest.raises(nest.NESTErrors.TypeMismatch,
                       match="spike_multiplicities must be a list of integers"):
        nest.Create("spike_generator", params={"spike_times": [1.0],
                                               "spike_multiplicities": [1.5]})


def test_spike_times_type() -> None:
    with pytest.raises(nest.NESTErrors.TypeMismatch,
                       match=r"spike_times must be a list of numbers, got 3\.0"):
        nest.Create("spike_generator", params={"spike_times": 3.0})


def test_stepped_simulation() -> None:
    """other/test_stepped_simulation.py ported with iaf_psc_alpha: 3 × Simulate(1) = Simulate(3)."""
    def run(blocks: int) -> tuple[np.ndarray, float]:
        nest.ResetKernel()
        sg = nest.Create("spike_generator", params={"spike_times": [0.4]})
        n = nest.Create("iaf_psc_alpha", params={"V_th": -69.99})
        sr = nest.Create("spike_recorder")
        nest.Connect(sg, n, syn_spec={"weight": 15.0, "delay": 1.0})
        nest.Connect(n, sr)
        for _ in range(blocks):
            nest.Simulate(3.0 / blocks)
        return np.asarray(sr.get("events", "times")), n.get("V_m")

    one, v_one = run(1)
    three, v_three = run(3)
    assert len(one) == 1
    np.testing.assert_array_equal(one, three)
    assert v_one == v_three
