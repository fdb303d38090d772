"""iaf_psc_alpha: ports of NEST 3.10's own tests (nest-testsuite.md §1, §9) and the model spec.

Tabulated values come from NEST's test files and are compared with NEST's tolerances
(rtol 1e-6 for the printed tables; 1e-12 where NEST compares with an analytic formula).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, special

import spikesim as nest

E = math.e


def trace(vm: nest.NodeCollection, key: str = "V_m") -> dict[int, float]:
    """Recorded values keyed by sample step (round(t/h))."""
    h = nest.resolution
    ev = vm.get("events")
    return {round(t / h): v for t, v in zip(ev["times"], ev[key], strict=True)}


def at(tr: dict[int, float], t_ms: float) -> float:
    return tr[round(t_ms / nest.resolution)]


def spike_times(sr: nest.NodeCollection) -> np.ndarray:
    return np.asarray(sr.get("events", "times"), dtype=float)


def psp_alpha(t: np.ndarray, w: float, tau_m: float, tau_s: float, c_m: float) -> np.ndarray:
    """Analytic PSP of an alpha PSC of peak ``w`` from t = 0 (NEST test_iaf_psc_alpha_1to2)."""
    b = 1.0 / tau_s - 1.0 / tau_m
    return w * E / (tau_s * c_m) * (
        (np.exp(-t / tau_m) - np.exp(-t / tau_s)) / b**2 - t * np.exp(-t / tau_s) / b
    )


# --------------------------------------------------------------------------- defaults, state
def test_defaults_match_nest() -> None:
    d = nest.GetDefaults("iaf_psc_alpha")
    expected = {"E_L": -70.0, "C_m": 250.0, "tau_m": 10.0, "t_ref": 2.0, "V_th": -55.0,
                "V_reset": -70.0, "tau_syn_ex": 2.0, "tau_syn_in": 2.0, "I_e": 0.0,
                "V_m": -70.0, "tau_minus": 20.0}
    for k, v in expected.items():
        assert d[k] == v, k
    assert d["V_min"] == -math.inf
    assert set(d["recordables"]) == {"V_m", "I_syn_ex", "I_syn_in"}
    n = nest.Create("iaf_psc_alpha")
    assert n.get("I_syn_ex") == 0.0 and n.get("I_syn_in") == 0.0


# --------------------------------------------------------------------------- test_iaf_psc_alpha.py
def test_iaf_psc_alpha_basic() -> None:
    """dc 1000 pA from t = 0 through delay 0.1: onset at 0.3, spike at 5.0, clamp, recovery."""
    dc = nest.Create("dc_generator", params={"amplitude": 1000.0})
    n = nest.Create("iaf_psc_alpha")
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    sr = nest.Create("spike_recorder")
    nest.Connect(dc, n, syn_spec={"delay": 0.1})
    nest.Connect(vm, n)
    nest.Connect(n, sr)
    nest.Simulate(8.0)
    tr = trace(vm)
    table = {0.1: -70.0, 0.2: -70.0, 0.3: -69.602, 0.4: -69.2079, 0.5: -68.8178,
             1.0: -66.9247, 4.5: -56.0204, 4.9: -55.0001, 7.1: -69.602, 7.9: -66.5572}
    for t in np.arange(50, 71) / 10:
        table[float(t)] = -70.0
    for t, v in table.items():
        assert at(tr, t) == pytest.approx(v, rel=1e-6), t
    assert at(tr, 0.1) == -70.0 and at(tr, 0.2) == -70.0
    np.testing.assert_allclose(spike_times(sr), [5.0])


def test_iaf_psc_alpha_i0() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    sr = nest.Create("spike_recorder")
    nest.Connect(vm, n)
    nest.Connect(n, sr)
    nest.Simulate(8.0)
    tr = trace(vm)
    table = {0.1: -69.602, 0.5: -68.0492, 4.3: -56.0204, 4.7: -55.0001,
             4.8: -70.0, 4.9: -70.0, 5.0: -70.0}
    for t, v in table.items():
        assert at(tr, t) == pytest.approx(v, rel=1e-6), t
    np.testing.assert_allclose(spike_times(sr), [4.8])


def _run_i0_refractory(h: float) -> tuple[dict[int, float], np.ndarray]:
    nest.ResetKernel()
    nest.resolution = h
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1450.0})
    vm = nest.Create("voltmeter", params={"interval": h})
    sr = nest.Create("spike_recorder")
    nest.Connect(vm, n)
    nest.Connect(n, sr)
    nest.Simulate(8.0)
    ev = vm.get("events")
    return ({round(t * 10): v for t, v in zip(ev["times"], ev["V_m"], strict=True)},
            spike_times(sr))


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5, 1.0])
def test_iaf_psc_alpha_i0_refractory(h: float) -> None:
    """Spike at 3.0 on every grid; traces agree at the shared sample times."""
    ref, _ = _run_i0_refractory(0.1)
    for t, v in {0.1: -69.4229, 2.9: -55.3993, 5.1: -69.4229, 6.9: -59.9636}.items():
        assert ref[round(t * 10)] == pytest.approx(v, rel=1e-6)
    for k in range(30, 51):
        assert ref[k] == -70.0
    tr, spikes = _run_i0_refractory(h)
    assert spikes[0] == pytest.approx(3.0, abs=1e-12)
    common = [k for k in tr if k <= 69]
    assert len(common) >= 6
    for k in common:
        assert tr[k] == pytest.approx(ref[k], rel=1e-6), k / 10


# ------------------------------------------------------------------------ test_iaf_psc_alpha_1to2
@pytest.mark.parametrize(("h", "min_delay"),
                         [(0.1, 1.0), (0.2, 1.0), (0.5, 1.0), (1.0, 1.0),
                          (0.1, 0.1), (0.1, 0.2), (0.1, 0.5)])
def test_1to2(h: float, min_delay: float) -> None:
    nest.set(resolution=h, min_delay=min_delay, max_delay=1.0)
    n1 = nest.Create("iaf_psc_alpha", params={"I_e": 1450.0})
    n2 = nest.Create("iaf_psc_alpha")
    vm = nest.Create("voltmeter", params={"interval": h})
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(n1, n2, syn_spec={"weight": 100.0, "delay": 1.0})
    nest.Connect(vm, n2, syn_spec={"delay": min_delay})
    nest.Connect(n1, sr)
    nest.Simulate(8.0)
    np.testing.assert_array_equal(sr.get("events", "times"), [round(3 / h), round(8 / h)])
    ev = vm.get("events")
    t, v = np.asarray(ev["times"]), np.asarray(ev["V_m"])
    assert len(t) >= round(7 / h)
    before = t <= 4.0 + 1e-9
    assert np.all(v[before] == -70.0)
    expected = -70.0 + psp_alpha(t[~before] - 4.0, 100.0, 10.0, 2.0, 250.0)
    np.testing.assert_allclose(v[~before], expected, rtol=1e-12)


def test_1to2_default_delay_and_explicit_tau() -> None:
    """SLI test_iaf_1to2_default_delay / _ex: default delay 1.0 and explicit tau_syn_ex."""
    n1 = nest.Create("iaf_psc_alpha", params={"I_e": 1450.0})
    n2 = nest.Create("iaf_psc_alpha", params={"tau_syn_ex": 2.0})
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    nest.Connect(n1, n2, syn_spec={"weight": 100.0})
    nest.Connect(vm, n2)
    nest.Simulate(9.0)
    ev = vm.get("events")
    t, v = np.asarray(ev["times"]), np.asarray(ev["V_m"])
    after = t > 4.0 + 1e-9
    assert np.all(v[~after] == -70.0)
    np.testing.assert_allclose(v[after], -70 + psp_alpha(t[after] - 4.0, 100, 10, 2, 250),
                               rtol=1e-12)


# --------------------------------------------------------------------------- PSP shape tests
def _lambert_t_max(tau_m: float, tau_s: float) -> float:
    a = tau_m / tau_s
    b = 1.0 / tau_s - 1.0 / tau_m
    return (1.0 / b) * (-special.lambertw(-math.exp(-1.0 / a) / a, k=-1).real - 1.0 / a)


def test_iaf_psc_alpha_fudge() -> None:
    """Weight 1/v_max (Lambert-W peak time) gives a 1 mV PSP peaking at t_max + 0.2."""
    tau_m, tau_s, c_m = 20.0, 0.5, 250.0
    t_max = _lambert_t_max(tau_m, tau_s)
    v_max = float(psp_alpha(np.array([t_max]), 1.0, tau_m, tau_s, c_m)[0])
    n = nest.Create("iaf_psc_alpha", params={"tau_m": tau_m, "tau_syn_ex": tau_s,
                                             "tau_syn_in": tau_s, "C_m": c_m})
    sg = nest.Create("spike_generator", params={"spike_times": [0.1]})
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    nest.Connect(sg, n, syn_spec={"weight": 1.0 / v_max, "delay": 0.1})
    nest.Connect(vm, n)
    nest.Simulate(20.0)
    ev = vm.get("events")
    v = np.asarray(ev["V_m"]) - (-70.0)
    i = int(np.argmax(v))
    assert v[i] == pytest.approx(1.0, abs=1e-4)
    assert ev["times"][i] == pytest.approx(t_max + 0.2, abs=0.05)


def test_iaf_psp_peak_lambert_formula() -> None:
    """Math check of NEST's test_iaf_psp_peak: Lambert-W peak = root of dPSP/dt."""
    tau_m, tau_s = 20.0, 0.5
    t_max = _lambert_t_max(tau_m, tau_s)

    def dpsp(t: float) -> float:
        return float(np.gradient(psp_alpha(np.array([t - 1e-6, t, t + 1e-6]), 1, tau_m,
                                           tau_s, 1.0), 1e-6)[1])

    def dpsp_exact(t: float) -> float:
        b = 1 / tau_s - 1 / tau_m
        return ((-np.exp(-t / tau_m) / tau_m + np.exp(-t / tau_s) / tau_s) / b**2
                - (np.exp(-t / tau_s) - t * np.exp(-t / tau_s) / tau_s) / b)

    root = optimize.brentq(dpsp_exact, 0.01, 10.0, xtol=1e-14)
    assert abs(root - t_max) < 1e-10
    assert abs(dpsp(t_max)) < 1e-6


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5, 1.0])
def test_iaf_psp(h: float) -> None:
    """One spike at 2.0 (window (1, 3]) → weight 100, delay 1: PSP independent of h."""
    nest.resolution = h
    sg = nest.Create("spike_generator", params={"spike_times": [2.0], "start": 1.0, "stop": 3.0})
    n = nest.Create("iaf_psc_alpha")
    vm = nest.Create("voltmeter", params={"interval": h})
    nest.Connect(sg, n, syn_spec={"weight": 100.0, "delay": 1.0})
    nest.Connect(vm, n)
    nest.Simulate(7.0)
    tr = {round(t * 10): v for t, v in zip(vm.get("events", "times"), vm.get("events", "V_m"),
                                           strict=True)}
    for k, v in tr.items():
        if k <= 30:
            assert v == -70.0, k / 10
    table = {3.1: -69.9974, 3.2: -69.9899, 3.3: -69.9781, 3.5: -69.9434, 4.0: -69.8108,
             4.5: -69.6435, 5.0: -69.4681, 5.7: -69.2383}
    checked = 0
    for t, v in table.items():
        if round(t * 10) in tr:
            assert tr[round(t * 10)] == pytest.approx(v, rel=1e-6), t
            checked += 1
    assert checked >= 1
    assert min(tr) == round(h * 10)


