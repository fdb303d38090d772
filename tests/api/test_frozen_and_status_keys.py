"""Frozen neurons, NEST's per-node status keys (t_spike, thread_local_id, ...), the
waveform-relaxation and other kernel keys, and PyNEST's kernel attributes."""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest


@pytest.fixture(autouse=True)
def _reset() -> None:
    nest.ResetKernel()


def _frozen_run() -> tuple[dict, dict]:
    """Two neurons get the same spikes; the first is frozen for the first 10 ms."""
    sg = nest.Create("spike_generator", params={"spike_times": [2.0, 5.0, 7.3]})
    n = nest.Create("iaf_psc_alpha", 2)
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 1.0})
    nest.Connect(sg, n, syn_spec={"weight": 500.0, "delay": 1.5})
    nest.Connect(mm, n)
    n[0].frozen = True
    nest.Simulate(10.0)
    assert n.frozen == (True, False) and n[0].V_m == -70.0
    n[0].frozen = False
    nest.Simulate(20.0)
    ev = mm.events
    return ({"t": ev["times"][ev["senders"] == 2], "v": ev["V_m"][ev["senders"] == 2]},
            {"t": ev["times"][ev["senders"] == 3], "v": ev["V_m"][ev["senders"] == 3]})


def test_a_frozen_neuron_is_not_updated_nor_sampled_and_its_input_waits() -> None:
    frozen, free = _frozen_run()
    assert frozen["t"][0] == 11.0 and len(frozen["t"]) == 19  # no samples while frozen
    assert len(free["t"]) == 29
    # NEST 3.10's numbers: the spikes that arrived while frozen wait in the ring buffer and
    # are read when their slots come round after the thaw
    np.testing.assert_allclose(frozen["v"][:5], [-70.0, -68.2543, -63.4238, -58.4493, -70.0],
                               atol=1e-4)
    np.testing.assert_allclose(free["v"][3:5], [-69.7168, -68.2175], atol=1e-4)


def test_freezing_and_thawing_leaves_the_thawed_trajectory_unchanged() -> None:
    """NEST's test_multimeter_freeze_thaw: frozen phases only delay a driven neuron."""
    nrns = nest.Create("iaf_psc_alpha", 2, params={"I_e": 50.0})
    mm = nest.Create("multimeter", params={"interval": 0.5, "record_from": ["V_m"]})
    nest.Connect(mm, nrns)
    for frozen in (True, False, True, False):
        nrns[0].frozen = frozen
        nest.Simulate(5.0)
    v, senders = mm.events["V_m"], mm.events["senders"]
    first, second = v[senders == 1], v[senders == 2]
    assert (len(first), len(second)) == (18, 38)  # NEST 3.10
    np.testing.assert_array_equal(first, second[:len(first)])


def test_parrots_freeze_and_devices_refuse_it() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 3.0]})
    parrot = nest.Create("parrot_neuron", params={"frozen": True})
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, parrot)
    nest.Connect(parrot, sr)
    nest.Simulate(5.0)
    assert sr.n_events == 0
    for model in ("multimeter", "spike_recorder", "poisson_generator", "volume_transmitter"):
        device = nest.Create(model, params={"frozen": False})
        assert device.frozen is False
        with pytest.raises(nest.NESTErrors.BadProperty, match=f"{model} cannot be frozen"):
            device.frozen = True
    with pytest.raises(nest.NESTErrors.TypeMismatch, match="frozen must be True or False"):
        nest.Create("multimeter", params={"frozen": "yes"})


def test_t_spike_is_the_last_spike_time() -> None:
    nest.resolution = 2**-3
    neurons = nest.Create("iaf_psc_alpha", 2)
    parrot = nest.Create("parrot_neuron")
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 2.5]})
    nest.Connect(sg, parrot)
    assert neurons.t_spike == (-1.0, -1.0)
    neurons[0].V_m = neurons[0].V_th + 15.0
    nest.Simulate(2**-3)
    assert neurons.t_spike == (2**-3, -1.0)  # NEST's ticket 310
    nest.Simulate(5.0)
    assert parrot.t_spike == 3.5  # 2.5 ms + the 1 ms delay
    with pytest.raises(nest.NESTErrors.BadProperty, match="t_spike is read-only"):
        neurons.t_spike = 3.0


