"""Small scripts on NEST's rules for delays, multimeters, spike generators, RunManager and
plastic defaults: each case takes the simulator module (``nest`` or ``spikesim``) and returns
what a user would see. ``outcome`` turns a case into a comparable value (the error class name
when it raises). ``test_rule_cases.py`` runs every case in both simulators; the numbers from
NEST 3.10 are also written into ``tests/api/test_nest_rules.py`` for machines without NEST.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

CASES: dict[str, Callable[[Any], Any]] = {}


def case(f: Callable[[Any], Any]) -> Callable[[Any], Any]:
    CASES[f.__name__] = f
    return f


def outcome(sim: Any, name: str) -> Any:
    """The result of case ``name`` on ``sim`` after a ResetKernel, or its error's class."""
    sim.ResetKernel()
    try:
        result = CASES[name](sim)
    except Exception as e:  # the class is what both simulators must agree on
        return type(e).__name__
    return _rounded(result)


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, 9)
    if isinstance(value, (list, tuple)):
        return [_rounded(v) for v in value]
    if hasattr(value, "tolist"):
        return _rounded(value.tolist())
    return value


def _recorded_through_parrot(sim: Any, generator: Any) -> Any:
    """generator → parrot_neuron → spike_recorder; returns the recorder."""
    parrot = sim.Create("parrot_neuron")
    recorder = sim.Create("spike_recorder")
    sim.Connect(generator, parrot)
    sim.Connect(parrot, recorder)
    return recorder


@case
def default_delay_at_h_not_dividing_1ms(sim: Any) -> Any:
    sim.resolution = 0.3
    n = sim.Create("iaf_psc_alpha", 2)
    sim.Connect(n[0], n[1])
    return [sim.GetConnections().delay, sim.GetDefaults("static_synapse", "delay")]


@case
def multimeter_default_interval_at_h_0_3(sim: Any) -> Any:
    sim.resolution = 0.3
    n = sim.Create("iaf_psc_alpha", params={"I_e": 400.0})
    mm = sim.Create("multimeter", params={"record_from": ["V_m"]})
    sim.Connect(mm, n)
    sim.Simulate(6.0)
    return [mm.interval, mm.events["times"]]


@case
def multimeter_offset_below_one_step(sim: Any) -> Any:
    return sim.Create("multimeter", params={"offset": 0.05, "record_from": ["V_m"]}).offset


@case
def multimeter_offset_of_one_step(sim: Any) -> Any:
    n = sim.Create("iaf_psc_alpha")
    mm = sim.Create("multimeter", params={"offset": 0.1, "interval": 1.0, "record_from": ["V_m"]})
    sim.Connect(mm, n)
    sim.Simulate(3.0)
    return mm.events["times"]


@case
def multimeter_offset_of_two_steps_after_a_run(sim: Any) -> Any:
    n = sim.Create("iaf_psc_alpha", 2)
    sim.Connect(n[0], n[1])  # fixes the delay range at 1 ms
    sim.Simulate(2.0)
    for offset in (0.2, 0.1, 2.1):
        mm = sim.Create("multimeter", params={"offset": offset, "interval": 0.5,
                                              "record_from": ["V_m"]})
        sim.Connect(mm, n[0])
    sim.Simulate(3.0)
    return [sim.GetStatus(m, "events")[0]["times"] for m in
            sim.NodeCollection([3, 4, 5])]


@case
def multimeter_interval_set_after_connect(sim: Any) -> Any:
    mm = sim.Create("multimeter", params={"record_from": ["V_m"]})
    sim.Connect(mm, sim.Create("iaf_psc_alpha"))
    mm.interval = 2.0
    return mm.interval


@case
def multimeter_window_changed_between_runs(sim: Any) -> Any:
    n = sim.Create("iaf_psc_alpha")
    mm = sim.Create("multimeter", params={"record_from": ["V_m"], "interval": 0.5})
    sim.Connect(mm, n, syn_spec={"delay": 2.0})
    sim.Simulate(5.0)
    mm.set(start=3.0, stop=8.0)
    sim.Simulate(5.0)
    return mm.events["times"]


