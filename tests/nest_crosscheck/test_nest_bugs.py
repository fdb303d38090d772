"""Two places where NEST 3.10 gives a wrong answer and spikesim the right one.

Each bug has a spikesim part that needs no NEST and checks the right answer, and a part marked
``nest`` that checks that live NEST 3.10 still deviates. When a NEST release fixes a bug, its
``nest`` test fails; then the README's list of differences from NEST needs updating.

1. **A pending spike is misrouted after a Connect between Simulate calls.** Spikes emitted in
   the last min_delay slice of a Simulate call are delivered at the start of the next one. With
   ``use_compressed_spikes`` (the default) NEST's spike register and receive buffer do not
   store the sender. They store its position among the sources that have connections of that
   synapse type, and these positions are ordered by node id
   (``SourceTable::fill_compressed_spike_data``, ``ConnectionManager::fill_target_buffer``).
   A Connect from a source with a lower node id that had no connections before takes an
   earlier position and moves the later sources up by one. ``update_connection_infrastructure``
   rebuilds the table at the next Prepare, but the pending entries keep their old positions.
   ``EventDeliveryManager::deliver_events_`` then resolves them through the new table, so the
   spike reaches another neuron's targets, with that neuron's delays, and its own targets get
   nothing. Minimal case: parrot p1 spikes at 9.5 ms, p1 → t1 (2 ms), Simulate(10),
   Connect(p0 → t0), Simulate(20). p0 gets no input at all, yet NEST makes t0 fire at 11.5 ms,
   and t1 stays silent. NEST without the late Connect, NEST with that connection made before
   one unsplit Simulate, NEST with ``use_compressed_spikes=False``, and spikesim all give
   t1 at 11.5 ms.

2. **stdp_dopamine_synapse loses a pre-before-post pair, depending on the split point, the
   node ids or deliver_interval.** The volume transmitter triggers its synapses inside its own
   ``update`` call (``volume_transmitter::update``); within a slice, nodes are updated one
   after another. When a pre spike's slice ends with a trigger, the pre spike is delivered
   after that trigger, so ``send`` sets ``t_last_update_`` back from t_trig to t_pre. The next
   trigger's window (t_pre − d, t_trig' − d] then overlaps the window that the first trigger
   read. ``get_history`` counts every read in ``access_counter_``, so a post spike in the
   overlap looks read by every synapse after the first read. ``ArchivingNode::set_spiketime``
   then deletes it at the next post spike that comes more than max_delay + min_delay after the
   entry that follows it, although the synapse still has to facilitate it. Whether that post
   spike is archived before the next trigger depends on whether the transmitter is updated
   before the post neuron (node ids), on deliver_interval, and on whether a Simulate call ends
   inside the trigger's slice after that post spike. Minimal case: pre parrot spikes at 9.1 ms,
   post parrot at 8.2, 8.3 and 10.4 ms, d = 1 ms, one dopamine spike reaches the transmitter
   at 14 ms, Simulate(20). All three post spikes come after the pre spike in dendritic time,
   so c gets three facilitations, and the closed form gives w = 1.084412665151699 (NEST
   unsplit, with the transmitter created first). NEST split at 10.4–10.9 ms, NEST with the
   transmitter created after the parrots, and NEST with deliver_interval=2 drop the pair
   (9.1, 8.2) and give 1.0552336036242247, the closed form without that post spike. spikesim
   gives 1.084412665151699 in all of these cases.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np
import pytest

import spikesim

H = 0.1
DOPA = "stdp_dopamine_synapse"


@pytest.fixture
def nest() -> Any:
    """Live NEST 3.10, quiet; the NEST tests skip without it."""
    nest = pytest.importorskip("nest")
    nest.verbosity = nest.VerbosityLevel.ERROR
    return nest


# ============================================================================================
# Bug 1: a spike pending over a Simulate boundary and a Connect made in between
# ============================================================================================
def pending_spike_run(sim: Any, split_at: float | None = 10.0, late_connect: bool = True,
                      md: float = 1.0, spike: float = 9.5, d_old: float = 2.0,
                      d_new: float = 2.0, n_new_targets: int = 1, t_total: float = 30.0,
                      kernel: dict[str, Any] | None = None) -> dict[str, list[float]]:
    """Parrot p1 spikes at ``spike`` and projects to t1; the silent parrot p0 (a lower node id,
    no input at all) gets a connection to t0 between two Simulate calls. ``split_at=None``:
    the p0 → t0 connection is made before one unsplit Simulate. Spike times of t1 and t0."""
    sim.ResetKernel()
    sim.set(resolution=H, min_delay=md, max_delay=3.0, **(kernel or {}))
    sg = sim.Create("spike_generator", params={"spike_times": [round(spike - md, 1)]})
    p0, p1 = sim.Create("parrot_neuron"), sim.Create("parrot_neuron")
    t1 = sim.Create("parrot_neuron")
    t0 = sim.Create("parrot_neuron", n_new_targets)
    sr = sim.Create("spike_recorder")
    sim.Connect(sg, p1, syn_spec={"delay": md})
    sim.Connect(p1, t1, syn_spec={"delay": d_old})
    sim.Connect(t1 + t0, sr, syn_spec={"delay": md})
    if split_at is None:
        if late_connect:
            sim.Connect(p0, t0, syn_spec={"delay": d_new})
        sim.Simulate(t_total)
    else:
        sim.Simulate(split_at)
        if late_connect:
            sim.Connect(p0, t0, syn_spec={"delay": d_new})
        sim.Simulate(round(t_total - split_at, 1))
    ev = sr.get("events")
    senders = np.atleast_1d(ev["senders"]).astype(int)
    times = np.round(np.atleast_1d(ev["times"]).astype(float), 6)
    return {"t1": sorted(times[senders == t1.global_id].tolist()),
            "t0": sorted(times[np.isin(senders, t0.tolist())].tolist())}


RIGHT = {"t1": [11.5], "t0": []}  # p1's spike at 9.5 + 2 ms; p0 never spikes
# (label, keyword arguments, right answer)
PENDING_CASES = [
    ("slice_boundary", {}, RIGHT),
    ("inside_last_slice", {"split_at": 9.7}, RIGHT),
    ("three_new_targets", {"n_new_targets": 3}, RIGHT),
    ("min_delay_0.5", {"md": 0.5, "spike": 9.7, "d_old": 0.5, "d_new": 1.5},
     {"t1": [10.2], "t0": []}),
]


@pytest.mark.parametrize(("label", "kw", "right"), PENDING_CASES, ids=[c[0] for c in PENDING_CASES])
def test_pending_spike_keeps_its_sender(label: str, kw: dict[str, Any],
                                        right: dict[str, list[float]]) -> None:
    """spikesim delivers p1's pending spike to t1 only, as without the late Connect and as
    in the unsplit run with the p0 → t0 connection made from the start."""
    assert pending_spike_run(spikesim, **kw) == right
    assert pending_spike_run(spikesim, **{**kw, "late_connect": False}) == right
    assert pending_spike_run(spikesim, **{**kw, "split_at": None}) == right


@pytest.mark.nest
def test_nest_misroutes_pending_spike(nest: Any) -> None:
    """NEST 3.10 hands p1's pending spike to the targets of the silent p0."""
    assert pending_spike_run(nest) == {"t1": [], "t0": [11.5]}
    assert pending_spike_run(nest, split_at=9.7) == {"t1": [], "t0": [11.5]}
    assert pending_spike_run(nest, n_new_targets=3) == {"t1": [], "t0": [11.5] * 3}
    # misrouted spikes travel with the other connection's delay (1.5 ms, not 0.5 ms)
    assert pending_spike_run(nest, md=0.5, spike=9.7, d_old=0.5, d_new=1.5) == {
        "t1": [], "t0": [11.2]}
    # the references, in NEST itself: no late Connect; the connection made before one
    # Simulate; split runs without spike compression; a split after the spike was delivered
    assert pending_spike_run(nest, late_connect=False) == RIGHT
    assert pending_spike_run(nest, split_at=None) == RIGHT
    assert pending_spike_run(nest, kernel={"use_compressed_spikes": False}) == RIGHT
    assert pending_spike_run(nest, split_at=11.0) == RIGHT