def test_tau_minus_triplet_is_a_neuron_parameter() -> None:
    nodes = nest.Create("parrot_neuron", params={"tau_minus_triplet": 125.0})
    assert nodes.tau_minus_triplet == 125.0
    assert nest.GetDefaults("iaf_psc_alpha", "tau_minus_triplet") == 110.0
    with pytest.raises(nest.NESTErrors.BadProperty, match="tau_minus_triplet"):
        nodes.tau_minus_triplet = 0.0


def test_thread_local_ids_and_device_threads_are_nests() -> None:
    """The values live NEST 3.10 gives with two threads: ids are assigned at Connect and
    Prepare; devices are on every thread and report thread 0."""
    nest.local_num_threads = 2
    a = nest.Create("iaf_psc_alpha", 3)
    assert a.thread_local_id == (-1, -1, -1)
    pg = nest.Create("poisson_generator")
    b = nest.Create("parrot_neuron", 2)
    nest.Connect(a[0], a[1])
    c = nest.Create("iaf_psc_alpha", 2)
    everything = a + pg + b + c
    assert everything.thread_local_id == (0, 0, 1, 1, 3, 2, -1, -1)
    nest.Simulate(1.0)
    assert everything.thread_local_id == (0, 0, 1, 1, 3, 2, 4, 3)
    assert everything.vp == (1, 0, 1, 0, 1, 0, 1, 0)
    assert nest.Create("spike_generator").vp == 0  # id 9: a device
    assert everything.node_uses_wfr == (False,) * 8


def test_status_of_memory_recorders_has_no_ascii_keys() -> None:
    mm = nest.Create("multimeter", 2, params={"record_to": ["memory", "ascii"]})
    assert "precision" not in mm[0].get() and "filenames" not in mm[0].get()
    assert mm[1].get("precision") == 3 and "filenames" in mm[1].get()
    stimulator = nest.Create("dc_generator", params={"label": "drive"}).get()
    assert stimulator["label"] == "drive" and stimulator["stimulus_source"] == ""
    with pytest.raises(nest.NESTErrors.BadProperty, match="unknown input backend 'mpi'"):
        nest.Create("poisson_generator", params={"stimulus_source": "mpi"})


