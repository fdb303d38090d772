"""dc_generator: ports of NEST 3.10 tests (nest-testsuite.md §2) and the SLI tables of §9."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import spikesim as nest


def vm_trace(vm: nest.NodeCollection) -> dict[int, float]:
    """V_m keyed by time in units of 0.1 ms (common grid of all tested resolutions)."""
    ev = vm.get("events")
    return {round(t * 10): v for t, v in zip(ev["times"], ev["V_m"], strict=True)}


def dc_neuron(h: float, dc_params: dict, delay: float, t_sim: float) -> dict[int, float]:
    nest.ResetKernel()
    nest.resolution = h
    dc = nest.Create("dc_generator", params={"amplitude": 1000.0, **dc_params})
    n = nest.Create("iaf_psc_alpha")
    vm = nest.Create("voltmeter", params={"interval": h})
    nest.Connect(dc, n, syn_spec={"delay": delay})
    nest.Connect(vm, n, syn_spec={"delay": delay})
    nest.Simulate(t_sim)
    return vm_trace(vm)


def test_defaults() -> None:
    d = nest.GetDefaults("dc_generator")
    assert d["amplitude"] == 0.0 and d["start"] == 0.0 and d["origin"] == 0.0
    assert d["stop"] == sys.float_info.max  # NEST's "never"
    assert d["recordables"] == ["I"]


def test_iaf_dc_sli_table() -> None:
    """SLI test_iaf_dc: start 0, delay h → current from d + h (V moves at step 3)."""
    tr = dc_neuron(0.1, {}, 0.1, 2.0)
    expected = [-70.0, -70.0, -69.602, -69.2079, -68.8178, -68.4316, -68.0492, -67.6706,
                -67.2958, -66.9247, -66.5572, -66.1935, -65.8334, -65.4768, -65.1238, -64.7743]
    for step, v in enumerate(expected, start=1):
        assert tr[step] == pytest.approx(v, rel=1e-6), step
    assert tr[1] == tr[2] == -70.0


ALIGNED = {30: -70.0, 31: -69.602, 32: -69.2079, 35: -68.0492, 40: -66.1935, 42: -65.4768}


def _check_common(tr: dict[int, float], table: dict[int, float]) -> None:
    checked = 0
    for k, v in table.items():
        if k in tr:
            assert tr[k] == pytest.approx(v, rel=1e-6), k / 10
            checked += 1
    assert checked >= 2
    for k in tr:
        if k <= 30:
            assert tr[k] == -70.0, k / 10


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5, 1.0])
def test_iaf_dc_aligned_delay(h: float) -> None:
    """start 2.0, delay 1.0: current visible from 3.0 at every resolution."""
    _check_common(dc_neuron(h, {"start": 2.0}, 1.0, 6.0), ALIGNED)


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5, 1.0])
def test_iaf_dc_aligned_stop(h: float) -> None:
    """stop 4.0: the current acts over (3.0, 5.0], then V decays."""
    table = {**ALIGNED, 45: -64.4283, 48: -63.4108, 50: -62.7492, 51: -62.8214,
             55: -63.1029, 60: -63.4392}
    _check_common(dc_neuron(h, {"start": 2.0, "stop": 4.0}, 1.0, 8.0), table)


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5, 1.0])
def test_iaf_dc_aligned(h: float) -> None:
    """start = 3.0 − h with delay h: the same output as the aligned-delay case."""
    _check_common(dc_neuron(h, {"start": 3.0 - h}, h, 6.0), ALIGNED)


def test_dcgen_versus_i_e() -> None:
    """dc (start 99, delay 1) acts exactly like setting I_e at t = 100."""
    n1, n2 = nest.Create("iaf_psc_alpha", 2)
    dc = nest.Create("dc_generator", params={"amplitude": 123.456, "start": 99.0})
    vm1 = nest.Create("voltmeter", params={"interval": 0.1})
    vm2 = nest.Create("voltmeter", params={"interval": 0.1})
    nest.Connect(dc, n1)
    nest.Connect(vm1, n1)
    nest.Connect(vm2, n2)
    nest.Simulate(100.0)
    n2.I_e = 123.456
    nest.Simulate(300.0)
    v1, v2 = vm1.get("events", "V_m"), vm2.get("events", "V_m")
    assert len(v1) == len(v2) == 3990
    np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-12)
    assert np.max(v1) > -70.0 + 4.0


def test_current_recording() -> None:
    """Recorded I: as many samples as V_m, amplitude in [start+origin, stop+origin), else 0."""
    dc = nest.Create("dc_generator", params={"amplitude": 200.0, "origin": 5.0, "start": 2.5,
                                             "stop": 40.0})
    n = nest.Create("iaf_psc_alpha")
    mm_i = nest.Create("multimeter", params={"interval": 0.1, "record_from": ["I"]})
    mm_v = nest.Create("multimeter", params={"interval": 0.1, "record_from": ["V_m"]})
    nest.Connect(dc, n)
    nest.Connect(mm_i, dc)
    nest.Connect(mm_v, n)
    nest.Simulate(50.0)
    ev = mm_i.get("events")
    t, i = np.asarray(ev["times"]), np.asarray(ev["I"])
    assert len(i) == len(mm_v.get("events", "V_m")) > 0
    on = (t >= 7.5 - 1e-9) & (t < 45.0 - 1e-9)
    assert np.all(i[on] == 200.0)
    assert np.all(i[~on] == 0.0)
    assert on.sum() == 375


def test_window_start_stop_delay_edges() -> None:
    """start 10, stop 40, delay 0.1: V first changes at 10.2; last acting step ends at 40.1."""
    dc = nest.Create("dc_generator", params={"amplitude": 500.0, "start": 10.0, "stop": 40.0})
    n = nest.Create("iaf_psc_alpha", params={"V_th": 1e9})
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    nest.Connect(dc, n, syn_spec={"delay": 0.1})
    nest.Connect(vm, n)
    nest.Simulate(45.0)
    tr = vm_trace(vm)
    assert tr[101] == -70.0 and tr[102] > -70.0
    dv = np.diff([tr[k] for k in range(395, 410)])
    # rising while the current acts (up to 40.1), decaying afterwards
    assert np.all(dv[: 401 - 395] > 0) and np.all(dv[401 - 395:] < 0)


def test_weight_scales_current() -> None:
    dc = nest.Create("dc_generator", params={"amplitude": 500.0})
    a, b = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(dc, a, syn_spec={"weight": 2.0})
    nest.Connect(dc, b)
    b.I_e = 500.0  # dc 500 + I_e 500 on b; dc 2·500 on a (a starts one delay + h later)
    nest.Simulate(1.2)
    va = a.get("V_m")
    # start 0, delay 1.0: V first changes at d + 2h = 1.2, by one step of 2·500 pA
    assert va == pytest.approx(-70.0 + 1000.0 * 3.9800665003327787e-04, abs=1e-12)


def dc_free_v(current: float, steps: int) -> float:
    """V_m of a default neuron after ``steps`` steps of constant current, from rest."""
    return -70.0 + current * 10.0 / 250.0 * -np.expm1(-steps * 0.1 / 10.0)


def test_amplitude_change_between_runs() -> None:
    dc = nest.Create("dc_generator", params={"amplitude": 0.0})
    n = nest.Create("iaf_psc_alpha")
    nest.Connect(dc, n, syn_spec={"delay": 0.1})
    nest.Simulate(5.0)
    assert n.get("V_m") == -70.0
    dc.amplitude = 1000.0
    nest.Simulate(2.0)
    # the new amplitude is sent from step 50 on: V changes from 5.0 + d + 2h = 5.3 on
    # (18 steps by 7.0; checked against NEST 3.10: -63.41080845645088)
    assert n.get("V_m") == pytest.approx(dc_free_v(1000.0, 18), rel=1e-12)


def test_stop_before_start_refused() -> None:
    dc = nest.Create("dc_generator")
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"dc_generator: stop \(1\.0 ms\) must be greater than or equal to "
                             r"start \(2\.0 ms\)"):
        dc.set(start=2.0, stop=1.0)
    assert dc.get("start") == 0.0


@pytest.mark.parametrize("key", ["start", "stop", "origin"])
def test_off_grid_window_refused_when_set_as_nest(key: str) -> None:
    message = (rf"dc_generator: {key} must be a multiple of the simulation resolution "
               r"\(0\.1 ms\), got 0\.05 ms")
    with pytest.raises(nest.NESTErrors.BadProperty, match=message):
        nest.Create("dc_generator", params={key: 0.05})
    dc = nest.Create("dc_generator")
    with pytest.raises(nest.NESTErrors.BadProperty, match=message):
        dc.set({key: 0.05})
    with pytest.raises(nest.NESTErrors.BadProperty, match=message):
        nest.SetDefaults("dc_generator", {key: 0.05})
    assert dc.get(key) == (1.7976931348623157e308 if key == "stop" else 0.0)
    dc.set({key: 0.3, "stop": float("inf")})  # on the grid, and infinity, are fine


def test_dc_cannot_drive_parrot() -> None:
    dc = nest.Create("dc_generator")
    p = nest.Create("parrot_neuron")
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="dc_generator cannot send current to parrot_neuron"):
        nest.Connect(dc, p)


def test_generator_cannot_receive() -> None:
    n = nest.Create("iaf_psc_alpha")
    dc = nest.Create("dc_generator")
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="dc_generator cannot receive spikes or currents"):
        nest.Connect(n, dc)