# --------------------------------------------------------------------------- random networks
def random_pending_spec(seed: int) -> dict[str, Any]:
    """2–4 source parrots spiking near the split (some silent), 2–4 target parrots, random
    edges before and after the split (delays in steps), split on or inside a slice, and
    some sources recorded as well."""
    rng = np.random.default_rng(seed)
    md = float(rng.choice([0.1, 0.3, 0.5, 1.0]))
    m = round(md / H)
    ns, nt = int(rng.integers(2, 5)), int(rng.integers(2, 5))
    split = int(rng.integers(5, 20)) * m + int(rng.choice([0, 0, int(rng.integers(0, m))]))
    trains = [sorted({int(x) for x in rng.integers(max(split - 2 * m, m + 2), split + m,
                                                   int(rng.integers(0, 3)))})
              for _ in range(ns)]

    def edges(p: float) -> list[tuple[int, int, int]]:
        return [(i, j, int(rng.integers(m, 31))) for i in range(ns) for j in range(nt)
                if rng.random() < p]

    return {"md": md, "m": m, "split": split, "total": split + 60, "trains": trains, "nt": nt,
            "before": edges(0.3), "after": edges(0.3),
            "recorded": [bool(rng.random() < 0.3) for _ in range(ns)]}


def random_pending_run(sim: Any, s: dict[str, Any]) -> Counter:
    """Events as (target index, step); recorded sources as (−1 − source index, step)."""
    sim.ResetKernel()
    sim.set(resolution=H, min_delay=s["md"], max_delay=3.0)
    srcs = sim.Create("parrot_neuron", len(s["trains"]))
    tgts = sim.Create("parrot_neuron", s["nt"])
    sr = sim.Create("spike_recorder")
    for i, train in enumerate(s["trains"]):
        if train:
            sg = sim.Create("spike_generator", params={
                "spike_times": [round((st - s["m"]) * H, 1) for st in train]})
            sim.Connect(sg, srcs[i], syn_spec={"delay": s["md"]})
    for a, j, d in s["before"]:
        sim.Connect(srcs[a], tgts[j], syn_spec={"delay": round(d * H, 1)})
    sim.Connect(tgts, sr, syn_spec={"delay": s["md"]})
    for i, rec in enumerate(s["recorded"]):
        if rec:
            sim.Connect(srcs[i], sr, syn_spec={"delay": s["md"]})
    sim.Simulate(round(s["split"] * H, 1))
    for a, j, d in s["after"]:
        sim.Connect(srcs[a], tgts[j], syn_spec={"delay": round(d * H, 1)})
    sim.Simulate(round((s["total"] - s["split"]) * H, 1))
    ev = sr.get("events")
    g_src, g_tgt = srcs[0].global_id, tgts[0].global_id
    out: Counter = Counter()
    for snd, t in zip(np.atleast_1d(ev["senders"]).astype(int),
                      np.atleast_1d(ev["times"]).astype(float), strict=True):
        step = round(t / H)
        out[(snd - g_tgt, step) if snd >= g_tgt else (-1 - (snd - g_src), step)] += 1
    return out