def test_iaf_psp_normalized() -> None:
    """h = 0.001: a weight of 1/peak gives a maximum of exactly 1 mV above rest."""
    nest.resolution = 0.001
    tau_m, tau_s = 20.0, 0.5
    p = {"tau_m": tau_m, "tau_syn_ex": tau_s, "tau_syn_in": tau_s, "C_m": 1.0, "E_L": 0.0,
         "V_reset": 0.0, "V_th": 15.0, "V_m": 0.0}
    t_peak = optimize.minimize_scalar(lambda t: -psp_alpha(np.array([t]), 1, tau_m, tau_s,
                                                           1.0)[0],
                                      bounds=(0.01, 10.0), method="bounded",
                                      options={"xatol": 1e-12}).x
    peak = float(psp_alpha(np.array([t_peak]), 1.0, tau_m, tau_s, 1.0)[0])
    n = nest.Create("iaf_psc_alpha", params=p)
    sg = nest.Create("spike_generator", params={"spike_times": [2.0]})
    vm = nest.Create("voltmeter", params={"interval": 0.001})
    nest.Connect(sg, n, syn_spec={"weight": 1.0 / peak, "delay": 1.0})
    nest.Connect(vm, n)
    nest.Simulate(8.0)
    assert np.max(vm.get("events", "V_m")) == pytest.approx(1.0, abs=1e-6)


