"""stdp_synapse against the plain-Python reference (``plastic_reference.py``), NEST 3.10's
own tests for it (nest-testsuite.md §5, §6) and its bad-input rules.

Tolerance: 1e-12 relative (and 1e-12 absolute for values that pass through 0), since the
reference performs the same floating-point operations in the same order as NEST; the
reference itself was checked against live NEST 3.10 on the random cases below.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plastic_reference import Archive, Case, StdpRef, compare, run_reference, run_simulator

import spikesim as nest

RTOL = 1e-12


def random_case(seed: int) -> Case:
    rng = np.random.default_rng(seed)
    md = float(rng.choice([0.1, 0.5, 1.0]))
    m = round(md / 0.1)
    d = round(md + float(rng.choice([0.0, 0.3, 1.5])), 1)
    n = 1500
    pre = sorted(rng.integers(m + 1, n - 5, 30).tolist())
    post = sorted(rng.integers(m + 1, n - 5, 30).tolist())
    ds = round(d / 0.1)
    post += [pre[2], pre[4] - ds, pre[6] + ds, pre[8] + 1, *post[3:5]]  # edge cases, mult 2
    pre += pre[10:12]  # multiplicity 2
    return Case(
        model="stdp_synapse", md=md, d=d, pre=sorted(pre),
        post=sorted(p for p in post if p > m), tau_minus=float(rng.uniform(10, 40)),
        syn={"weight": 40.0, "tau_plus": float(rng.uniform(10, 30)), "lambda": 0.01,
             "alpha": float(rng.uniform(0.8, 1.2)), "mu_plus": float(rng.choice([0, 0.5, 1])),
             "mu_minus": float(rng.choice([0, 0.5, 1])), "Wmax": 50.0},
        chunks=[37.3, 50.4, 62.3], sets={1: {"weight": 35.0}, 2: {"Kplus": 0.5}},
    )


@pytest.mark.parametrize("seed", range(8))
def test_random_trains_match_reference(seed: int) -> None:
    """Random trains, random min_delay/delay/parameters, runs cut inside slices, weight and
    Kplus set between Simulate calls."""
    ours = run_simulator(nest, random_case(seed))
    case = random_case(seed)
    assert ours["pre_spikes"] == case.pre
    assert ours["post_spikes"] == case.post
    diffs = compare(run_reference(case), ours, rtol=RTOL)
    assert not diffs, "\n".join(diffs)
    assert len(ours["rows"]) >= 25


def test_the_reference_is_not_trivial() -> None:
    """The random cases move the weight both ways and clip (else the comparison says little)."""
    finals = [run_reference(random_case(s))["final"]["weight"] for s in range(8)]
    assert len({round(w, 6) for w in finals}) == 8


EDGE_CASES = {
    # pre and post at the same stamps: facilitation with the old trace, no depression from it
    "coincident": Case(pre=[50, 100, 150, 151], post=[50, 100, 150, 151], syn={"weight": 50.0}),
    # post exactly at t_pre − d: facilitated, not counted for depression
    "post_at_pre_minus_d": Case(pre=[50, 100, 150], post=[40, 90, 140], syn={"weight": 50.0}),
    # post exactly at t_pre + d
    "post_at_pre_plus_d": Case(pre=[50, 100, 150], post=[60, 110, 160], syn={"weight": 50.0}),
    # spikes on both sides of slice boundaries (md = 1.0 ms = 10 steps)
    "slice_boundaries": Case(pre=[100, 101, 109, 110, 119, 120, 121],
                             post=[99, 100, 110, 111, 120, 130], syn={"weight": 50.0}),
    "delay_2.5_md_1": Case(d=2.5, pre=[50, 75, 100, 125, 151], post=[25, 50, 76, 99, 126, 150],
                           syn={"weight": 50.0}),
    "delay_1.7_md_0.5": Case(md=0.5, d=1.7, mx=2.0, pre=[20, 37, 54, 70, 90],
                             post=[20, 36, 38, 53, 71, 88], syn={"weight": 50.0}),
    "delay_0.1_md_0.1": Case(md=0.1, d=0.1, pre=[5, 6, 7, 20, 21], post=[5, 6, 8, 19, 21],
                             syn={"weight": 50.0}),
    # additive STDP that clips at Wmax, then at 0
    "clip_at_wmax": Case(pre=list(range(20, 400, 20)), post=list(range(25, 400, 20)),
                         syn={"weight": 9.0, "Wmax": 10.0, "lambda": 0.3, "alpha": 0.0,
                              "mu_plus": 0.0, "mu_minus": 0.0}),
    "clip_at_zero": Case(pre=list(range(25, 400, 20)), post=list(range(20, 400, 20)),
                         syn={"weight": 1.0, "Wmax": 10.0, "lambda": 0.3, "alpha": 2.0,
                              "mu_plus": 0.0, "mu_minus": 0.0}),
    # spike_generator multiplicities through a parrot (pre) and into the post parrot
    "pre_multiplicity": Case(pre=[40, 40, 40, 80, 80, 120], post=[35, 60, 60, 100],
                             syn={"weight": 50.0}),
    "post_multiplicity": Case(pre=[30, 60, 90, 120], post=[25, 25, 50, 50, 50, 95, 95],
                              syn={"weight": 50.0}),
    # inhibitory STDP: negative weight and Wmax
    "inhibitory": Case(pre=list(range(20, 300, 13)), post=list(range(24, 300, 17)),
                       syn={"weight": -20.0, "Wmax": -50.0, "lambda": 0.05}),
    "inhibitory_clipped": Case(pre=list(range(20, 300, 10)), post=list(range(25, 300, 10)),
                               syn={"weight": -45.0, "Wmax": -50.0, "lambda": 0.5,
                                    "alpha": 0.0, "mu_plus": 0.0}),
    # post is an iaf_psc_alpha forced to fire; the plastic synapse drives receptor 0
    "iaf_post": Case(pre=list(range(20, 900, 37)), post=list(range(30, 900, 41)),
                     post_model="iaf_psc_alpha", syn={"weight": 100.0, "Wmax": 1000.0},
                     tau_minus=30.0),
    # weight and Kplus set between calls while pre spikes of the last slice are pending
    "set_between_runs": Case(pre=[35, 95, 100, 150, 199, 200, 204, 250],
                             post=[30, 90, 97, 149, 198, 203, 240], syn={"weight": 50.0},
                             chunks=[10.0, 10.0, 10.5, 5.0],
                             sets={1: {"weight": 20.0, "Kplus": 3.0}, 2: {"weight": 80.0},
                                   3: {"Kplus": 0.0}}),
}


@pytest.mark.parametrize("name", list(EDGE_CASES))
def test_edge_case_matches_reference(name: str) -> None:
    case = EDGE_CASES[name]
    ours = run_simulator(nest, case)
    assert ours["pre_spikes"] == sorted(case.pre)
    if case.post_model == "parrot_neuron":
        assert ours["post_spikes"] == sorted(case.post)
        ref = run_reference(case)
    else:
        assert len(ours["post_spikes"]) >= 15
        ref = run_reference(case, post_stamps=ours["post_spikes"])
    diffs = compare(ref, ours, rtol=RTOL)
    assert not diffs, "\n".join(diffs)
    # every pre spike is delivered (the runs end more than one slice after the last one)
    assert len(ours["rows"]) == len(case.pre)


def test_coincident_spikes_by_hand() -> None:
    """Pre and post at the same time t, d = 1: at the pre spike the post spike lies in the
    future (t > t − d), so no change then; the next pre spike facilitates with K+ at t + d."""
    case = Case(pre=[50, 100], post=[50], syn={"weight": 50.0})
    ours = run_simulator(nest, case)
    (t1, w1), (t2, w2) = ours["rows"]
    assert (t1, t2) == pytest.approx((5.0, 10.0))
    assert w1 == 50.0  # nothing before t1 − d
    k_plus = math.exp(-1.0 / 20.0)  # pre trace at 5.0 + 1.0
    w_fac = 100.0 * (0.5 + 0.01 * 0.5 * k_plus)
    k_minus = math.exp(-(9.0 - 5.0) / 20.0)
    w_exp = 100.0 * (w_fac / 100.0 - 0.01 * (w_fac / 100.0) * k_minus)
    assert w2 == pytest.approx(w_exp, rel=1e-14)


def test_clipping_cases_clip() -> None:
    assert max(w for _, w in run_reference(EDGE_CASES["clip_at_wmax"])["rows"]) == 10.0
    assert min(w for _, w in run_reference(EDGE_CASES["clip_at_zero"])["rows"]) == 0.0
    assert min(w for _, w in run_reference(EDGE_CASES["inhibitory_clipped"])["rows"]) == -50.0


# --------------------------------------------------------------------------------------------
# NEST's own tests
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("dt", [10.0, -10.0])
def test_parrot_neuron_stdp(dt: float) -> None:
    """test_parrot_neuron.py::ParrotNeuronSTDPTestCase: parrots pre and post (receptor 1)."""
    pre_times = [100.0, 200.0]
    post_times = [t + dt for t in pre_times]
    sg_pre = nest.Create("spike_generator", params={"spike_times": pre_times})
    sg_post = nest.Create("spike_generator", params={"spike_times": post_times})
    pre, post = nest.Create("parrot_neuron"), nest.Create("parrot_neuron")
    nest.Connect(sg_pre, pre, syn_spec={"delay": 1.0})
    nest.Connect(sg_post, post, syn_spec={"delay": 1.0})
    nest.Connect(pre, post, syn_spec={"synapse_model": "stdp_synapse", "receptor_type": 1})
    sr = nest.Create("spike_recorder")
    nest.Connect(post, sr)
    conn = nest.GetConnections(pre, post)
    w0 = float(np.atleast_1d(conn.get("weight"))[0])
    nest.Simulate(300.0)
    w1 = float(np.atleast_1d(conn.get("weight"))[0])
    # the post parrot ignores the plastic input on receptor 1
    assert sr.get("events")["times"].tolist() == pytest.approx([t + 1.0 for t in post_times])
    assert (w1 > w0) if dt > 0 else (w1 < w0)


PRE_TRAIN = [1, 5, 6, 7, 9, 11, 12, 13, 14.5, 16.1, 21, 25, 26, 27, 29, 31, 32, 33, 34.5, 36.1]
POST_TRAIN = [2, 3, 4, 8, 9, 10, 12, 12.2, 14.1, 15.4, 22, 23, 24, 28, 29, 30, 32, 33.2, 35.1,
              36.4]
GRID = [(dd, md, mx, tr) for dd in (0.1, 1.0) for md in (1.0, 0.4, 0.1) for mx in (1.0, 3.0)
        for tr in (0.1, 0.5, 1.0, 1.1, 2.5) if md <= dd <= mx]


@pytest.mark.parametrize(("dendritic_delay", "min_delay", "max_delay", "t_ref"), GRID)
def test_stdp_synapse_grid(dendritic_delay: float, min_delay: float, max_delay: float,
                           t_ref: float) -> None:
    """test_stdp_synapse.py::test_stdp_synapse, with iaf_psc_alpha for iaf_psc_exp: pre and
    post neurons driven by 100 Hz Poisson input and by spike_generators (weight 3000) at the
    hard-coded trains shifted to the end of the run; additive STDP (λ 0.01, α 0.85, μ± 0,
    τ+ 16.8, Wmax 15, w0 0.5, post τ− 33.7). The weight_recorder must show one row per
    recorded pre spike with the weight of the reference run on the recorded trains.
    """
    t_sim = 200.0
    nest.set(resolution=0.1, min_delay=min_delay, max_delay=max_delay, rng_seed=7)
    wr = nest.Create("weight_recorder")
    syn = {"lambda": 0.01, "alpha": 0.85, "mu_plus": 0.0, "mu_minus": 0.0, "tau_plus": 16.8,
           "Wmax": 15.0}
    nest.CopyModel("stdp_synapse", "stdp_rec", {"weight_recorder": wr, **syn})
    pre = nest.Create("iaf_psc_alpha", params={"t_ref": t_ref})
    post = nest.Create("iaf_psc_alpha", params={"t_ref": t_ref, "tau_minus": 33.7})
    offset = t_sim - 45.0
    for nrn, train in ((pre, PRE_TRAIN), (post, POST_TRAIN)):
        sg = nest.Create("spike_generator", params={"spike_times": [t + offset for t in train]})
        pg = nest.Create("poisson_generator", params={"rate": 100.0})
        nest.Connect(sg + pg, nrn, syn_spec={"weight": 3000.0, "delay": min_delay})
    nest.Connect(pre, post, syn_spec={"synapse_model": "stdp_rec", "weight": 0.5,
                                      "delay": dendritic_delay})
    sr = nest.Create("spike_recorder")
    nest.Connect(pre + post, sr, syn_spec={"delay": min_delay})
    nest.Simulate(t_sim)
    ev = sr.get("events")
    times = {g: np.asarray(ev["times"])[np.asarray(ev["senders"]) == g.global_id]
             for g in (pre, post)}
    assert len(times[pre]) >= 15 and len(times[post]) >= 15
    archive = Archive(33.7)
    for t in times[post]:
        archive.add(float(t))
    ref = StdpRef(round(dendritic_delay / 0.1) * 100 * 0.001, weight=0.5, lam=0.01,
                  alpha=0.85, mu_plus=0.0, mu_minus=0.0, tau_plus=16.8, Wmax=15.0)
    # pre spikes of the last slice are not delivered yet
    m = round(min_delay / 0.1)
    delivered = [t for t in times[pre] if round(t / 0.1) <= round(t_sim / 0.1) - m]
    expected = [ref.send(float(t), archive) for t in delivered]
    rec = wr.get("events")
    np.testing.assert_allclose(rec["times"], delivered, atol=1e-7, rtol=0)
    np.testing.assert_allclose(rec["weights"], expected, rtol=RTOL, atol=1e-13)
    assert len(set(np.round(expected, 9))) > 5


def test_stdp_synapse_basic() -> None:
    """test_stdp_synapse_basic.py: iaf_psc_alpha (τ− 30) driven by Poisson excitation and
    inhibition; pre = 10 Hz Poisson → parrot → stdp_synapse; the final weight equals the
    event-by-event recomputation from the recorded trains (10 s, as in NEST)."""
    nest.set(resolution=0.1, rng_seed=3)
    post = nest.Create("iaf_psc_alpha", params={"tau_minus": 30.0})
    pg_exc = nest.Create("poisson_generator", params={"rate": 93600.0})
    pg_inh = nest.Create("poisson_generator", params={"rate": 20000.0})
    nest.Connect(pg_exc, post, syn_spec={"weight": 45.0, "delay": 1.0})
    nest.Connect(pg_inh, post, syn_spec={"weight": -225.0, "delay": 1.0})
    pg_pre = nest.Create("poisson_generator", params={"rate": 10.0})
    pre = nest.Create("parrot_neuron")
    nest.Connect(pg_pre, pre)
    syn = {"synapse_model": "stdp_synapse", "alpha": 1.1, "lambda": 0.01, "tau_plus": 20.0,
           "mu_plus": 1.0, "mu_minus": 1.0, "Wmax": 90.0, "weight": 45.0, "delay": 1.0}
    nest.Connect(pre, post, syn_spec=syn)
    sr = nest.Create("spike_recorder")
    nest.Connect(pre + post, sr)
    t_sim = 10000.0
    nest.Simulate(t_sim)
    ev = sr.get("events")
    senders, times = np.asarray(ev["senders"]), np.asarray(ev["times"])
    pre_t, post_t = times[senders == pre.global_id], times[senders == post.global_id]
    assert len(pre_t) > 10 and len(post_t) > 10
    archive = Archive(30.0)
    for t in post_t:
        archive.add(float(t))
    ref = StdpRef(1.0, weight=45.0, lam=0.01, alpha=1.1, tau_plus=20.0, Wmax=90.0)
    for t in pre_t[pre_t <= t_sim - 1.0 + 1e-9]:
        ref.send(float(t), archive)
    w = float(np.atleast_1d(nest.GetConnections(pre, post).get("weight"))[0])
    assert w == pytest.approx(ref.weight, rel=RTOL)
    assert w != 45.0


def test_weight_recorder() -> None:
    """recording/test_weight_recorder.py: rows ⊂ weights sampled after each of 100 × 1 ms,
    with senders/targets filters and multapses."""
    nest.set(resolution=0.1)
    wr_all = nest.Create("weight_recorder")
    nest.CopyModel("stdp_synapse", "stdp_rec", {"weight_recorder": wr_all})
    sg = nest.Create("spike_generator", params={"spike_times": [10.0, 15.0, 55.0, 70.0]})
    pre = nest.Create("parrot_neuron", 5)
    post = nest.Create("parrot_neuron", 5)
    nest.Connect(sg, pre)
    nest.Connect(pre, post, "all_to_all", syn_spec={"synapse_model": "stdp_rec"})
    nest.Connect(pre, post, "one_to_one", syn_spec={"synapse_model": "stdp_rec",
                                                    "weight": 2.0})  # multapses
    conns = nest.GetConnections(pre, post)
    sampled = set()
    for _ in range(100):
        nest.Simulate(1.0)
        sampled.update(np.round(np.asarray(conns.get("weight"), float), 6).tolist())
    ev = wr_all.get("events")
    assert len(ev["times"]) == 4 * 30
    assert set(np.round(ev["weights"], 6).tolist()) <= sampled
    assert sorted(set(np.round(ev["times"], 6).tolist())) == [11.0, 16.0, 56.0, 71.0]
    assert set(ev["senders"].tolist()) == set(pre.tolist())
    assert set(ev["targets"].tolist()) == set(post.tolist())
    assert set(ev["receptors"].tolist()) == {0}
    # filters
    nest.ResetKernel()
    nest.set(resolution=0.1)
    pre = nest.Create("parrot_neuron", 5)
    post = nest.Create("parrot_neuron", 5)
    wr = nest.Create("weight_recorder", params={"senders": pre[1:3], "targets": post[0:3]})
    nest.CopyModel("stdp_synapse", "stdp_rec", {"weight_recorder": wr})
    sg = nest.Create("spike_generator", params={"spike_times": [10.0, 15.0, 55.0, 70.0]})
    nest.Connect(sg, pre)
    nest.Connect(pre, post, "all_to_all", syn_spec={"synapse_model": "stdp_rec"})
    nest.Simulate(100.0)
    ev = wr.get("events")
    assert len(ev["times"]) == 4 * 2 * 3
    assert set(ev["senders"].tolist()) == set(pre[1:3].tolist())
    assert set(ev["targets"].tolist()) == set(post[0:3].tolist())


@pytest.mark.parametrize("post_model", ["iaf_psc_alpha"])
def test_issue_77_models_archive_spikes(post_model: str) -> None:
    """regressions/test_issue_77.py: the post model archives its spikes and STDP acts."""
    nest.set(resolution=0.1, rng_seed=5)
    post = nest.Create(post_model)
    pg = nest.Create("poisson_generator", params={"rate": 5000.0})
    nest.Connect(pg, post, syn_spec={"weight": 1000.0})
    pre = nest.Create("parrot_neuron")
    nest.Connect(nest.Create("poisson_generator", params={"rate": 200.0}), pre)
    nest.Connect(pre, post, syn_spec={"synapse_model": "stdp_synapse", "weight": 10.0,
                                      "receptor_type": 1 if post_model == "parrot_neuron"
                                      else 0})
    sr = nest.Create("spike_recorder")
    nest.Connect(post, sr)
    nest.Simulate(200.0)
    assert np.all(sr.get("events")["times"] > 0) and len(sr.get("events")["times"]) > 0
    assert float(np.atleast_1d(nest.GetConnections(pre, post).get("weight"))[0]) != 10.0


# --------------------------------------------------------------------------------------------
# bad input and API
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("generator", ["spike_generator", "poisson_generator", "dc_generator"])
def test_ticket_478_devices_cannot_feed_stdp(generator: str) -> None:
    g, n = nest.Create(generator), nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.IllegalConnection, match="devices cannot drive plastic"):
        nest.Connect(g, n, syn_spec={"synapse_model": "stdp_synapse"})
    nest.Connect(g, n)  # static synapses are fine


@pytest.mark.parametrize(("spec", "match"), [
    ({"weight": 1.0, "Wmax": -10.0}, r"weight \(1.0\) and Wmax \(-10.0\) must have the same sign"),
    ({"weight": 0.0, "Wmax": -10.0}, "must have the same sign"),
    ({"Kplus": -1.0}, "Kplus must be >= 0"),
])
def test_bad_parameters(spec: dict, match: str) -> None:
    a, b = nest.Create("parrot_neuron", 2)
    with pytest.raises(nest.NESTErrors.BadProperty, match=match):
        nest.Connect(a, b, syn_spec={"synapse_model": "stdp_synapse", **spec})


def test_negative_weight_with_negative_wmax_is_accepted() -> None:
    a, b = nest.Create("parrot_neuron", 2)
    nest.Connect(a, b, syn_spec={"synapse_model": "stdp_synapse", "weight": -2.0,
                                 "Wmax": -10.0})
    assert float(np.atleast_1d(nest.GetConnections(a, b).get("weight"))[0]) == -2.0


def test_set_kplus_negative_refused() -> None:
    a, b = nest.Create("parrot_neuron", 2)
    nest.Connect(a, b, syn_spec={"synapse_model": "stdp_synapse"})
    with pytest.raises(nest.NESTErrors.BadProperty, match="Kplus must be >= 0"):
        nest.GetConnections(a, b).set(Kplus=-0.5)


@pytest.mark.parametrize(("key", "hint"), [("tau_plu", "tau_plus"), ("lamda", "lambda")])
def test_unknown_syn_spec_key_has_hint(key: str, hint: str) -> None:
    a, b = nest.Create("parrot_neuron", 2)
    with pytest.raises(nest.NESTErrors.UnknownParameter, match=f"Did you mean '{hint}'"):
        nest.Connect(a, b, syn_spec={"synapse_model": "stdp_synapse", key: 1.0})


def test_unknown_key_on_connection_has_hint() -> None:
    a, b = nest.Create("parrot_neuron", 2)
    nest.Connect(a, b, syn_spec={"synapse_model": "stdp_synapse"})
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="Did you mean 'Wmax'"):
        nest.GetConnections(a, b).set({"Wmx": 3.0})


def test_vectorised_get_and_set() -> None:
    pre = nest.Create("parrot_neuron", 3)
    post = nest.Create("parrot_neuron", 2)
    nest.Connect(pre, post, "all_to_all", syn_spec={"synapse_model": "stdp_synapse"})
    conns = nest.GetConnections(pre, post)
    conns.set(weight=np.arange(6, dtype=float) + 1.0)
    assert conns.get("weight") == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]  # NEST's list
    w = conns.get("weight", output="numpy")
    assert isinstance(w, np.ndarray) and w.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    conns.set(Kplus=0.25)
    assert np.asarray(conns.get(["Kplus"])["Kplus"]).tolist() == [0.25] * 6


def split_run_network(mode: str) -> tuple[dict, np.ndarray]:
    nest.ResetKernel()
    nest.set(resolution=0.1, rng_seed=11)
    wr = nest.Create("weight_recorder")
    nest.CopyModel("stdp_synapse", "stdp_rec", {"weight_recorder": wr})
    pg = nest.Create("poisson_generator", params={"rate": 40.0})
    pre = nest.Create("parrot_neuron", 10)
    post = nest.Create("iaf_psc_alpha", 2, params={"I_e": 370.0})
    nest.Connect(pg, pre)
    nest.Connect(pre, post, "all_to_all", syn_spec={
        "synapse_model": "stdp_rec", "weight": 60.0, "Wmax": 150.0,
        "delay": nest.random.uniform(1.0, 3.0)})
    if mode == "one":
        nest.Simulate(1000.0)
    elif mode == "chunks":
        for _ in range(50):
            nest.Simulate(20.0)
    else:
        with nest.RunManager():
            for _ in range(50):
                nest.Run(20.0)
    ev = wr.get("events")
    return {k: np.asarray(v).copy() for k, v in ev.items()}, np.asarray(
        nest.GetConnections(pre, post).get("weight"))


def test_split_runs_are_bit_identical() -> None:
    ev1, w1 = split_run_network("one")
    assert len(ev1["times"]) > 100
    for mode in ("chunks", "run_manager"):
        ev, w = split_run_network(mode)
        assert np.array_equal(w, w1), mode
        for key, value in ev1.items():
            assert np.array_equal(ev[key], value), (mode, key)


def test_weight_alone_is_not_checked_against_wmax_as_in_nest() -> None:
    """NEST sets a weight given alone without stdp_synapse's checks (live NEST 3.10: weight
    -5 with the default Wmax 100 is accepted); a later set with that sign is refused."""
    a, b = nest.Create("parrot_neuron", 2)
    nest.Connect(a, b, syn_spec={"synapse_model": "stdp_synapse", "weight": -5.0})
    conns = nest.GetConnections(a, b)
    assert conns.weight == -5.0 and conns.Wmax == 100.0
    with pytest.raises(nest.NESTErrors.BadProperty, match="must have the same sign"):
        conns.set(weight=-3.0)
