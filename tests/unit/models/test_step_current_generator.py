"""step_current_generator against NEST 3.10: reference data (tests/data/nest-3.10/
step_current_generator.json, made by step_current.py there), a live cross-check where NEST is
installed, split runs, and NEST's refusals."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import spikesim as nest

DATA = Path(__file__).resolve().parents[2] / "data" / "nest-3.10"
sys.path.insert(0, str(DATA))
from step_current import run  # noqa: E402


def _assert_same(ours: dict, theirs: dict) -> None:
    assert ours["amplitude_times"] == theirs["amplitude_times"]
    for name in ("V_m", "I"):
        assert ours[name].keys() == theirs[name].keys()
        for sender, trace in theirs[name].items():
            np.testing.assert_allclose(ours[name][sender]["times"], trace["times"], rtol=0,
                                       atol=1e-9)
            np.testing.assert_allclose(ours[name][sender]["values"], trace["values"], rtol=0,
                                       atol=1e-9, err_msg=f"{name} of node {sender}")
    assert ours["spikes"]["senders"] == theirs["spikes"]["senders"]
    np.testing.assert_allclose(ours["spikes"]["times"], theirs["spikes"]["times"], atol=1e-9)


def test_matches_the_nest_reference_with_lists_set_during_the_run() -> None:
    reference = json.loads((DATA / "step_current_generator.json").read_text())
    ours = run(nest)
    assert len(ours["spikes"]["times"]) >= 3
    _assert_same(ours, reference)


@pytest.mark.nest
@pytest.mark.skipif(importlib.util.find_spec("nest") is None, reason="NEST not installed")
def test_matches_live_nest() -> None:
    import nest as pynest

    pynest.verbosity = pynest.VerbosityLevel.ERROR
    _assert_same(run(nest), run(pynest))


def _trace(runs: list[float]) -> tuple[np.ndarray, np.ndarray]:
    nest.ResetKernel()
    g = nest.Create("step_current_generator", params={
        "amplitude_times": [1.0, 7.7, 15.0], "amplitude_values": [400.0, 700.0, 100.0]})
    n = nest.Create("iaf_psc_alpha")
    nest.Connect(g, n, syn_spec={"delay": 1.5})
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    nest.Connect(mm, n)
    mm_i = nest.Create("multimeter", params={"record_from": ["I"], "interval": 0.1})
    nest.Connect(mm_i, g)
    for t in runs:
        nest.Simulate(t)
    return mm.get("events")["V_m"], mm_i.get("events")["I"]


def test_split_runs_are_bit_identical() -> None:
    one = _trace([30.0])
    for a, b in zip(one, _trace([7.6, 0.1, 7.3, 15.0]), strict=True):
        np.testing.assert_array_equal(a, b)
    assert one[1].max() == 700.0


@pytest.mark.parametrize(("params", "message"), [
    ({"amplitude_times": [1.0]}, "Amplitude times and values must be reset together"),
    ({"amplitude_times": [1.0, 2.0], "amplitude_values": [1.0]}, "have to be the same size"),
    ({"amplitude_times": [0.0], "amplitude_values": [1.0]}, "strictly positive times"),
    ({"amplitude_times": [1.05], "amplitude_values": [1.0]}, r"Time point 1\.05 is not"),
    ({"amplitude_times": [2.0, 2.0], "amplitude_values": [1.0, 2.0]}, "strictly increasing"),
])
def test_bad_lists_are_refused(params: dict, message: str) -> None:
    nest.ResetKernel()
    g = nest.Create("step_current_generator")
    with pytest.raises(nest.NESTErrors.BadProperty, match=message):
        g.set(params)


def test_allow_offgrid_times_only_before_or_with_the_lists() -> None:
    nest.ResetKernel()
    g = nest.Create("step_current_generator", params={"amplitude_times": [1.0],
                                                      "amplitude_values": [5.0]})
    with pytest.raises(nest.NESTErrors.BadProperty, match="allow_offgrid_times can only be"):
        g.set(allow_offgrid_times=True)
    g.set(allow_offgrid_times=True, amplitude_times=[1.05], amplitude_values=[5.0])
    assert g.get("amplitude_times") == pytest.approx([1.1])