# --------------------------------------------------------------------------- singularity
@pytest.mark.parametrize("h", [0.001, 0.1])
@pytest.mark.parametrize("tau_m", [1.0, 10.0, 100.0])
def test_iaf_singularity(h: float, tau_m: float) -> None:
    """tau_syn ≈ tau_m: no NaN, a visible response, a smooth trace (NEST test_iaf_singularity)."""
    sim = 10.0 * tau_m
    nest.resolution = h
    d = np.logspace(-10, -1, 5)
    taus = np.concatenate([tau_m - d[::-1], [tau_m], tau_m + d])
    ns = nest.Create("iaf_psc_alpha", len(taus),
                     params={"tau_m": tau_m, "tau_syn_ex": taus, "tau_syn_in": taus,
                             "V_th": math.inf})
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    vm = nest.Create("voltmeter", params={"interval": h if h >= 0.1 else 0.01})
    nest.Connect(sg, ns, syn_spec={"weight": 1000.0, "delay": 1.0})
    nest.Connect(sg, ns, syn_spec={"weight": -1000.0, "delay": 2.0})
    nest.Connect(vm, ns)
    nest.Simulate(sim)
    ev = vm.get("events")
    senders, v = np.asarray(ev["senders"]), np.asarray(ev["V_m"])
    assert not np.any(np.isnan(v))
    dt = float(vm.get("interval"))
    for g in ns.tolist():
        vi = v[senders == g]
        rng = vi.max() - vi.min()
        assert rng > 1.0
        assert np.max(np.abs(np.diff(vi))) < 3 * rng * dt


