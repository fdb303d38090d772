"""Kernel attributes, nest.set/get, models API (GetDefaults/SetDefaults/CopyModel) and errors."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import spikesim as nest

BUILTIN_NODES = {"iaf_psc_alpha", "parrot_neuron", "poisson_generator", "spike_generator",
                 "dc_generator", "spike_recorder", "multimeter", "voltmeter"}


# --------------------------------------------------------------------------- kernel attributes
def test_kernel_defaults() -> None:
    assert nest.resolution == 0.1
    assert nest.rng_seed == 143202461
    assert nest.biological_time == 0.0
    assert nest.min_delay == 0.1 and nest.max_delay == 0.1
    assert nest.local_num_threads == 1 and nest.total_num_virtual_procs == 1
    assert nest.print_time is False and nest.overwrite_files is False
    assert nest.network_size == 0 and nest.num_connections == 0
    assert set(nest.connection_rules) == {"all_to_all", "one_to_one", "fixed_indegree",
                                          "fixed_outdegree", "fixed_total_number",
                                          "pairwise_bernoulli", "pairwise_poisson",
                                          "symmetric_pairwise_bernoulli"}
    assert isinstance(nest.__version__, str)


def test_module_attributes_set_and_get() -> None:
    nest.resolution = 0.2
    nest.rng_seed = 77
    nest.print_time = False
    nest.overwrite_files = True
    nest.local_num_threads = 1
    assert nest.get("resolution") == 0.2 and nest.GetKernelStatus("rng_seed") == 77
    assert nest.GetKernelStatus(["resolution", "overwrite_files"]) == [0.2, True]
    assert nest.get("resolution", "rng_seed") == {"resolution": 0.2, "rng_seed": 77}
    assert nest.GetKernelStatus()["resolution"] == 0.2


def test_nest_set_kwargs() -> None:
    nest.set(resolution=0.5, rng_seed=3, min_delay=1.0, max_delay=3.0)
    assert (nest.resolution, nest.rng_seed, nest.min_delay, nest.max_delay) == (0.5, 3, 1.0, 3.0)


def test_print_time_reports(capsys) -> None:
    nest.print_time = True
    nest.Simulate(1.0)
    assert "[spikesim] simulated 0.0 → 1.0 ms in" in capsys.readouterr().err


def _recorded_network(print_time: bool) -> tuple[dict, dict]:
    nest.ResetKernel()
    nest.set(rng_seed=5, print_time=print_time)
    pg = nest.Create("poisson_generator", params={"rate": 8000.0})
    neurons = nest.Create("iaf_psc_alpha", 20)
    sr = nest.Create("spike_recorder")
    mm = nest.Create("multimeter", params={"record_from": ["V_m"]})
    nest.Connect(pg, neurons, syn_spec={"weight": 30.0, "delay": 1.5})
    nest.Connect(neurons, neurons, {"rule": "fixed_indegree", "indegree": 5},
                 {"weight": 20.0, "delay": 2.0})
    nest.Connect(neurons, sr)
    nest.Connect(mm, neurons)
    nest.Simulate(1000.3)  # 10 003 steps: slices of 101 steps, the last one shorter
    return sr.get("events"), mm.get("events")


def test_print_time_runs_in_slices_with_the_same_result(capsys) -> None:
    plain_spikes, plain_vm = _recorded_network(False)
    sliced_spikes, sliced_vm = _recorded_network(True)
    assert len(plain_spikes["times"]) > 1000
    for events, reference in ((sliced_spikes, plain_spikes), (sliced_vm, plain_vm)):
        for key, values in reference.items():
            assert np.array_equal(events[key], values), key
    assert "simulated 0.0 → 1000.3 ms" in capsys.readouterr().err


def test_run_reports_progress_per_hundredth() -> None:
    from spikesim.api.state import kernel

    nest.ResetKernel()
    nest.Create("iaf_psc_alpha")
    calls: list[tuple[int, int]] = []
    nest.Prepare()
    kernel.run(25.1, progress=lambda done, total: calls.append((done, total)))
    nest.Cleanup()
    assert len(calls) == 84 and calls[-1] == (251, 251)  # 251 steps in slices of 3
    assert all(b[0] - a[0] == 3 for a, b in itertools.pairwise(calls[:-1]))
    assert nest.biological_time == pytest.approx(25.1)


def test_set_unknown_kernel_key() -> None:
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"the kernel has no property 'resolutoin'\. Did you mean "
                             r"'resolution'\?"):
        nest.set(resolutoin=0.1)
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="has no property 'min_dalay'"):
        nest.SetKernelStatus({"min_dalay": 1.0})
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"the kernel has no property 'resolutoin'"):
        nest.GetKernelStatus("resolutoin")


def test_set_read_only_kernel_key() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="kernel property 'biological_time' is read-only"):
        nest.set(biological_time=5.0)
    with pytest.raises(AttributeError, match="`network_size` is a read only kernel attribute"):
        nest.network_size = 3  # PyNEST's error for a module attribute
    with pytest.raises(AttributeError, match="no kernel attribute 'network_sise'"):
        nest.network_sise = 3
    assert type(nest).keep_source_table._default is True
    nest.set(biological_time=0.0)  # NEST accepts 0 (nothing to reset at 0)
    nest.Simulate(1.0)
    with pytest.raises(nest.NESTErrors.BadProperty, match="'biological_time' is read-only"):
        nest.set(biological_time=0.0)


@pytest.mark.parametrize("key", ["local_num_threads", "total_num_virtual_procs"])
def test_thread_count_is_accepted_and_maps_nodes_to_vps_as_nest(key: str) -> None:
    nest.set(**{key: 4})
    assert nest.local_num_threads == 4 and nest.total_num_virtual_procs == 4
    nodes = nest.Create("parrot_neuron", 6)
    assert list(nodes.vp) == [1, 2, 3, 0, 1, 2] and nodes.thread == nodes.vp
    with pytest.raises(nest.NESTErrors.KernelException,
                       match=r"Number of threads unchanged\. Error conditions: Nodes exist\."):
        nest.set(**{key: 2})
    nest.set(**{key: 4})  # the same count is no change
    nest.ResetKernel()
    assert nest.local_num_threads == 1


@pytest.mark.parametrize("value", [0, -2, 1.5, True, "2"])
def test_thread_count_must_be_a_positive_integer(value) -> None:
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=f"local_num_threads must be an integer >= 1, got {value!r}"):
        nest.set(local_num_threads=value)
    assert nest.local_num_threads == 1


def test_thread_count_is_fixed_once_defaults_or_delays_change_as_in_nest() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match="incompatible with the number of"):
        nest.set(local_num_threads=2, total_num_virtual_procs=3)
    nest.CopyModel("static_synapse", "my_static")
    with pytest.raises(nest.NESTErrors.KernelException, match="Model defaults were modified"):
        nest.local_num_threads = 2
    nest.ResetKernel()
    nest.set(min_delay=0.5, max_delay=2.0)
    with pytest.raises(nest.NESTErrors.KernelException, match="Delay extrema have been set"):
        nest.local_num_threads = 2
    nest.ResetKernel()
    nest.Simulate(1.0)
    with pytest.raises(nest.NESTErrors.KernelException,
                       match="Network has been simulated"):
        nest.local_num_threads = 2


def _plastic_network_spikes(threads: int) -> list[float]:
    nest.ResetKernel()
    nest.set(local_num_threads=threads, rng_seed=7)
    noise = nest.Create("poisson_generator", params={"rate": 8000.0})
    parrots = nest.Create("parrot_neuron", 20)
    neurons = nest.Create("iaf_psc_alpha", 5)
    recorder = nest.Create("spike_recorder")
    nest.Connect(noise, parrots)
    nest.Connect(parrots, neurons, {"rule": "fixed_indegree", "indegree": 10},
                 {"synapse_model": "stdp_synapse", "weight": nest.random.uniform(20.0, 60.0)})
    nest.Connect(neurons, recorder)
    nest.Simulate(300.0)
    return list(recorder.events["times"])


def test_results_do_not_depend_on_the_thread_count() -> None:
    one = _plastic_network_spikes(1)
    assert len(one) > 20
    assert _plastic_network_spikes(2) == one and _plastic_network_spikes(3) == one


def test_unknown_module_attribute() -> None:
    with pytest.raises(AttributeError, match="module 'spikesim' has no attribute 'resolutoin'"):
        nest.resolutoin  # noqa: B018


def test_verbosity() -> None:
    nest.set_verbosity("M_ERROR")
    assert nest.get_verbosity() == nest.VerbosityLevel.ERROR
    nest.verbosity = nest.VerbosityLevel.WARNING
    assert nest.verbosity == nest.VerbosityLevel.WARNING
    nest.set_verbosity(100)
    assert nest.verbosity == nest.VerbosityLevel.QUIET
    with pytest.raises(nest.NESTErrors.BadParameter, match="unknown verbosity 'M_LOUD'"):
        nest.set_verbosity("M_LOUD")
    with pytest.raises(nest.NESTErrors.BadParameter, match="unknown verbosity level 3"):
        nest.set_verbosity(3)
    nest.set_verbosity("M_INFO")


# --------------------------------------------------------------------------- models
def test_model_lists() -> None:
    assert set(nest.node_models) >= BUILTIN_NODES
    assert "static_synapse" in nest.synapse_models
    assert set(nest.GetKernelStatus("node_models")) == set(nest.node_models)


def test_get_defaults_forms() -> None:
    d = nest.GetDefaults("static_synapse")
    assert d["weight"] == 1.0 and d["delay"] == 1.0 and d["synapse_model"] == "static_synapse"
    assert nest.GetDefaults("iaf_psc_alpha", "C_m") == 250.0
    assert nest.GetDefaults("iaf_psc_alpha", ["C_m", "tau_m"]) == [250.0, 10.0]  # as PyNEST
    assert nest.GetDefaults("spike_recorder")["element_type"] == "recorder"
    assert nest.GetDefaults("poisson_generator")["element_type"] == "stimulator"


def test_set_defaults_affects_new_nodes_only() -> None:
    a = nest.Create("iaf_psc_alpha")
    nest.SetDefaults("iaf_psc_alpha", {"I_e": 50.0})
    nest.SetDefaults("iaf_psc_alpha", "tau_m", 12.0)
    b = nest.Create("iaf_psc_alpha")
    assert a.get("I_e") == 0.0 and b.get("I_e") == 50.0 and b.get("tau_m") == 12.0


def test_set_defaults_validation_is_transactional() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match=r"V_reset \(-50\.0 mV\) must be"):
        nest.SetDefaults("iaf_psc_alpha", {"I_e": 3.0, "V_reset": -50.0})
    assert nest.GetDefaults("iaf_psc_alpha", "I_e") == 0.0
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"static_synapse has no parameter 'wait'"):
        nest.SetDefaults("static_synapse", {"weight": 3.0, "wait": 1.0})
    assert nest.GetDefaults("static_synapse", "weight") == 1.0


def test_copy_model_node() -> None:
    nest.CopyModel("iaf_psc_alpha", "fast_iaf", {"tau_m": 2.0})
    assert "fast_iaf" in nest.node_models
    n = nest.Create("fast_iaf")
    assert n.get("tau_m") == 2.0 and n.get("model") == "fast_iaf"
    assert nest.GetDefaults("iaf_psc_alpha", "tau_m") == 10.0
    nest.SetDefaults("fast_iaf", {"I_e": 1.0})
    assert nest.GetDefaults("iaf_psc_alpha", "I_e") == 0.0


def test_copy_model_synapse() -> None:
    nest.CopyModel("static_synapse", "slow", {"delay": 3.0})
    assert "slow" in nest.synapse_models
    assert nest.GetDefaults("slow", "delay") == 3.0
    assert nest.GetDefaults("static_synapse", "delay") == 1.0


def test_copy_model_errors() -> None:
    with pytest.raises(nest.NESTErrors.NESTError,
                       match="CopyModel: a model called 'iaf_psc_alpha' already exists"):
        nest.CopyModel("iaf_psc_alpha", "iaf_psc_alpha")
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match="CopyModel: the new name must be a non-empty string, got ''"):
        nest.CopyModel("iaf_psc_alpha", "")
    with pytest.raises(nest.NESTErrors.UnknownModelName,
                       match=r"'iaf_psc_alfa' is not a known model\. Did you mean "
                             r"'iaf_psc_alpha'( or '[a-z_]+')?\?"):
        nest.CopyModel("iaf_psc_alfa", "x")
    with pytest.raises(nest.NESTErrors.BadProperty, match="C_m must be > 0"):
        nest.CopyModel("iaf_psc_alpha", "bad_iaf", {"C_m": -1.0})
    assert "bad_iaf" not in nest.node_models


def test_get_defaults_errors() -> None:
    with pytest.raises(nest.NESTErrors.UnknownModelName, match="is not a known model"):
        nest.GetDefaults("iaf_psc_beta")
    with pytest.raises(nest.NESTErrors.UnknownParameter,
                       match=r"iaf_psc_alpha has no parameter 'tau_mm'\. Did you mean 'tau_m'"):
        nest.GetDefaults("iaf_psc_alpha", "tau_mm")


# --------------------------------------------------------------------------- error classes
@pytest.mark.parametrize(("name", "builtin"), [
    ("BadProperty", ValueError), ("BadDelay", ValueError), ("BadParameter", ValueError),
    ("UnknownModelName", KeyError), ("UnknownParameter", KeyError),
    ("UnaccessedDictionaryEntry", KeyError), ("IllegalConnection", ValueError),
    ("UnknownReceptorType", ValueError), ("KernelException", RuntimeError),
    ("KernelStateError", RuntimeError), ("NotImplemented", NotImplementedError),
    ("NumericalInstability", FloatingPointError), ("TypeMismatch", TypeError),
    ("DependencyNotInstalled", ImportError),
])
def test_error_classes_subclass_builtins(name: str, builtin: type) -> None:
    cls = getattr(nest.NESTErrors, name)
    assert issubclass(cls, builtin) and issubclass(cls, nest.NESTError)


def test_key_error_message_is_readable() -> None:
    with pytest.raises(KeyError) as info:
        nest.Create("iaf_psc_alfa")
    assert str(info.value).startswith("'iaf_psc_alfa' is not a known node model.")


def test_build_info_has_nests_keys() -> None:
    info = nest.build_info
    for key in ("version", "have_threads", "have_mpi", "have_gsl", "have_music", "exitcode"):
        assert key in info
    assert info["have_threads"] is True and info["have_mpi"] is False
    assert info["version"].startswith("spikesim ")