@case
def neuron_constants_set_inside_run_manager(sim: Any) -> Any:
    n = sim.Create("iaf_psc_alpha", params={"I_e": 500.0})
    with sim.RunManager():
        sim.Run(5.0)
        n.tau_m = 5.0
        n.C_m = 100.0
        sim.Run(5.0)
    sim.Simulate(5.0)  # the next Prepare applies them
    return n.V_m


@case
def refractory_time_set_inside_run_manager(sim: Any) -> Any:
    n = sim.Create("iaf_psc_alpha", params={"I_e": 1000.0})
    sr = sim.Create("spike_recorder")
    sim.Connect(n, sr)
    with sim.RunManager():
        sim.Run(10.0)
        n.t_ref = 6.0
        n.tau_syn_ex = 5.0
        sim.Run(20.0)
    sim.Simulate(20.0)
    return sr.events["times"]


@case
def generator_window_set_inside_run_manager(sim: Any) -> Any:
    n = sim.Create("iaf_psc_alpha")
    g = sim.Create("dc_generator", params={"amplitude": 500.0})
    sim.Connect(g, n)
    with sim.RunManager():
        sim.Run(5.0)
        g.set(start=8.0, amplitude=300.0)  # the amplitude applies at once, the window not
        sim.Run(5.0)
    return n.V_m


@case
def recorder_set_inside_run_manager(sim: Any) -> Any:
    sr = sim.Create("spike_recorder")
    sim.Connect(sim.Create("iaf_psc_alpha"), sr)
    with sim.RunManager():
        sim.Run(5.0)
        sr.start = 2.0
        sim.Run(5.0)
    return sr.start


@case
def shift_now_spikes_with_origin(sim: Any) -> Any:
    sg = sim.Create("spike_generator", params={"shift_now_spikes": True, "origin": 3.0})
    sr = _recorded_through_parrot(sim, sg)
    sim.Simulate(5.0)
    sg.spike_times = [1.0, 2.0, 4.0]  # 2.0 + origin 3.0 is now: moved one step on
    sim.Simulate(10.0)
    return [sr.events["times"], sg.spike_times]


@case
def spike_time_rounding_to_zero(sim: Any) -> Any:
    sg = sim.Create("spike_generator", params={"spike_times": [0.0004, 1.0]})
    sr = _recorded_through_parrot(sim, sg)
    sim.Simulate(5.0)
    return [sr.events["times"], sg.spike_times]


@case
def spike_time_zero(sim: Any) -> Any:
    return sim.Create("spike_generator", params={"spike_times": [0.0]}).spike_times


@case
def spike_times_reset_keeps_multiplicities(sim: Any) -> Any:
    sg = sim.Create("spike_generator", params={"spike_times": [1.0, 2.0, 3.0],
                                                "spike_multiplicities": [3, 2, 1]})
    sg.spike_times = [4.0]
    sr = _recorded_through_parrot(sim, sg)
    sim.Simulate(8.0)
    return [sr.events["times"], sg.spike_multiplicities]


@case
def copy_model_with_negative_wmax(sim: Any) -> Any:
    sim.CopyModel("stdp_synapse", "negative", {"Wmax": -1.0})
    return sim.GetDefaults("negative", "Wmax")


@case
def weight_recorder_ports_of_multapses(sim: Any) -> Any:
    wr = sim.Create("weight_recorder")
    sim.CopyModel("stdp_synapse", "recorded", {"weight_recorder": wr})
    sg = sim.Create("spike_generator", params={"spike_times": [1.0, 3.0]})
    p = sim.Create("parrot_neuron", 2)
    n = sim.Create("iaf_psc_alpha", 2)
    sim.Connect(sg, p)
    sim.Connect(p, n, syn_spec={"synapse_model": "recorded"})
    sim.Connect(p, n, syn_spec={"synapse_model": "recorded"})
    sim.Simulate(6.0)
    return [wr.events["ports"], sim.GetConnections(synapse_model="recorded").port]


@case
def hand_set_max_delay_at_h_0_3(sim: Any) -> Any:
    sim.resolution = 0.3
    sim.set(min_delay=0.3, max_delay=6.9)
    return [sim.min_delay, sim.max_delay]