def test_propagators_reference_values() -> None:
    """Spec §2.3 reference propagators, seen through one step of the dynamics."""
    from spikesim.models.iaf_psc_alpha import propagators

    p11, p21, p22, p31, p32 = propagators(np.array([10.0]), np.array([2.0]), np.array([250.0]),
                                          0.1)
    assert p11[0] == pytest.approx(0.951229424500714, rel=1e-14)
    assert p21[0] == pytest.approx(0.09512294245007141, rel=1e-14)
    assert p22[0] == p11[0]
    assert p31[0] == pytest.approx(1.9280806710637325e-05, rel=1e-12)
    assert p32[0] == pytest.approx(3.882040924845406e-04, rel=1e-12)
    *_, p31e, p32e = propagators(np.array([10.0]), np.array([10.0]), np.array([250.0]), 0.1)
    assert p31e[0] == pytest.approx(1.9800996674983366e-05, rel=1e-12)
    assert p32e[0] == pytest.approx(3.960199334996673e-04, rel=1e-12)
    # tau_s = tau_m + 1e-6: P31 uses the limit (h_min = 10 ms), P32 the regular formula
    *_, p31n, p32n = propagators(np.array([10.0]), np.array([10.000001]), np.array([250.0]), 0.1)
    assert p31n[0] == 0.1 * 0.1 / (2 * 250.0) * math.exp(-0.1 / 10.0)
    assert p32n[0] == pytest.approx(p32e[0], rel=1e-6)
    assert p32n[0] != 0.1 / 250.0 * math.exp(-0.1 / 10.0)


def test_first_step_matches_p30() -> None:
    """V_m(h) with I_e only is E_L + P30·I_e (P30 = 3.9800665003327787e-04 at defaults)."""
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    nest.Simulate(0.1)
    assert n.get("V_m") == pytest.approx(-70.0 + 1000.0 * 3.9800665003327787e-04, abs=1e-12)


