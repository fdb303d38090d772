"""stdp_dopamine_synapse and volume_transmitter against the plain-Python reference with
NEST's delivery/trigger schedule (``plastic_reference.py``, spec §6.3–§6.6), NEST 3.10's own
tests (nest-testsuite.md §7) and the API rules for common properties.

Tolerance: 1e-12 relative (1e-12 absolute for values near 0): the reference performs the same
operations in the same order as NEST, and was checked against live NEST 3.10 on random cases
with deliver_interval 1–3, delays above min_delay, cut runs and values set between runs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plastic_reference import Case, compare, run_reference, run_simulator

import spikesim as nest
from spikesim.api.state import kernel
from spikesim.kernel import scheduler
from spikesim.kernel.numerics import nest_expm1
from spikesim.synapses import stdp_dopamine_synapse

RTOL = 1e-12
DOPA = "stdp_dopamine_synapse"


def check(case: Case) -> dict:
    ours = run_simulator(nest, case)
    assert ours["pre_spikes"] == sorted(case.pre)
    assert ours["post_spikes"] == sorted(case.post)
    ref = run_reference(case)
    diffs = compare(ref, ours, rtol=RTOL)
    assert not diffs, "\n".join(diffs)
    return ours


def test_double_counted_facilitation_check_case() -> None:
    """§6.5 check case: pre at 5.0 and 10.5, post at 9.8, d = md = 1, long τc, no dopamine:
    c = 2·e^{−5.8/20} + e^{−0.3/20} (the event-exact rule would give 1.7334)."""
    case = Case(model=DOPA, pre=[50, 105], post=[98], common={"tau_c": 1e12},
                chunks=[20.0])
    ours = check(case)
    assert ours["final"]["c"] == pytest.approx(
        2 * math.exp(-5.8 / 20) + math.exp(-0.3 / 20), rel=1e-9)
    assert ours["final"]["c"] == pytest.approx(2.4816, abs=5e-5)
    assert ours["final"]["weight"] == 1.0  # no dopamine, b = 0


def random_case(seed: int) -> Case:
    rng = np.random.default_rng(seed)
    md = float(rng.choice([0.1, 0.5, 1.0]))
    m = round(md / 0.1)
    d = round(md + float(rng.choice([0.0, 0.3, 1.5])), 1)
    dd = round(md + float(rng.choice([0.0, 0.3])), 1)
    n = 1500
    pre = sorted(rng.integers(m + 1, n - 5, 30).tolist())
    post = sorted(rng.integers(m + 1, n - 5, 30).tolist())
    ds = round(d / 0.1)
    post += [pre[2], pre[4] - ds, pre[6] + ds, pre[8] + 1, *post[3:5]]
    pre += pre[10:12]
    dopa = sorted(rng.integers(m + round(dd / 0.1) + 1, n - 5, 12).tolist())
    dopa += dopa[2:4]
    return Case(
        model=DOPA, md=md, d=d, pre=sorted(pre), post=sorted(p for p in post if p > m),
        dopa=sorted(dopa), dopa_delay=dd, deliver_interval=int(rng.choice([1, 2, 3])),
        tau_minus=float(rng.uniform(10, 40)),
        common={"tau_c": float(rng.uniform(5, 50)), "tau_n": float(rng.uniform(5, 50)),
                "tau_plus": float(rng.uniform(10, 30)), "A_plus": float(rng.uniform(0.05, 0.2)),
                "A_minus": float(rng.uniform(0.05, 0.2)), "b": float(rng.choice([0.0, 0.01])),
                "Wmax": 60.0, "Wmin": 10.0},
        syn={"weight": 30.0}, chunks=[37.3, 50.4, 62.3],
        sets={1: {"weight": 35.0, "n": 0.05}, 2: {"c": 0.3, "Kplus": 0.7}},
    )


@pytest.mark.parametrize("seed", range(10))
def test_random_trains_match_reference(seed: int) -> None:
    """Random trains with pre/post/dopamine multiplicities, random min_delay, delay,
    deliver_interval and common properties; runs cut inside slices; weight, n, c and Kplus
    set between Simulate calls."""
    ours = check(random_case(seed))
    assert len(ours["rows"]) >= 25


def test_the_random_cases_are_not_trivial() -> None:
    finals = [run_reference(random_case(s))["final"] for s in range(10)]
    assert len({round(f["weight"], 6) for f in finals}) >= 6
    assert any(f["weight"] in (10.0, 60.0) for f in finals)  # some clip
    assert any(10.0 < f["weight"] < 60.0 for f in finals)


STRONG = {"tau_c": 100.0, "tau_n": 50.0, "A_plus": 1.0, "A_minus": 1.0}
EDGE_CASES = {
    "coincident": Case(model=DOPA, pre=[50, 100, 150], post=[50, 100, 150],
                       dopa=[60, 110, 160], common=STRONG),
    "post_at_pre_minus_d": Case(model=DOPA, pre=[50, 100, 150], post=[40, 90, 140],
                                dopa=[45, 95, 145], common=STRONG),
    "post_at_pre_plus_d": Case(model=DOPA, pre=[50, 100, 150], post=[60, 110, 160],
                               dopa=[55, 105, 155], common=STRONG),
    # pre/post/dopamine on both sides of slice boundaries (md = 1.0 ms = 10 steps)
    "slice_boundaries": Case(model=DOPA, pre=[100, 101, 109, 110, 119, 120, 121],
                             post=[99, 100, 110, 111, 120, 130], dopa=[100, 110, 111, 120],
                             common=STRONG),
    "delay_2.5_md_1": Case(model=DOPA, d=2.5, pre=[50, 75, 100, 125, 151],
                           post=[25, 50, 76, 99, 126, 150], dopa=[30, 60, 90, 130],
                           common=STRONG),
    "delay_1.7_md_0.5_dopa_delay_1.3": Case(
        model=DOPA, md=0.5, d=1.7, mx=2.0, dopa_delay=1.3, pre=[20, 37, 54, 70, 90],
        post=[20, 36, 38, 53, 71, 88], dopa=[25, 40, 41, 60, 80], common=STRONG),
    "deliver_interval_4": Case(model=DOPA, deliver_interval=4, pre=[15, 33, 47, 52, 78, 99],
                               post=[12, 30, 48, 60, 80], dopa=[25, 40, 41, 55, 90],
                               common=STRONG),
    "deliver_interval_3_md_0.1": Case(model=DOPA, md=0.1, d=0.1, deliver_interval=3,
                                      pre=[5, 6, 7, 20, 21, 33], post=[5, 6, 8, 19, 21, 30],
                                      dopa=[4, 6, 9, 22, 31], common=STRONG),
    # b > 0 without dopamine drives the weight down to Wmin; strong dopamine up to Wmax
    "clip_at_wmin": Case(model=DOPA, pre=list(range(20, 400, 20)),
                         post=list(range(25, 400, 20)), syn={"weight": 12.0},
                         common={**STRONG, "b": 1.0, "Wmin": 10.0, "Wmax": 50.0}),
    "clip_at_wmax": Case(model=DOPA, pre=list(range(20, 400, 20)),
                         post=list(range(25, 400, 20)), dopa=list(range(30, 400, 5)),
                         syn={"weight": 45.0}, common={**STRONG, "Wmin": 10.0, "Wmax": 50.0}),
    "pre_multiplicity": Case(model=DOPA, pre=[40, 40, 40, 80, 80, 120], post=[35, 60, 60, 100],
                             dopa=[50, 90, 130], common=STRONG),
    "post_multiplicity": Case(model=DOPA, pre=[30, 60, 90, 120], post=[25, 25, 50, 50, 50, 95],
                              dopa=[40, 70, 100], common=STRONG),
    "dopamine_multiplicity": Case(model=DOPA, pre=[30, 60, 90, 120], post=[35, 65, 95],
                                  dopa=[40, 40, 70, 70, 70, 100], common=STRONG),
    # inhibitory: negative weights between Wmin and Wmax < 0
    "inhibitory": Case(model=DOPA, pre=list(range(20, 300, 13)), post=list(range(24, 300, 17)),
                       dopa=list(range(30, 300, 23)), syn={"weight": -20.0},
                       common={**STRONG, "Wmin": -50.0, "Wmax": -5.0}),
    # §6.6: n, c, weight, Kplus written between runs while pre spikes of the last slice pend
    "set_between_runs": Case(
        model=DOPA, pre=[35, 95, 100, 150, 199, 200, 204, 250],
        post=[30, 90, 97, 149, 198, 203, 240], common=STRONG,
        chunks=[10.0, 10.0, 10.5, 5.0, 5.0],
        sets={1: {"n": 0.2}, 2: {"c": -0.5, "n": -0.1}, 3: {"weight": 3.0, "Kplus": 2.0},
              4: {"n": 0.3, "c": 1.0}}),
    "set_between_runs_interval_3": Case(
        model=DOPA, deliver_interval=3, pre=[35, 95, 100, 150, 199, 200, 204, 250],
        post=[30, 90, 97, 149, 198, 203, 240], dopa=[60, 120, 181], common=STRONG,
        chunks=[10.0, 10.0, 10.5, 5.0, 5.0],
        sets={1: {"n": 0.2}, 2: {"c": -0.5}, 3: {"weight": 3.0, "Kplus": 2.0}, 4: {"n": 0.3}}),
}


@pytest.mark.parametrize("name", list(EDGE_CASES))
def test_edge_case_matches_reference(name: str) -> None:
    case = EDGE_CASES[name]
    ours = check(case)
    assert len(ours["rows"]) == len(case.pre)


def test_clipping_cases_clip() -> None:
    assert run_reference(EDGE_CASES["clip_at_wmin"])["final"]["weight"] == 10.0
    assert run_reference(EDGE_CASES["clip_at_wmax"])["final"]["weight"] == 50.0


def test_lane_like_loop_matches_reference() -> None:
    """The controller loop of §6.6: no dopamine neurons, n written every 50 ms."""
    rng = np.random.default_rng(4)
    pre = sorted(rng.integers(11, 2990, 60).tolist())
    post = sorted(rng.integers(11, 2990, 40).tolist())
    rewards = rng.uniform(-0.02, 0.02, 6)
    case = Case(model=DOPA, pre=pre, post=post, syn={"weight": 100.0},
                common={"tau_c": 1000.0, "tau_n": 200.0, "A_plus": 1.0, "A_minus": 1.0,
                        "Wmax": 200.0, "b": 0.0},
                chunks=[50.0] * 6, sets={i: {"n": float(r)} for i, r in enumerate(rewards)})
    ours = check(case)
    assert len({round(s["weight"], 6) for s in ours["snaps"]}) == 6
    for snap, r in zip(ours["snaps"][:-1], rewards[1:], strict=True):
        assert snap["n"] != r  # what is read is the decayed value at the end of the run


# --------------------------------------------------------------------------------------------
# NEST's own tests
# --------------------------------------------------------------------------------------------
def test_ticket_716_no_pre_spikes_no_weight_change() -> None:
    """regressions/test_ticket_716.py: with a silent pre neuron the weight never changes."""
    vt = nest.Create("volume_transmitter")
    nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    pre, post, dopa = (nest.Create("parrot_neuron") for _ in range(3))
    nest.Connect(pre, post, syn_spec={"synapse_model": DOPA, "receptor_type": 1})
    sg_post = nest.Create("spike_generator", params={"spike_times": [0.5, 1.1, 3.4]})
    sg_dopa = nest.Create("spike_generator", params={"spike_times": [1.4, 2.3, 4.6]})
    nest.Connect(sg_post, post)
    nest.Connect(sg_dopa, dopa)
    nest.Connect(dopa, vt)
    conn = nest.GetConnections(pre, post)
    w0 = float(np.atleast_1d(conn.get("weight"))[0])
    sr = nest.Create("spike_recorder")
    nest.Connect(post + dopa, sr)
    nest.Simulate(10.0)
    assert len(sr.get("events")["times"]) == 6
    assert abs(float(np.atleast_1d(conn.get("weight"))[0]) - w0) <= 1e-13
    assert float(np.atleast_1d(conn.get("c"))[0]) == 0.0


def test_ticket_926_no_volume_transmitter() -> None:
    pre, post = nest.Create("parrot_neuron"), nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.BadProperty, match="No volume transmitter"):
        nest.Connect(pre, post, syn_spec={"synapse_model": DOPA})
    nest.Simulate(1.0)  # no crash afterwards


COMMON_KEYS = ["A_minus", "A_plus", "Wmax", "Wmin", "b", "tau_c", "tau_n", "tau_plus"]


@pytest.mark.parametrize("model", [DOPA, "my_dopa"])
@pytest.mark.parametrize("key", COMMON_KEYS)
def test_issue_735_common_properties(model: str, key: str) -> None:
    """regressions/test_issue_735.py: common properties only by SetDefaults/CopyModel."""
    vt = nest.Create("volume_transmitter")
    if model == DOPA:
        nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    else:
        nest.CopyModel(DOPA, model, {"volume_transmitter": vt})
    pre, post = nest.Create("parrot_neuron"), nest.Create("iaf_psc_alpha")
    # NEST raises NESTErrors.NotImplemented; spikesim raises the builtin (see test report)
    with pytest.raises(NotImplementedError, match=f"common property '{key}'.*SetDefaults"):
        nest.Connect(pre, post, syn_spec={"synapse_model": model, key: 1.5})
    nest.Connect(pre, post, syn_spec={"synapse_model": model})
    conn = nest.GetConnections(pre, post)
    with pytest.raises(nest.NESTErrors.UnaccessedDictionaryEntry, match=f"'{key}' is a common"):
        conn.set({key: 1.5})
    before = nest.GetDefaults(model)[key]
    nest.SetDefaults(model, {key: before + 0.5 if key != "Wmin" else -1.0})
    assert nest.GetDefaults(model)[key] == (before + 0.5 if key != "Wmin" else -1.0)


def test_common_properties_of_copies_are_separate() -> None:
    vt = nest.Create("volume_transmitter")
    nest.CopyModel(DOPA, "dopa_a", {"volume_transmitter": vt, "A_plus": 2.0})
    nest.CopyModel(DOPA, "dopa_b", {"volume_transmitter": vt, "tau_c": 5.0})
    assert nest.GetDefaults("dopa_a")["A_plus"] == 2.0
    assert nest.GetDefaults("dopa_a")["tau_c"] == 1000.0
    assert nest.GetDefaults("dopa_b")["A_plus"] == 1.0
    assert nest.GetDefaults(DOPA)["A_plus"] == 1.0


@pytest.mark.parametrize("model", [DOPA, "my_dopa"])
def test_issue_737_unknown_key(model: str) -> None:
    vt = nest.Create("volume_transmitter")
    nest.CopyModel(DOPA, "my_dopa")
    nest.SetDefaults(model, {"volume_transmitter": vt})
    pre, post = nest.Create("parrot_neuron"), nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="no parameter 'vt'"):
        nest.Connect(pre, post, syn_spec={"synapse_model": model, "vt": 2.0})


@pytest.mark.parametrize(("key", "hint"), [("A_plu", "Kplus"), ("cc", "c")])
def test_unknown_keys_have_hints(key: str, hint: str) -> None:
    vt = nest.Create("volume_transmitter")
    nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    pre, post = nest.Create("parrot_neuron"), nest.Create("iaf_psc_alpha")
    if key == "cc":
        nest.Connect(pre, post, syn_spec={"synapse_model": DOPA})
        with pytest.raises(nest.NESTErrors.UnknownParameter, match=f"Did you mean '{hint}'"):
            nest.GetConnections(pre, post).set({key: 0.5})
    else:
        with pytest.raises(nest.NESTErrors.UnknownParameter, match=f"Did you mean '{hint}'"):
            nest.Connect(pre, post, syn_spec={"synapse_model": DOPA, key: 0.5})


def test_set_defaults_unknown_key_has_hint() -> None:
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="Did you mean 'tau_c'"):
        nest.SetDefaults(DOPA, {"tau_cc": 3.0})


@pytest.mark.parametrize("generator", ["spike_generator", "poisson_generator"])
def test_issue_1242_device_to_volume_transmitter(generator: str) -> None:
    g, vt = nest.Create(generator), nest.Create("volume_transmitter")
    with pytest.raises(nest.NESTErrors.IllegalConnection, match="dopamine must come from"):
        nest.Connect(g, vt)
    nest.Connect(nest.Create("parrot_neuron"), vt)  # a neuron is fine


@pytest.mark.parametrize("generator", ["spike_generator", "poisson_generator", "dc_generator"])
def test_ticket_478_devices_cannot_feed_dopamine_synapse(generator: str) -> None:
    vt = nest.Create("volume_transmitter")
    nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    g, n = nest.Create(generator), nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.IllegalConnection, match="devices cannot drive plastic"):
        nest.Connect(g, n, syn_spec={"synapse_model": DOPA})


def test_volume_transmitter_must_be_one() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match="single volume_transmitter node"):
        nest.SetDefaults(DOPA, {"volume_transmitter": nest.Create("parrot_neuron")})


def test_deliver_interval_must_be_positive() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match="deliver_interval must be >= 1"):
        nest.Create("volume_transmitter", params={"deliver_interval": 0})


def test_kplus_negative_refused() -> None:
    vt = nest.Create("volume_transmitter")
    nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    pre, post = nest.Create("parrot_neuron"), nest.Create("parrot_neuron")
    nest.Connect(pre, post, syn_spec={"synapse_model": DOPA})
    with pytest.raises(nest.NESTErrors.BadProperty, match="Kplus must be >= 0"):
        nest.GetConnections(pre, post).set(Kplus=-0.5)


def issue_410_weight() -> float:
    """regressions/test_issue_410.py, one thread."""
    nest.ResetKernel()
    nest.set(resolution=0.1)
    nest.CopyModel(DOPA, "syn1", {"Wmax": 1000.0, "Wmin": 0.0, "tau_plus": 10.0,
                                  "A_minus": 0.05, "A_plus": 0.05, "b": 45.45, "tau_c": 1.0,
                                  "tau_n": 100.0})
    stim1 = nest.Create("dc_generator", params={"amplitude": 1500.0})
    stim2 = nest.Create("dc_generator", params={"amplitude": 1000.0})
    nrn1 = nest.Create("iaf_psc_alpha", params={"C_m": 100.0, "tau_m": 10.0})
    nrn2 = nest.Create("iaf_psc_alpha", params={"C_m": 100.0, "tau_m": 10.0,
                                                "tau_minus": 10.0})
    dopa = nest.Create("iaf_psc_alpha", 100, params={"V_reset": -70.0, "C_m": 80.0,
                                                     "V_th": -60.0})
    vt = nest.Create("volume_transmitter")
    nest.SetDefaults("syn1", {"volume_transmitter": vt})
    nest.Connect(stim1, nrn1, syn_spec={"weight": 10.0, "delay": 1.0})
    nest.Connect(stim2, dopa, syn_spec={"weight": 10.0, "delay": 1.0})
    nest.Connect(nrn1, nrn2, syn_spec={"synapse_model": "syn1", "weight": 500.0, "delay": 1.0})
    nest.Connect(dopa, vt)
    nest.Simulate(2000.0)
    return float(np.atleast_1d(nest.GetConnections(nrn1, nrn2).get("weight"))[0])


# spikesim's 1-thread result (spec §7 allows storing it); NEST 3.10 gives 471.4811806020746
ISSUE_410_WEIGHT = 471.481180602074


def test_issue_410_regression_value() -> None:
    w = issue_410_weight()
    assert w == pytest.approx(ISSUE_410_WEIGHT, rel=1e-12)
    assert w == issue_410_weight()  # reproducible


# --------------------------------------------------------------------------------------------
# vectorised access and split runs
# --------------------------------------------------------------------------------------------
def test_vectorised_get_and_set_of_c_and_n() -> None:
    vt = nest.Create("volume_transmitter")
    nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    pre = nest.Create("parrot_neuron", 4)
    post = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(pre, post, "all_to_all", syn_spec={"synapse_model": DOPA})
    conns = nest.GetConnections(pre, post)
    conns.set(n=np.linspace(0.0, 0.7, 8))
    conns.set(c=0.25)
    assert conns.get(["c", "n"])["c"] == [0.25] * 8  # NEST's lists
    got = conns.get(["c", "n"], output="numpy")
    assert isinstance(got["n"], np.ndarray)
    assert got["n"].tolist() == np.linspace(0.0, 0.7, 8).tolist()
    assert got["c"].tolist() == [0.25] * 8


def split_run_network(mode: str) -> tuple[dict, dict]:
    nest.ResetKernel()
    nest.set(resolution=0.1, rng_seed=17)
    wr = nest.Create("weight_recorder")
    vt = nest.Create("volume_transmitter", params={"deliver_interval": 2})
    nest.SetDefaults(DOPA, {"volume_transmitter": vt, "weight_recorder": wr, "tau_c": 50.0,
                            "tau_n": 20.0, "b": 0.01})
    pg = nest.Create("poisson_generator", params={"rate": 40.0})
    pre = nest.Create("parrot_neuron", 10)
    dopa = nest.Create("parrot_neuron", 2)
    post = nest.Create("iaf_psc_alpha", 2, params={"I_e": 370.0})
    nest.Connect(pg, pre + dopa)
    nest.Connect(dopa, vt)
    nest.Connect(pre, post, "all_to_all", syn_spec={
        "synapse_model": DOPA, "weight": 60.0, "delay": nest.random.uniform(1.0, 3.0)})
    if mode == "one":
        nest.Simulate(1000.0)
    elif mode == "chunks":
        for _ in range(50):
            nest.Simulate(20.0)
    elif mode == "forget":  # the memo of decay factors emptied, its values spoilt, each time
        for _ in range(50):
            nest.Simulate(20.0)
            memo = _dopa_args()
            memo.memo_key.fill(np.nan)
            memo.memo_val.fill(1e300)
    else:
        with nest.RunManager():
            for _ in range(50):
                nest.Run(20.0)
    ev = wr.get("events")
    state = nest.GetConnections(pre, post).get(["weight", "c", "n", "Kplus"])
    return ({k: np.asarray(v).copy() for k, v in ev.items()},
            {k: np.asarray(v).copy() for k, v in state.items()})


def _dopa_args() -> scheduler.DopaConns:
    return next(a for a in kernel.args if isinstance(a, scheduler.DopaConns))


def test_split_runs_are_bit_identical() -> None:
    """… and the memo of decay factors is a cache: what it held before does not matter."""
    ev1, st1 = split_run_network("one")
    assert len(ev1["times"]) > 100
    assert len(set(np.round(st1["weight"], 9))) > 5
    for mode in ("chunks", "run_manager", "forget"):
        ev, st = split_run_network(mode)
        for key, value in st1.items():
            assert np.array_equal(st[key], value), (mode, key)
        for key, value in ev1.items():
            assert np.array_equal(ev[key], value), (mode, key)


def test_the_memo_holds_the_factors_of_its_keys() -> None:
    split_run_network("one")
    dopa = _dopa_args()
    model = int(dopa.synapse_id[0])
    tau_c, tau_n, tau_plus = (dopa.common[model, k] for k in (stdp_dopamine_synapse.TAU_C,
                                                               stdp_dopamine_synapse.TAU_N,
                                                               stdp_dopamine_synapse.TAU_PLUS))
    taus = (tau_c + tau_n) / (tau_c * tau_n)
    filled = np.flatnonzero(~np.isnan(dopa.memo_key[model]))
    assert len(filled) > 20  # the differences of a run on the grid
    for slot in filled:
        d = dopa.memo_key[model, slot]
        assert dopa.memo_val[model, slot].tolist() == [
            nest_expm1(taus * d), nest_expm1(d / tau_c), math.exp(d / tau_c),
            math.exp(d / tau_plus), math.exp(d / tau_n)]


def random_trigger_state(rng: np.random.Generator, dopamine: bool) -> dict:
    """Connections of two synapse models onto six targets, sorted by target as the kernel
    stores them: most last updated at the previous trigger (t = 10 ms), some by a pre spike
    since, mixed delays, post spikes in some windows, dopamine entries when ``dopamine``."""
    n_rows, n_post, t_prev, t_trig = 300, 6, 10.0, 11.0
    common = np.array([[1.0, 1.5, 20.0, 1000.0, 200.0, 0.1, 0.0, 200.0],
                       [0.7, 1.2, 15.0, 500.0, 100.0, 0.0, -50.0, 300.0]])
    tgt = np.sort(rng.integers(0, n_post, n_rows))
    late = rng.random(n_rows) < 0.15
    t_last = np.where(late, t_prev + rng.integers(1, 10, n_rows) * 0.1, t_prev)
    dopa_t = np.array([[t_prev, 10.35, 10.75, 0.0]]) if dopamine else np.array([[t_prev, 0.0]])
    n_dopa = 3 if dopamine else 1
    idx = np.zeros(n_rows, np.int64)
    if dopamine:
        idx[late] = np.searchsorted(dopa_t[0, :n_dopa], t_last[late], side="right") - 1
    ht = np.sort(rng.choice(np.arange(70, 111) * 0.1, (n_post, 8)), axis=1)
    hcount = rng.integers(0, 9, n_post)
    hcount[0] = 0
    return {
        "rows": np.arange(n_rows), "t_trig": t_trig, "tics": 100, "ms_per_tic": 0.001,
        "tgt": tgt, "delay": rng.choice([1, 1, 1, 2], n_rows).astype(np.int64),
        "synapse_id": rng.choice([0, 0, 0, 1], n_rows).astype(np.int64), "common": common,
        "weight": rng.uniform(0.0, 200.0, n_rows), "c": rng.normal(0.0, 1.0, n_rows),
        "n": rng.uniform(0.0, 0.05, n_rows), "kplus": rng.uniform(0.0, 2.0, n_rows),
        "t_last": t_last, "idx": idx, "dopa_t": dopa_t,
        "dopa_m": np.array([[0.0, 2.0, 1.0, 0.0]]) if dopamine else np.zeros((1, 2)),
        "v": 0, "n_dopa": n_dopa, "ht": ht, "hm": rng.integers(1, 3, (n_post, 8)),
        "hcount": hcount,
    }


@pytest.mark.parametrize("seed", range(6))
def test_trigger_all_is_trigger_of_every_row(seed: int) -> None:
    """The shared plans and the one-piece loop of ``trigger_all`` give, to the bit, what
    ``trigger`` gives connection by connection, in every state a connection can be in."""
    s = random_trigger_state(np.random.default_rng(seed), dopamine=seed % 2 == 1)
    state = ("weight", "c", "n", "kplus", "t_last", "idx")
    by_row = {k: s[k].copy() for k in state}
    mk, mv = stdp_dopamine_synapse.new_memo(2)
    for j in s["rows"]:
        stdp_dopamine_synapse.trigger(
            j, s["t_trig"], s["delay"][j] * s["tics"] * s["ms_per_tic"], s["tgt"][j],
            by_row["weight"], by_row["c"], by_row["n"], by_row["kplus"], by_row["t_last"],
            by_row["idx"], s["common"], s["synapse_id"][j], s["dopa_t"], s["dopa_m"], s["v"],
            s["n_dopa"], s["ht"], s["hm"], s["hcount"], mk, mv)
    capacity = s["ht"].shape[1] + 1
    mk, mv = stdp_dopamine_synapse.new_memo(2)
    stdp_dopamine_synapse.trigger_all(
        s["rows"], s["t_trig"], s["tics"], s["ms_per_tic"], s["tgt"], s["delay"],
        s["synapse_id"], s["common"], s["weight"], s["c"], s["n"], s["kplus"], s["t_last"],
        s["idx"], s["dopa_t"], s["dopa_m"], s["v"], s["n_dopa"], s["ht"], s["hm"],
        s["hcount"], np.empty((5, capacity)), np.empty(capacity, np.int64), mk, mv,
        np.empty(len(s["rows"]), np.int64))
    assert np.all(s["t_last"] == s["t_trig"])
    for k in state:
        assert np.array_equal(s[k], by_row[k]), k
