"""The cheap paths a closed-loop control step takes give what the general paths give.

A control step (set rates, Simulate, read ``n_events``, clear them) goes through cached node
groups, vectorised reads and bound checks, checks of only the keys being set, λ updated in
place when only rates changed and a clear of every spike recorder at once. Each test here
compares such a path with the general one or with the stored values it relies on.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import spikesim as nest
from spikesim.api.nodes import _plain
from spikesim.api.state import kernel
from spikesim.models.poisson_generator import PoissonArrays, PoissonGenerator

BadParameter = nest.NESTErrors.BadParameter
BadProperty = nest.NESTErrors.BadProperty
UnknownParameter = nest.NESTErrors.UnknownParameter


# --------------------------------------------------------------------------- node groups
def test_cached_node_groups_follow_reset() -> None:
    a = nest.Create("iaf_psc_alpha", 2)
    assert a.get("V_m") == (-70.0, -70.0)
    nest.ResetKernel()
    with pytest.raises(BadParameter, match="node id 2 does not exist"):
        a.get("V_m")
    with pytest.raises(BadParameter, match="node id 2 does not exist"):
        a.set(V_m=-60.0)
    nest.Create("parrot_neuron", 2)
    assert a.get("tau_minus") == (20.0, 20.0)
    with pytest.raises(UnknownParameter, match="parrot_neuron has no property 'V_m'"):
        a.get("V_m")
    a.set(tau_minus=[5.0, 6.0])
    assert a.get("tau_minus") == (5.0, 6.0)


def test_cached_node_groups_follow_load(tmp_path: Path) -> None:
    nest.Create("parrot_neuron", 2)
    path = nest.save(tmp_path / "snapshot")
    nest.ResetKernel()
    a = nest.Create("iaf_psc_alpha", 2)
    assert a.get("model") == ("iaf_psc_alpha", "iaf_psc_alpha")
    nest.load(path)
    assert a.get("model") == ("parrot_neuron", "parrot_neuron")


# --------------------------------------------------------------------------- reads
def _same(got: Any, expected: Any) -> bool:
    """Equal values of the same types (arrays element by element)."""
    if isinstance(expected, np.ndarray):
        return isinstance(got, np.ndarray) and np.array_equal(got, expected)
    if isinstance(expected, list):
        return isinstance(got, list) and all(_same(g, e) for g, e in zip(got, expected,
                                                                          strict=True))
    return type(got) is type(expected) and got == expected


@pytest.mark.parametrize("model", ["iaf_psc_alpha", "parrot_neuron", "poisson_generator",
                                   "spike_generator", "dc_generator", "spike_recorder",
                                   "multimeter", "weight_recorder", "volume_transmitter",
                                   "step_current_generator"])
def test_get_equals_stored_values_made_plain(model: str) -> None:
    """One kind (read as a whole) and mixed kinds (element by element) give, for every key,
    the stored values with numpy scalars made Python numbers."""
    nodes = nest.Create(model, 3)
    other = nest.Create("parrot_neuron")
    mixed = nodes + other
    impl = kernel.kinds[int(kernel.node_kind[nodes.tolist()[0]])]
    idx = np.arange(3)
    for key in impl.params:
        if key == "n_events":
            continue
        expected = [_plain(v) for v in impl.read(idx, key)]
        assert _same(list(nodes.get(key)), expected), key
        if key in kernel.kinds[int(kernel.node_kind[other.tolist()[0]])].params:
            assert _same(list(mixed.get(key))[:3], expected), key
    for key in ("global_id", "model", "local"):
        assert _same(list(mixed.get(key))[:3], list(nodes.get(key))), key


def test_n_events_of_mixed_recorders() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 1.0})
    nest.Connect(n, sr)
    nest.Connect(mm, n)
    nest.Simulate(30.0)
    recs = sr + mm
    counts = recs.get("n_events")
    assert counts == tuple(len(e["times"]) for e in recs.get("events"))
    assert all(type(c) is int for c in counts) and counts[0] > 0 and counts[1] > 0


# --------------------------------------------------------------------------- checks
def test_window_set_is_checked_against_stored_values() -> None:
    pg = nest.Create("poisson_generator", 2, {"start": [1.0, 2.0], "stop": [5.0, 6.0]})
    with pytest.raises(BadProperty, match=r"stop \(6\.0 ms\) must be greater than or equal "
                                          r"to start \(7\.0 ms\)"):
        pg.set(rate=[10.0, 20.0], start=[1.0, 7.0])
    with pytest.raises(BadProperty, match=r"stop \(0\.5 ms\) must be greater than or equal "
                                          r"to start \(1\.0 ms\)"):
        pg.set(stop=0.5)
    assert pg.get(["rate", "start", "stop"]) == {
        "rate": (0.0, 0.0), "start": (1.0, 2.0), "stop": (5.0, 6.0)}
    pg.set(rate=[10.0, 20.0])
    assert pg.get("rate") == (10.0, 20.0)


def test_recorder_set_checks_only_given_keys() -> None:
    sr = nest.Create("spike_recorder", 2)
    with pytest.raises(BadProperty, match="record_to must be 'memory' or 'ascii', got 'x'"):
        sr.set(n_events=0, record_to=["memory", "x"])
    with pytest.raises(BadProperty, match="n_events can only be set to 0"):
        sr.set(n_events=[0, 1], label="a")
    assert sr.get("label") == ("", "")
    sr.set(n_events=0)


@pytest.mark.parametrize(("model", "key", "bad"), [
    ("poisson_generator", "rate", -1.0), ("iaf_psc_alpha", "C_m", 0.0),
    ("iaf_psc_alpha", "t_ref", -0.5), ("multimeter", "interval", -2.0),
])
def test_out_of_bounds_value_in_a_list_fails_as_the_scalar(model: str, key: str,
                                                           bad: float) -> None:
    nodes = nest.Create(model, 3)
    before = nodes.get(key)
    with pytest.raises(BadProperty) as scalar:
        nodes[1].set({key: bad})
    with pytest.raises(BadProperty) as listed:
        nodes.set({key: [1.0, bad, 2.0]})
    assert str(listed.value) == str(scalar.value)
    assert nodes.get(key) == before


@pytest.mark.parametrize(("model", "key"), [("poisson_generator", "rate"),
                                            ("iaf_psc_alpha", "C_m"), ("iaf_psc_alpha", "I_e")])
def test_nan_in_a_list_is_refused_as_a_scalar_nan(model: str, key: str) -> None:
    nodes = nest.Create(model, 2)
    with pytest.raises(BadProperty, match=f"{model}: {key} must be a number .*, got nan") as listed:
        nodes.set({key: [-1.0, float("nan")]})
    with pytest.raises(BadProperty) as scalar:
        nodes.set({key: float("nan")})
    assert str(listed.value) == str(scalar.value)


# --------------------------------------------------------------------------- rates in place
def _closed_loop(also: str) -> list[np.ndarray]:
    """Spikes of a closed loop that sets new rates every step, and with ``also`` one more
    set that makes a kind dirty (so the general path runs)."""
    nest.ResetKernel()
    pgs = nest.Create("poisson_generator", 4)
    par = nest.Create("parrot_neuron", 4)
    n = nest.Create("iaf_psc_alpha", params={"I_e": 300.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(pgs, par, "one_to_one")
    nest.Connect(par, n, syn_spec={"weight": 50.0})
    nest.Connect(par + n, sr)
    rng = np.random.default_rng(5)
    for k in range(12):
        pgs.set(rate=rng.uniform(0.0, 3000.0, 4).tolist() if k % 3 else [0.0, 50.0] * 2)
        if also == "generators":
            pgs.set(start=0.0)
        elif also == "neuron":
            n.set(I_e=300.0)
        args = kernel.args
        nest.Simulate(10.0)
        if k:  # after the first run, a change of only rates keeps the arguments
            assert (kernel.args is args) == (also == "")
        pg = kernel.kinds[PoissonGenerator.kind]
        fresh = pg.derive(kernel.grid.resolution, kernel.grid)
        trains = next(a for a in kernel.args
                      if isinstance(a, tuple) and a and isinstance(a[0], PoissonArrays))
        given = trains[0]
        for name in ("lam", "exp_neg_lam"):
            np.testing.assert_array_equal(getattr(given, name), fresh[name])
        assert not pg.stale and not pg.dirty
    ev = sr.get("events")
    return [ev["senders"], ev["times"]]


def test_rates_updated_in_place_equal_the_general_path() -> None:
    in_place = _closed_loop("")
    assert len(in_place[0]) > 100
    for also in ("generators", "neuron"):
        for a, b in zip(in_place, _closed_loop(also), strict=True):
            np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------- clearing
def _cleared_events(all_at_once: bool) -> list[np.ndarray]:
    """Spikes of three recorders cleared together (every row goes) or one by one."""
    nest.ResetKernel()
    n = nest.Create("iaf_psc_alpha", 3, {"I_e": [400.0, 600.0, 800.0]})
    srs = nest.Create("spike_recorder", 3)
    nest.Connect(n, srs, "one_to_one")
    out = []
    for _ in range(3):
        nest.Simulate(50.0)
        if all_at_once:
            srs.set(n_events=0)
        else:
            for sr in srs:
                sr.set(n_events=0)
        assert srs.get("n_events") == (0, 0, 0)
        nest.Simulate(30.0)
        out += [np.stack([e["senders"], e["times"]]) for e in srs.get("events")]
    return out


def test_clearing_every_recorder_equals_clearing_one_by_one() -> None:
    together, one_by_one = _cleared_events(True), _cleared_events(False)
    assert sum(a.shape[1] for a in together) > 10
    for a, b in zip(together, one_by_one, strict=True):
        np.testing.assert_array_equal(a, b)


def test_clearing_some_recorders_keeps_the_others() -> None:
    n = nest.Create("iaf_psc_alpha", 3, {"I_e": [400.0, 600.0, 800.0]})
    srs = nest.Create("spike_recorder", 3)
    nest.Connect(n, srs, "one_to_one")
    nest.Simulate(100.0)
    before = srs.get("events")
    (srs[0] + srs[2]).set(n_events=0)
    after = srs.get("events")
    assert srs.get("n_events") == (0, len(before[1]["times"]), 0)
    assert len(before[1]["times"]) > 0 and len(after[0]["times"]) == 0
    np.testing.assert_array_equal(after[1]["times"], before[1]["times"])
    np.testing.assert_array_equal(after[1]["senders"], before[1]["senders"])


# --------------------------------------------------------------------------- rates
def _parrot_trains(set_second: float | None, reset_first: bool) -> list[np.ndarray]:
    nest.ResetKernel()
    pgs = nest.Create("poisson_generator", 2, {"rate": [800.0, 300.0]})
    par = nest.Create("parrot_neuron", 2)
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(pgs, par, "one_to_one")
    nest.Connect(par, sr)
    for _ in range(4):
        nest.Simulate(25.0)
        if set_second is not None:
            pgs[1].set(rate=set_second)
        if reset_first:
            pgs[0].set(rate=800.0)
    ev = sr.get("events")
    return [ev["times"][ev["senders"] == g] for g in par.tolist()]


def test_rate_change_invalidates_only_that_generators_streams() -> None:
    plain = _parrot_trains(None, False)
    changed = _parrot_trains(50.0, False)
    same_rate_set = _parrot_trains(None, True)
    assert len(plain[0]) > 20
    np.testing.assert_array_equal(changed[0], plain[0])
    assert not np.array_equal(changed[1], plain[1])
    for a, b in zip(same_rate_set, plain, strict=True):
        np.testing.assert_array_equal(a, b)