# --------------------------------------------------------------------------- refractoriness
def test_refractory_clamp_lasts_t_ref() -> None:
    """other/test_refractory.py: V held at V_reset until exactly t_spike + t_ref."""
    n = nest.Create("iaf_psc_alpha", params={"t_ref": 1.7})
    dc = nest.Create("dc_generator", params={"amplitude": 1200.0})
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    sr = nest.Create("spike_recorder")
    nest.Connect(dc, n)
    nest.Connect(vm, n)
    nest.Connect(n, sr)
    nest.Simulate(100.0)
    tr = trace(vm)
    t_spike = spike_times(sr)[0]
    k0 = round(t_spike / 0.1)
    clamped = [k for k in range(k0, k0 + 30) if tr[k] == -70.0]
    assert clamped == list(range(k0, k0 + 18))  # t_spike … t_spike + 1.7
    assert tr[k0 + 18] > -70.0


@pytest.mark.parametrize(("t_ref", "h", "min_isi_steps"),
                         [(0.0, 0.1, 1), (0.3, 0.1, 4), (0.25, 0.1, 4), (0.04, 0.1, 2),
                          (0.5, 0.2, 4)])
def test_refractory_rounding_shortest_isi(t_ref: float, h: float, min_isi_steps: int) -> None:
    """t_ref rounds up to whole steps; shortest ISI = (RC + 1)·h under strong drive."""
    nest.resolution = h
    n = nest.Create("iaf_psc_alpha", params={"t_ref": t_ref, "I_e": 1e7})
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(n, sr)
    nest.Simulate(20 * h)
    isi = np.diff(sr.get("events", "times"))
    assert len(isi) > 2
    assert np.all(isi == min_isi_steps)


def test_currents_evolve_during_refractoriness() -> None:
    """Input arriving while refractory still changes I_syn_ex (spec §2.5)."""
    n = nest.Create("iaf_psc_alpha", params={"V_m": -50.0, "t_ref": 5.0})
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    nest.Connect(sg, n, syn_spec={"weight": 50.0, "delay": 1.0})
    nest.Simulate(3.0)
    assert n.get("V_m") == -70.0
    assert n.get("I_syn_ex") > 0.0


# --------------------------------------------------------------------------- multiplicity
def test_spike_multiplicity() -> None:
    """Two spikes from two generators equal one spike of multiplicity 2."""
    n1, n2 = nest.Create("iaf_psc_alpha"), nest.Create("iaf_psc_alpha")
    sg1 = nest.Create("spike_generator", params={"spike_times": [5.0]})
    sg2 = nest.Create("spike_generator", params={"spike_times": [5.0]})
    sg3 = nest.Create("spike_generator", params={"spike_times": [5.0],
                                                 "spike_multiplicities": [2]})
    nest.Connect(sg1 + sg2, n1)
    nest.Connect(sg3, n2)
    nest.Simulate(8.0)
    v1, v2 = n1.get("V_m"), n2.get("V_m")
    assert v1 == pytest.approx(v2, rel=1e-15)
    assert v1 != -70.0


# --------------------------------------------------------------------------- set V_m / ticket 310
def test_set_vm_defaults_equals_status() -> None:
    rng = np.random.default_rng(42)
    vm = float(rng.uniform(0, 1))
    nest.SetDefaults("iaf_psc_alpha", {"V_m": vm})
    a = nest.Create("iaf_psc_alpha")
    nest.SetDefaults("iaf_psc_alpha", {"V_m": -70.0})
    b = nest.Create("iaf_psc_alpha")
    b.set(V_m=vm)
    # NEST stores V_m - E_L, so both read back the same rounded value
    assert a.get("V_m") == b.get("V_m")
    assert a.get("V_m") == pytest.approx(vm, abs=1e-13)


