"""parrot_neuron: ports of NEST 3.10 neurons/test_parrot_neuron.py, test_multiplicity.py,
test_neurons_handle_multiplicity.py and other/test_spike_transmission.py (nest-testsuite §3, §5).
"""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest


def test_repeat_spike() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    p = nest.Create("parrot_neuron")
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, p, syn_spec={"delay": 0.2})
    nest.Connect(p, sr)
    nest.Simulate(1.4)
    t = sr.get("events", "times")
    assert len(t) == 1 and t[0] == pytest.approx(1.2, abs=1e-12)


def test_ignore_spike_on_receptor_1() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    p = nest.Create("parrot_neuron")
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, p, syn_spec={"delay": 0.2, "receptor_type": 1})
    nest.Connect(p, sr)
    nest.Simulate(1.4)
    assert len(sr.get("events", "times")) == 0


def test_outgoing_multiplicity() -> None:
    sg = nest.Create("spike_generator", params={"spike_times": [1.0]})
    p = nest.Create("parrot_neuron")
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, p, syn_spec={"delay": 0.2})
    nest.Connect(sg, p, syn_spec={"delay": 0.2})
    nest.Connect(p, sr)
    nest.Simulate(1.4)
    np.testing.assert_allclose(sr.get("events", "times"), [1.2, 1.2], atol=1e-12)


def test_spike_multiplicity_parrot_neuron() -> None:
    """times [1, 2, 3], multiplicities [1, 3, 2]: parrot spikes at t + 1, m times each."""
    sg = nest.Create("spike_generator", params={"spike_times": [1.0, 2.0, 3.0],
                                                "spike_multiplicities": [1, 3, 2]})
    p = nest.Create("parrot_neuron")
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, p)
    nest.Connect(p, sr)
    nest.Simulate(5.0)
    np.testing.assert_allclose(sr.get("events", "times"), [2, 3, 3, 3, 4, 4], atol=1e-12)


def test_multiplicity_survives_neuron_to_neuron() -> None:
    """other/test_multiplicity.py: sg (m = 2) → parrot A → parrot B."""
    sg = nest.Create("spike_generator", params={"spike_times": [1.0],
                                                "spike_multiplicities": [2]})
    a = nest.Create("parrot_neuron")
    b = nest.Create("parrot_neuron")
    sr_a = nest.Create("spike_recorder")
    sr_b = nest.Create("spike_recorder")
    nest.Connect(sg, a)
    nest.Connect(a, b)
    nest.Connect(a, sr_a)
    nest.Connect(b, sr_b)
    nest.Simulate(5.0)
    np.testing.assert_allclose(sr_a.get("events", "times"), [2, 2], atol=1e-12)
    np.testing.assert_allclose(sr_b.get("events", "times"), [3, 3], atol=1e-12)


def test_parrot_multiplicity_weights_target() -> None:
    """A parrot event of multiplicity m adds m × weight to an iaf target."""
    sg = nest.Create("spike_generator", params={"spike_times": [1.0],
                                                "spike_multiplicities": [3]})
    sg1 = nest.Create("spike_generator", params={"spike_times": [2.0]})
    p = nest.Create("parrot_neuron")
    a, b = nest.Create("iaf_psc_alpha", 2)
    nest.Connect(sg, p)
    nest.Connect(p, a, syn_spec={"weight": 10.0})
    nest.Connect(sg1, b, syn_spec={"weight": 30.0})
    nest.Simulate(6.0)
    assert a.get("V_m") == pytest.approx(b.get("V_m"), rel=1e-14)
    assert a.get("V_m") > -70.0


@pytest.mark.parametrize("rule", ["one_to_one", "all_to_all"])
@pytest.mark.parametrize("n", [4, 5])
def test_spike_transmission(rule: str, n: int) -> None:
    """sg at 0.5 → pre parrots → post parrots: each post spikes once per partner at 2.5."""
    sg = nest.Create("spike_generator", params={"spike_times": [0.5]})
    pre = nest.Create("parrot_neuron", n)
    post = nest.Create("parrot_neuron", n)
    sr = nest.Create("spike_recorder")
    nest.Connect(sg, pre)
    nest.Connect(pre, post, rule)
    nest.Connect(post, sr)
    nest.Simulate(5.0)
    ev = sr.get("events")
    partners = 1 if rule == "one_to_one" else n
    np.testing.assert_allclose(ev["times"], 2.5, atol=1e-12)
    senders, counts = np.unique(ev["senders"], return_counts=True)
    np.testing.assert_array_equal(senders, post.tolist())
    assert np.all(counts == partners)


def test_poisson_multiplicity_kept() -> None:
    """ParrotNeuronPoissonTestCase: 1 MHz pg → parrot → parrot keeps every spike (1e6 ± 3000)."""
    nest.rng_seed = 123
    pg = nest.Create("poisson_generator", params={"rate": 1e6})
    p1, p2 = nest.Create("parrot_neuron", 2)
    sr = nest.Create("spike_recorder")
    nest.Connect(pg, p1)
    nest.Connect(p1, p2)
    nest.Connect(p2, sr)
    nest.Simulate(1003.0)
    n = len(sr.get("events", "times"))
    assert abs(n - 1e6) < 3 * 1000


def test_receptor_out_of_range() -> None:
    sg = nest.Create("spike_generator")
    p = nest.Create("parrot_neuron")
    with pytest.raises(nest.NESTErrors.UnknownReceptorType,
                       match=r"receptor_type 2 does not exist on parrot_neuron \(allowed: 0 or "
                             r"1\)"):
        nest.Connect(sg, p, syn_spec={"receptor_type": 2})


def test_defaults_and_bad_tau_minus() -> None:
    assert nest.GetDefaults("parrot_neuron", "tau_minus") == 20.0
    with pytest.raises(nest.NESTErrors.BadProperty,
                       match=r"parrot_neuron: tau_minus must be > 0 ms, got -1\.0"):
        nest.Create("parrot_neuron", params={"tau_minus": -1.0})


def test_multimeter_cannot_record_parrot() -> None:
    mm = nest.Create("multimeter", params={"record_from": ["V_m"]})
    p = nest.Create("parrot_neuron")
    with pytest.raises(nest.NESTErrors.IllegalConnection,
                       match="multimeter cannot record from parrot_neuron"):
        nest.Connect(mm, p)