def pending_rules(s: dict[str, Any]) -> tuple[Counter, Counter]:
    """What a pending spike may do. A spike with stamp st is delivered at the start of the
    slice after the one it was emitted in; when that is at or after the split, it may go
    through the connections of its emission time (``before``) or through those of its delivery
    time (``before`` + ``after``). A spike delivered before the split only uses ``before``."""
    by_emission: Counter = Counter()
    by_delivery: Counter = Counter()
    m = s["m"]
    for i, train in enumerate(s["trains"]):
        for st in train:
            pending = m * ((st - 1) // m + 1) >= s["split"]
            for a, j, d in s["before"]:
                if a == i:
                    by_emission[(j, st + d)] += 1
                    by_delivery[(j, st + d)] += 1
            for a, j, d in s["after"]:
                if a == i and pending:
                    by_delivery[(j, st + d)] += 1
            if s["recorded"][i]:
                by_emission[(-1 - i, st)] += 1
                by_delivery[(-1 - i, st)] += 1
    return by_emission, by_delivery


def misrouted(got: Counter, s: dict[str, Any]) -> tuple[Counter, Counter]:
    """Events that neither rule allows, and events that both rules require but are missing."""
    by_emission, by_delivery = pending_rules(s)
    return got - (by_emission | by_delivery), (by_emission & by_delivery) - got


SEEDS = range(60)


def test_pending_spikes_random_networks() -> None:
    """spikesim never invents an event and never loses one that both rules agree on."""
    n_pending = 0
    for seed in SEEDS:
        s = random_pending_spec(seed)
        spurious, lost = misrouted(random_pending_run(spikesim, s), s)
        assert not spurious and not lost, (seed, s, dict(spurious), dict(lost))
        by_emission, by_delivery = pending_rules(s)
        n_pending += by_emission != by_delivery
    assert n_pending >= 10  # the cases do exercise pending spikes and late connections


@pytest.mark.nest
def test_nest_random_networks_misroute(nest: Any) -> None:
    """The same cases in NEST 3.10: several invent events or lose required ones."""
    bad = []
    for seed in SEEDS:
        s = random_pending_spec(seed)
        spurious, lost = misrouted(random_pending_run(nest, s), s)
        if spurious or lost:
            bad.append(seed)
    assert len(bad) >= 3, bad


# ============================================================================================
# Bug 2: stdp_dopamine_synapse and the archiver's history
# ============================================================================================
PRE, POST, DOPA_SPIKE = (9.1,), (8.2, 8.3, 10.4), (13.0,)  # parrot spike times (ms)
D = 1.0  # plastic delay = min_delay
T_TOTAL = 20.0


def generator(sim: Any, times: tuple[float, ...]) -> Any:
    """A spike_generator whose spikes make a parrot (1 ms away) spike at ``times``."""
    return sim.Create("spike_generator", params={"spike_times": [round(t - D, 1) for t in times]})


def dopamine_run(sim: Any, chunks: list[float], vt_first: bool = True,
                 deliver_interval: int = 1, manager: bool = False) -> dict[str, float]:
    """One plastic connection pre → post (parrots fed by spike generators, receptor 1);
    one dopamine parrot → volume transmitter (1 ms: n jumps at 14.0 ms). NEST's defaults:
    τ+ = 20, τc = 1000, τn = 200, A+ = 1, A− = 1.5, b = 0, weight 1."""
    sim.ResetKernel()
    sim.set(resolution=H)
    if vt_first:
        vt = sim.Create("volume_transmitter", params={"deliver_interval": deliver_interval})
    pre, post, dopa = (sim.Create("parrot_neuron") for _ in range(3))
    if not vt_first:
        vt = sim.Create("volume_transmitter", params={"deliver_interval": deliver_interval})
    sim.SetDefaults(DOPA, {"volume_transmitter": vt})
    for node, times in ((pre, PRE), (post, POST), (dopa, DOPA_SPIKE)):
        sim.Connect(generator(sim, times), node, syn_spec={"delay": D})
    sim.Connect(dopa, vt, syn_spec={"delay": D})
    sim.Connect(pre, post, syn_spec={"synapse_model": DOPA, "delay": D, "receptor_type": 1})
    conn = sim.GetConnections(pre, post)
    if manager:
        with sim.RunManager():
            for chunk in chunks:
                sim.Run(chunk)
    else:
        for chunk in chunks:
            sim.Simulate(chunk)
    st = conn.get(["weight", "c", "n"])
    return {k: float(np.atleast_1d(st[k])[0]) for k in ("weight", "c", "n")}


def pairing_closed_form(post: tuple[float, ...]) -> dict[str, float]:
    """The synapse rule by hand: each post spike t_i with t_i + d after the pre spike adds
    A+·exp(−(t_i + d − t_pre)/τ+) to c, which decays with τc; no post spike before
    t_pre − d, so no depression; n = 0 and b = 0 until the dopamine spike at t_da = 14 ms, then
    n = e^{−(t − t_da)/τn}/τn and w(T) = 1 + c(t_da)·(1 − e^{−k(T − t_da)})/(k·τn) with
    k = 1/τc + 1/τn."""
    tau_plus, tau_c, tau_n, t_pre, t_da = 20.0, 1000.0, 200.0, PRE[0], DOPA_SPIKE[0] + D
    assert all(t_pre < t + D < t_da for t in post)

    def c_at(t: float) -> float:
        return sum(math.exp(-(tp + D - t_pre) / tau_plus) * math.exp(-(t - tp - D) / tau_c)
                   for tp in post)

    k = 1.0 / tau_c + 1.0 / tau_n
    return {"weight": 1.0 + c_at(t_da) * -math.expm1(-k * (T_TOTAL - t_da)) / (k * tau_n),
            "c": c_at(T_TOTAL), "n": math.exp(-(T_TOTAL - t_da) / tau_n) / tau_n}


RIGHT_W = pairing_closed_form(POST)  # weight 1.084412665151699
DROPPED_W = pairing_closed_form(POST[1:])  # without the pair (9.1, 8.2): 1.0552336036242247


def close(got: dict[str, float], want: dict[str, float]) -> bool:
    return all(math.isclose(got[k], want[k], rel_tol=1e-12) for k in want)


def two_runs(t1: float) -> list[float]:
    return [t1, round(T_TOTAL - t1, 1)]


def test_closed_forms_differ() -> None:
    assert RIGHT_W["weight"] == pytest.approx(1.084412665151699, rel=1e-12)
    assert DROPPED_W["weight"] == pytest.approx(1.0552336036242247, rel=1e-12)
    assert RIGHT_W["c"] - DROPPED_W["c"] > 0.98


ALL_SPLITS = [round(0.1 * k, 1) for k in range(1, 200)]


def test_dopamine_weight_same_for_every_split() -> None:
    """spikesim: the closed form for one run, every single split point, 200 runs of 0.1 ms,
    and Run calls in a RunManager."""
    assert close(dopamine_run(spikesim, [T_TOTAL]), RIGHT_W)
    for t1 in ALL_SPLITS:
        assert close(dopamine_run(spikesim, two_runs(t1)), RIGHT_W), t1
    assert close(dopamine_run(spikesim, [0.1] * 200), RIGHT_W)
    assert close(dopamine_run(spikesim, [10.5, 9.5], manager=True), RIGHT_W)


@pytest.mark.parametrize(("vt_first", "deliver_interval"), [(False, 1), (True, 2), (False, 2)])
def test_dopamine_weight_independent_of_node_order_and_interval(
        vt_first: bool, deliver_interval: int) -> None:
    """spikesim: the same closed form with the transmitter created last and with
    deliver_interval 2, split or not."""
    for chunks in ([T_TOTAL], *(two_runs(t1) for t1 in (9.5, 10.0, 10.4, 10.5, 10.9, 11.0))):
        got = dopamine_run(spikesim, chunks, vt_first, deliver_interval)
        assert close(got, RIGHT_W), chunks


@pytest.mark.nest
def test_nest_dopamine_weight_depends_on_split_point(nest: Any) -> None:
    """NEST 3.10: right when unsplit (transmitter created first); a run split inside the
    slice [10, 11) ms after the post spike at 10.4 ms drops the pair (9.1, 8.2)."""
    assert close(dopamine_run(nest, [T_TOTAL]), RIGHT_W)
    for t1 in (9.0, 10.0, 10.3, 11.0, 15.0):
        assert close(dopamine_run(nest, two_runs(t1)), RIGHT_W), t1
    for t1 in (10.4, 10.5, 10.7, 10.9):
        assert close(dopamine_run(nest, two_runs(t1)), DROPPED_W), t1
    assert close(dopamine_run(nest, [10.5, 9.5], manager=True), DROPPED_W)
    assert close(dopamine_run(nest, [0.1] * 200), DROPPED_W)


@pytest.mark.nest
@pytest.mark.parametrize(("vt_first", "deliver_interval"), [(False, 1), (True, 2)])
def test_nest_dopamine_drops_pair_unsplit(nest: Any, vt_first: bool,
                                          deliver_interval: int) -> None:
    """NEST 3.10 drops the pair in one unsplit run too: with the transmitter created after
    the parrots (so updated after the post neuron), or with deliver_interval 2."""
    assert close(dopamine_run(nest, [T_TOTAL], vt_first, deliver_interval), DROPPED_W)


@pytest.mark.nest
def test_nest_archiver_prunes_entry_still_needed(nest: Any) -> None:
    """The mechanism: after Simulate(10.5) the post parrot has spiked three times, but NEST's
    history holds two entries. 8.2 ms is gone, although the trigger at 11 ms still reads the
    window (t_pre − d, 10] = (8.1, 10]."""
    nest.ResetKernel()
    vt = nest.Create("volume_transmitter")
    pre, post = nest.Create("parrot_neuron"), nest.Create("parrot_neuron")
    nest.SetDefaults(DOPA, {"volume_transmitter": vt})
    for node, times in ((pre, PRE), (post, POST)):
        nest.Connect(generator(nest, times), node)
    nest.Connect(pre, post, syn_spec={"synapse_model": DOPA, "receptor_type": 1})
    nest.Simulate(10.3)
    assert post.get("archiver_length") == 2  # 8.2, 8.3
    nest.Simulate(0.2)
    assert post.get("t_spike") == pytest.approx(10.4)
    assert post.get("archiver_length") == 2  # 8.3, 10.4: 8.2 was pruned