def test_ticket_310_vm_above_threshold_fires_in_first_step() -> None:
    h = 2.0**-3
    nest.resolution = h
    n = nest.Create("iaf_psc_alpha", params={"V_m": -55.0 + 15.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(n, sr)
    nest.Simulate(h)
    t = spike_times(sr)
    assert len(t) == 1 and 0 < t[0] <= h


# --------------------------------------------------------------------------- E_L semantics
def test_e_l_change_keeps_absolute_potentials() -> None:
    n = nest.Create("iaf_psc_alpha", params={"E_L": -60.0})
    assert n.get(["V_m", "V_th", "V_reset"]) == {"V_m": -70.0, "V_th": -55.0, "V_reset": -70.0}
    n.set(E_L=-65.0)
    assert n.get("V_m") == -70.0 and n.get("V_th") == -55.0
    n.set({"E_L": -50.0, "V_th": -40.0, "V_reset": -52.0})
    assert n.get(["V_th", "V_reset", "V_m"]) == {"V_th": -40.0, "V_reset": -52.0, "V_m": -70.0}


def test_dynamics_relax_to_new_e_l() -> None:
    n = nest.Create("iaf_psc_alpha", params={"E_L": -60.0})
    nest.Simulate(200.0)
    assert n.get("V_m") == pytest.approx(-60.0, abs=1e-6)


def test_v_min_bounds_v_m() -> None:
    n = nest.Create("iaf_psc_alpha", params={"V_min": -72.0})
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    vm = nest.Create("voltmeter", params={"interval": 0.1})
    nest.Connect(sg, n, syn_spec={"weight": -5000.0})
    nest.Connect(vm, n)
    nest.Simulate(20.0)
    v = np.asarray(vm.get("events", "V_m"))
    assert v.min() == -72.0
    assert np.count_nonzero(v == -72.0) > 5


# --------------------------------------------------------------------------- channels
def test_weight_sign_routes_to_channel() -> None:
    ex, inh, zero = nest.Create("iaf_psc_alpha", 3)
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    nest.Connect(sg, ex, syn_spec={"weight": 10.0})
    nest.Connect(sg, inh, syn_spec={"weight": -10.0})
    nest.Connect(sg, zero, syn_spec={"weight": 0.0})
    nest.Simulate(4.0)
    assert ex.get("I_syn_ex") > 0 and ex.get("I_syn_in") == 0.0
    assert inh.get("I_syn_in") < 0 and inh.get("I_syn_ex") == 0.0
    assert zero.get("I_syn_ex") == 0.0 and zero.get("I_syn_in") == 0.0
    assert ex.get("V_m") > -70.0 > inh.get("V_m")


def test_spike_acts_on_di_first_then_v() -> None:
    """Arrival at 2.0: recorded I_syn_ex at 2.0 still 0, V_m first moves at 2.1 (spec §2.5)."""
    n = nest.Create("iaf_psc_alpha")
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    mm = nest.Create("multimeter", params={"interval": 0.1, "record_from": ["V_m", "I_syn_ex"]})
    nest.Connect(sg, n, syn_spec={"weight": 100.0, "delay": 1.0})
    nest.Connect(mm, n)
    nest.Simulate(5.0)
    i = trace(mm, "I_syn_ex")
    v = trace(mm, "V_m")
    assert i[20] == 0.0 and i[21] > 0.0
    assert v[20] == -70.0 and v[21] > -70.0
    # alpha current w·e/τ·t·exp(−t/τ): peak w at τ after arrival
    assert i[40] == pytest.approx(100.0, rel=1e-12)


def test_i_e_change_between_runs_acts_on_next_step() -> None:
    n = nest.Create("iaf_psc_alpha")
    nest.Simulate(1.0)
    n.set(I_e=1000.0)
    nest.Simulate(0.1)
    assert n.get("V_m") == pytest.approx(-70.0 + 1000.0 * 3.9800665003327787e-04, abs=1e-12)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(("key", "value", "match"), [
    ("C_m", -5.0, r"iaf_psc_alpha: C_m must be > 0 pF, got -5\.0"),
    ("C_m", 0.0, r"C_m must be > 0 pF, got 0\.0"),
    ("tau_m", 0.0, r"tau_m must be > 0 ms, got 0\.0"),
    ("tau_syn_ex", -1.0, r"tau_syn_ex must be > 0 ms, got -1\.0"),
    ("tau_syn_in", 0.0, r"tau_syn_in must be > 0 ms, got 0\.0"),
    ("t_ref", -0.1, r"t_ref must be >= 0 ms, got -0\.1"),
    ("tau_minus", 0.0, r"tau_minus must be > 0 ms, got 0\.0"),
])
def test_bad_property(key: str, value: float, match: str) -> None:
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.BadProperty, match=match):
        n.set({key: value})
    with pytest.raises(nest.NESTErrors.BadProperty, match=match):
        nest.Create("iaf_psc_alpha", params={key: value})
    with pytest.raises(ValueError, match=match):
        nest.SetDefaults("iaf_psc_alpha", {key: value})
    assert nest.GetDefaults("iaf_psc_alpha", key) != value


def test_v_reset_must_be_below_v_th() -> None:
    n = nest.Create("iaf_psc_alpha")
    msg = r"iaf_psc_alpha: V_reset \(-50\.0 mV\) must be smaller than V_th \(-55\.0 mV\)"
    with pytest.raises(nest.NESTErrors.BadProperty, match=msg):
        n.set(V_reset=-50.0)
    with pytest.raises(nest.NESTErrors.BadProperty, match=r"V_reset \(-55\.0 mV\)"):
        n.set(V_reset=-55.0)
    assert n.get("V_reset") == -70.0


def test_set_is_transactional() -> None:
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.BadProperty, match="C_m must be > 0"):
        n.set({"I_e": 100.0, "tau_m": 5.0, "C_m": -1.0})
    assert n.get("I_e") == 0.0 and n.get("tau_m") == 10.0
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="tau_syn"):
        n.set({"I_e": 100.0, "tau_syn": 1.0})
    assert n.get("I_e") == 0.0