def test_waveform_relaxation_keys_follow_nests_rules() -> None:
    assert (nest.use_wfr, nest.wfr_comm_interval, nest.wfr_tol, nest.wfr_max_iterations,
            nest.wfr_interpolation_order) == (True, 1.0, 1e-4, 15, 3)
    nest.set(use_wfr=True, wfr_comm_interval=2.0)
    nest.set(resolution=0.1)
    assert nest.wfr_comm_interval == 2.0
    nest.set(resolution=0.1, use_wfr=False)
    assert nest.wfr_comm_interval == 0.1
    nest.set(resolution=0.2)
    assert nest.wfr_comm_interval == 0.2
    for bad in ({"wfr_comm_interval": 0.5}, {"wfr_tol": -1.0}, {"wfr_max_iterations": 0},
                {"wfr_interpolation_order": 2}):
        with pytest.raises(nest.NESTErrors.KernelException):
            nest.set(**bad)
    nest.ResetKernel()
    with pytest.raises(nest.NESTErrors.KernelException, match="or equal to the resolution"):
        nest.set(resolution=0.1, wfr_comm_interval=0.05)
    nest.Create("iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.KernelException, match="after nodes have been created"):
        nest.use_wfr = False


def test_local_spike_counter_counts_the_last_run() -> None:
    sg = nest.Create("spike_generator",
                     params={"spike_times": [1.0, 2.0], "spike_multiplicities": [2, 3]})
    parrots = nest.Create("parrot_neuron", 2)
    nest.Connect(sg, parrots)
    assert nest.local_spike_counter == 0
    nest.Simulate(5.0)
    assert nest.local_spike_counter == 10  # NEST 3.10: 2 parrots x (2 + 3)
    nest.Simulate(5.0)
    assert nest.local_spike_counter == 0


def test_synapse_model_limit_and_fixed_tic_base_after_copy_model() -> None:
    assert nest.max_num_syn_models == 511 and nest.memory_size > 0
    for i in range(nest.max_num_syn_models - len(nest.synapse_models)):
        nest.CopyModel("static_synapse", f"syn_{i}")
    with pytest.raises(nest.NESTErrors.KernelException, match="Synapse model count exceeded"):
        nest.CopyModel("static_synapse", "one_too_many")
    with pytest.raises(nest.NESTErrors.KernelException,
                       match="Model defaults were modified: time representation"):
        nest.set(resolution=0.5, tics_per_ms=1000.0)


def test_multimeters_get_receptors_by_logger_and_steps_carry_offsets() -> None:
    nrn = nest.Create("iaf_psc_alpha")
    meters = [nest.Create("multimeter", params={"record_from": ["V_m"], "time_in_steps": s})
              for s in (False, True)]
    for mm in meters:
        nest.Connect(mm, nrn)
    assert [nest.GetConnections(mm).receptor for mm in meters] == [1, 2]  # NEST's loggers
    nest.Simulate(3.0)
    assert "offsets" not in meters[0].events
    assert meters[1].events["times"].tolist() == [10, 20] and \
        meters[1].events["offsets"].tolist() == [0.0, 0.0]
    with pytest.raises(nest.NESTErrors.BadProperty, match="time_in_steps cannot be changed"):
        meters[1].time_in_steps = False
    meters[1].time_in_steps = True  # unchanged: accepted
    # PyNEST's hierarchical get: the first key is the path, the last the name(s)
    np.testing.assert_array_equal(meters[0].get("events", "times", "V_m"),
                                  meters[0].get("events", "V_m"))
    assert isinstance(nest.to_json(nest.GetDefaults("iaf_psc_alpha")), str)


def test_get_nodes_and_print_nodes(capsys: pytest.CaptureFixture[str]) -> None:
    nest.Create("iaf_psc_alpha", 3, {"V_m": [-70.0, -60.0, -70.0]})
    nest.Create("spike_recorder")
    nest.Create("iaf_psc_alpha", 2)
    nest.Create("parrot_neuron")
    nest.PrintNodes()
    assert capsys.readouterr().out == ("1 .. 3 iaf_psc_alpha\n4      spike_recorder\n"
                                       "5 .. 6 iaf_psc_alpha\n7      parrot_neuron\n")
    assert nest.GetNodes().tolist() == list(range(1, 8))
    assert nest.GetNodes({"model": "iaf_psc_alpha"}).tolist() == [1, 2, 3, 5, 6]
    assert nest.GetNodes({"V_m": -70.0}).tolist() == [1, 3, 5, 6]  # NEST 3.10's answers
    assert len(nest.GetNodes({"foo": 1})) == 0 and len(nest.GetNodes({"model": "x"})) == 0


def test_cleanup_without_prepare_raises() -> None:
    with pytest.raises(nest.NESTErrors.KernelException, match="without Prepare"):
        nest.Cleanup()
    nest.Prepare()
    nest.Cleanup()


@pytest.mark.parametrize(("frozen_at", "frozen_for", "kept"), [
    (4, 2, [1, 2, 3]),  # thawed at a slice boundary: the unfinished slice's sample is lost
    (4, 1, [1, 2, 3, 4]),
    (4, 3, [1, 2, 3, 4]),  # handed over at step 6 while frozen: kept
    (2, 1, []),
    (1, 1, [1]),
])
def test_samples_of_an_unfinished_slice_before_a_freeze(frozen_at: int, frozen_for: int,
                                                        kept: list[int]) -> None:
    """NEST 3.10's numbers (h = 0.5 ms, min_delay 3 steps): its data logger restarts at a
    Prepare when the neuron was frozen over its next sample before the slice began."""
    nest.resolution = 0.5
    n = nest.Create("iaf_psc_alpha")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.5})
    nest.Connect(mm, n, syn_spec={"delay": 1.5})
    nest.Connect(n, nest.Create("spike_recorder"), syn_spec={"delay": 1.5})
    nest.Simulate(frozen_at * 0.5)
    n.frozen = True
    nest.Simulate(frozen_for * 0.5)
    n.frozen = False
    nest.Simulate(5.0)
    steps = np.rint(mm.events["times"] / 0.5).astype(int)
    assert steps[steps <= frozen_at + 1].tolist() == kept
