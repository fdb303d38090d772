"""spike_recorder, multimeter and voltmeter: ports of NEST 3.10 recording/test_multimeter*.py,
regressions/test_ticket_386.py and the recorder semantics in nest-models.md §4.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import spikesim as nest


def neuron_with_mm(**mm_params):
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], **mm_params})
    nest.Connect(mm, n)
    return n, mm


# --------------------------------------------------------------------------- spike_recorder
def test_spike_recorder_events_and_steps() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder")
    sr_steps = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(n, sr + sr_steps)
    nest.Simulate(20.0)
    ev = sr.get("events")
    np.testing.assert_allclose(ev["times"], [4.8, 11.6, 18.4], atol=1e-12)
    np.testing.assert_array_equal(ev["senders"], [1, 1, 1])
    assert ev["times"].dtype == np.float64
    np.testing.assert_array_equal(sr_steps.get("events", "times"), [48, 116, 184])
    assert sr.get("n_events") == 3


def test_spike_recorder_reports_tic_times() -> None:
    """Times are tics · 0.001 ms, as NEST reports them (step 137 → 13.700000000000001)."""
    sg = nest.Create("spike_generator", params={"spike_times": [13.7]})
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, sr)
    nest.Simulate(15.0)
    assert sr.get("events", "times")[0] == 137 * 100 * 0.001


def test_spike_recorder_records_last_slice() -> None:
    """Spikes reach the recorder when emitted: a spike at the last step is already there."""
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(n, sr)
    nest.Simulate(4.8)
    np.testing.assert_allclose(sr.get("events", "times"), [4.8])


def test_spike_recorder_window_on_stamp() -> None:
    """Recorded if origin+start < t ≤ origin+stop."""
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder", params={"start": 4.8, "stop": 11.6})
    sr2 = nest.Create("spike_recorder", params={"origin": 10.0, "start": -5.2, "stop": 1.6})
    nest.Connect(n, sr + sr2)
    nest.Simulate(30.0)
    np.testing.assert_allclose(sr.get("events", "times"), [11.6])
    np.testing.assert_allclose(sr2.get("events", "times"), [11.6])


def test_n_events_clear() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(n, sr)
    nest.Simulate(12.0)
    assert sr.n_events == 2
    sr.n_events = 0
    assert sr.n_events == 0 and len(sr.get("events", "times")) == 0
    nest.Simulate(10.0)
    np.testing.assert_allclose(sr.get("events", "times"), [18.4])


def test_n_events_only_zero() -> None:
    sr = nest.Create("spike_recorder")
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"spike_recorder: n_events can only be set to 0"):
        sr.n_events = 3


def test_recorder_cannot_be_source() -> None:
    sr = nest.Create("spike_recorder")
    n = nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="spike_recorder cannot be the source of a connection"):
        nest.Connect(sr, n)


def test_ascii_backend_writes_nests_format(tmp_path) -> None:
    nest.set(data_path=str(tmp_path), data_prefix="run_")
    n = nest.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    parrots = nest.Create("parrot_neuron", 9)  # 11 nodes: ids padded to two digits
    sr = nest.Create("spike_recorder", params={"record_to": "ascii", "label": "spk"})
    nest.Connect(n, sr)
    nest.Simulate(12.0)
    path = tmp_path / f"run_spk-{sr.global_id:02d}-0.dat"
    assert sr.filenames == [str(path)] and len(parrots) == 9
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# NEST version: 3.10.0")
    assert lines[1] == "# RecordingBackendASCII version: 2"
    assert lines[2:] == ["sender\ttime_ms", "1\t4.800", "1\t11.600"]  # NEST: 3 decimals
    nest.Simulate(7.0)  # the file grows with the events of later runs
    assert path.read_text().splitlines()[-1] == "1\t18.400"


def test_ascii_multimeter_precision_extension_and_steps(tmp_path) -> None:
    nest.set(data_path=str(tmp_path))
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={
        "record_to": "ascii", "record_from": ["V_m"], "interval": 1.0, "precision": 1,
        "file_extension": "txt", "time_in_steps": True})
    nest.Connect(mm, n)
    nest.Simulate(3.0)
    [name] = mm.filenames
    assert name == str(tmp_path / f"multimeter-{mm.global_id}-0.txt")
    lines = Path(name).read_text().splitlines()
    assert lines[2:] == ["sender\ttime_step\ttime_offset\tV_m", "1\t10\t0.0\t-70.0",
                         "1\t20\t0.0\t-70.0"]
    with pytest.raises(nest.NESTErrors.BadProperty, match="precision must be >= 0"):
        mm.precision = -1


def test_ascii_file_is_not_overwritten_unless_allowed(tmp_path) -> None:
    nest.set(data_path=str(tmp_path))
    sr = nest.Create("spike_recorder", params={"record_to": "ascii"})
    (tmp_path / f"spike_recorder-{sr.global_id}-0.dat").write_text("keep")
    with pytest.raises(nest.NESTErrors.KernelException, match="already exists and overwriting"):
        nest.Simulate(1.0)
    nest.ResetKernel()
    nest.set(data_path=str(tmp_path), overwrite_files=True)
    nest.Create("spike_recorder", params={"record_to": "ascii"})
    nest.Simulate(1.0)
    assert (tmp_path / "spike_recorder-1-0.dat").read_text().startswith("# NEST version")


# --------------------------------------------------------------------------- multimeter
def test_voltmeter_defaults() -> None:
    d = nest.GetDefaults("voltmeter")
    assert d["record_from"] == ["V_m"] and d["interval"] == 1.0
    assert nest.GetDefaults("multimeter", "record_from") == []


def test_recordables_at_resolution_interval() -> None:
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"interval": nest.resolution,
                                           "record_from": list(n.get("recordables"))})
    nest.Connect(mm, n)
    nest.Simulate(5.0)
    ev = mm.get("events")
    np.testing.assert_allclose(ev["times"], np.arange(1, 41) * 0.1, atol=1e-12)
    for key in ("V_m", "I_syn_ex", "I_syn_in"):
        assert len(ev[key]) == 40


def test_two_multimeters_identical() -> None:
    n = nest.Create("iaf_psc_alpha", params={"I_e": 600.0})
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 2.5]})
    nest.Connect(sg, n, syn_spec={"weight": -30.0})
    rec = ["V_m", "I_syn_in"]
    mm1 = nest.Create("multimeter", params={"interval": 0.1, "record_from": rec})
    mm2 = nest.Create("multimeter", params={"interval": 0.1, "record_from": rec})
    nest.Connect(mm1, n)
    nest.Connect(mm2, n)
    nest.Simulate(10.0)
    e1, e2 = mm1.get("events"), mm2.get("events")
    for key in ("times", "senders", *rec):
        np.testing.assert_array_equal(e1[key], e2[key])


def test_no_sample_at_zero_first_at_interval() -> None:
    _, mm = neuron_with_mm(interval=1.0)
    nest.Simulate(5.0)
    np.testing.assert_allclose(mm.get("events", "times"), [1.0, 2.0, 3.0, 4.0])


@pytest.mark.parametrize(("params", "t_sim", "expected"), [
    ({"interval": 3.0, "offset": 5.0}, 15.0, [5, 8, 11, 14]),
    ({"interval": 3.0, "offset": 5.0, "start": 20.0, "stop": 30.0}, 40.0, [23, 26, 29]),
])
def test_offset_semantics(params: dict, t_sim: float, expected: list) -> None:
    _, mm = neuron_with_mm(**params)
    nest.Simulate(t_sim)
    np.testing.assert_allclose(mm.get("events", "times"), expected)


def test_origin_moves_window() -> None:
    """The window moves with origin (NEST 3.10: stop 15, then origin 20)."""
    _, mm = neuron_with_mm(interval=3.0, offset=5.0, stop=15.0)
    nest.Simulate(20.0)
    mm.origin = 20.0
    nest.Simulate(20.0)
    np.testing.assert_allclose(mm.get("events", "times"), [5, 8, 11, 14, 23, 26, 29, 32, 35])


def test_multimeter_created_after_simulate() -> None:
    """A multimeter made after an earlier Simulate records the same samples as one made before."""
    n, mm = neuron_with_mm(interval=3.0, offset=5.0)
    nest.Simulate(10.0)
    mm2 = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 3.0,
                                            "offset": 5.0})
    nest.Connect(mm2, n)
    nest.Simulate(20.0)
    e1, e2 = mm.get("events"), mm2.get("events")
    np.testing.assert_allclose(e1["times"], [5, 8, 11, 14, 17, 20, 23, 26, 29])
    np.testing.assert_allclose(e2["times"], [11, 14, 17, 20, 23, 26, 29])
    np.testing.assert_array_equal(e1["V_m"][2:], e2["V_m"])


def test_readout_lag_one_slice() -> None:
    """min_delay 0.1, interval 0.1: after Simulate(3.0) 29 samples; the rest come next run."""
    nest.set(min_delay=0.1, max_delay=1.0)
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.1})
    nest.Connect(mm, n, syn_spec={"delay": 0.1})
    nest.Simulate(3.0)
    assert len(mm.get("events", "times")) == 29
    assert mm.n_events == 29
    nest.Simulate(0.1)
    assert len(mm.get("events", "times")) == 30


def test_multimeter_n_events_clear() -> None:
    _, mm = neuron_with_mm(interval=1.0)
    nest.Simulate(5.0)
    mm.n_events = 0
    nest.Simulate(5.0)
    np.testing.assert_allclose(mm.get("events", "times"), [5, 6, 7, 8, 9])
    assert mm.n_events == 5


def test_multimeter_two_neurons_senders() -> None:
    ns = nest.Create("iaf_psc_alpha", 2, params={"I_e": [0.0, 1000.0]})
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 1.0})
    nest.Connect(mm, ns)
    nest.Simulate(4.0)
    ev = mm.get("events")
    v0 = ev["V_m"][ev["senders"] == ns[0].global_id]
    v1 = ev["V_m"][ev["senders"] == ns[1].global_id]
    assert np.all(v0 == -70.0) and np.all(v1 > -70.0) and len(v0) == len(v1) == 3


def test_interval_not_multiple_of_resolution() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"multimeter: interval \(0\.15 ms\) must be a multiple of the "
                             r"resolution \(0\.1 ms\)"):
        nest.Create("multimeter", params={"interval": 0.15})


def test_interval_must_be_positive() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"multimeter: interval must be > 0 ms, got 0\.0"):
        nest.Create("multimeter", params={"interval": 0.0})


def test_record_from_fixed_after_connect() -> None:
    _, mm = neuron_with_mm(interval=1.0)
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="record_from cannot be changed after the multimeter has been "
                             "connected"):
        mm.record_from = ["I_syn_ex"]


def test_multimeter_must_be_source() -> None:
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"]})
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match=r"use Connect\(multimeter, neurons\)"):
        nest.Connect(n, mm)


def test_unknown_recorder_key() -> None:
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"multimeter has no parameter 'intervall'\. Did you mean 'interval'"):
        nest.Create("multimeter", params={"intervall": 1.0})


def test_split_runs_same_samples() -> None:
    """regressions/test_ticket_80_175_179 (voltmeter part): blocking does not change traces."""
    def run(blocks: list[float]) -> tuple[np.ndarray, np.ndarray]:
        nest.ResetKernel()
        _, mm = neuron_with_mm(interval=0.1)
        for t in blocks:
            nest.Simulate(t)
        ev = mm.get("events")
        return np.asarray(ev["times"]), np.asarray(ev["V_m"])

    t1, v1 = run([30.0])
    for blocks in ([10.0, 20.0], [0.1] * 10 + [29.0], [7.3, 7.7, 15.0]):
        t2, v2 = run(blocks)
        np.testing.assert_array_equal(t1, t2)
        np.testing.assert_array_equal(v1, v2)