def test_unknown_parameter_did_you_mean() -> None:
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"iaf_psc_alpha has no parameter 'tau_syn'\. Did you mean "
                             r"'tau_syn_(ex|in)' or 'tau_syn_(ex|in)'\?"):
        n.set(tau_syn=1.0)
    with pytest.raises(KeyError, match="Did you mean 'V_th'"):
        nest.Create("iaf_psc_alpha", params={"V_thr": -50.0})


@pytest.mark.parametrize("key", ["I_syn_ex", "I_syn_in"])
def test_readonly_state(key: str) -> None:
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.BadProperty, match=f"{key} is read-only"):
        n.set({key: 1.0})


def test_type_mismatch() -> None:
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.TypeMismatch,
                       match=r"iaf_psc_alpha: I_e must be a number \(pA\), got 'a'"):
        n.set(I_e="a")
    with pytest.raises(TypeError, match="C_m must be a number"):
        n.set(C_m=True)


def test_nan_parameter_refused() -> None:
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.BadProperty, match="I_e must be a number pA, got nan"):
        n.set(I_e=float("nan"))
    with pytest.raises(nest.NESTErrors.BadProperty, match="I_e must be a number pA, got nan"):
        n.set(I_e=[float("nan")])


def test_per_node_list_length_mismatch() -> None:
    ns = nest.Create("iaf_psc_alpha", 3)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"I_e was given 2 values for 3 nodes; give one value or one per"):
        ns.set(I_e=[1.0, 2.0])


def test_non_finite_state_raises_with_node_ids() -> None:
    ns = nest.Create("iaf_psc_alpha", 2)
    ns[1].set(C_m=1e-300, I_e=-1e10)  # V overflows to -inf (never reset)
    with pytest.raises(nest.NESTErrors.NumericalInstability, match=r"node\(s\) \[2\]"):
        nest.Simulate(100.0)


def test_unknown_receptor_type() -> None:
    sg = nest.Create("spike_generator")
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.UnknownReceptorType,
                       match=r"receptor_type 1 does not exist on iaf_psc_alpha \(allowed: 0\)"):
        nest.Connect(sg, n, syn_spec={"receptor_type": 1})


def test_propagators_per_distinct_parameters_equal_those_of_each_neuron_alone() -> None:
    from spikesim.models.iaf_propagator import IafPropagator
    from spikesim.models.iaf_psc_alpha import propagators

    tau_m = np.array([10.0, 20.0, 10.0, 10.0, 20.0])
    tau_s = np.array([2.0, 2.0, 2.0, 10.0, 2.0])
    c_m = np.array([250.0, 250.0, 250.0, 250.0, 100.0])
    p11, p21, p22, p31, p32 = propagators(tau_m, tau_s, c_m, 0.1)
    for i in range(5):
        assert p11[i] == p22[i] == math.exp(-0.1 / tau_s[i]) and p21[i] == 0.1 * p11[i]
        assert (p31[i], p32[i]) == IafPropagator(tau_s[i], tau_m[i], c_m[i]).alpha(0.1)
    assert len(set(p32)) == 4  # neurons 0 and 2 share their parameters
