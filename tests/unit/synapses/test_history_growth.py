"""Spike histories of plastic targets grow when no synapse has read them yet (regression)."""

from __future__ import annotations

import numpy as np
import pytest

import spikesim as nest
from spikesim.api.state import kernel


def test_history_grows_when_the_pre_neuron_never_spikes() -> None:
    post = nest.Create("parrot_neuron")
    times = np.round(np.linspace(1, 199, 60), 1).tolist()
    nest.Connect(nest.Create("spike_generator", params={"spike_times": times}), post)
    pre = nest.Create("parrot_neuron")
    nest.Connect(pre, post, syn_spec={"synapse_model": "stdp_synapse", "receptor_type": 1})
    nest.Simulate(200.0)
    gid = post.global_id
    assert kernel.history.count[gid] == 60
    stored = kernel.history.t[gid, :60]
    assert np.allclose(stored, np.asarray(times) + 1.0)
    assert kernel.history.t.shape[1] <= 128  # doubled a few times, not without bound


def test_stdp_weight_sign_checked_on_set() -> None:
    a = nest.Create("parrot_neuron", 2)
    nest.Connect(a[0], a[1], syn_spec={"synapse_model": "stdp_synapse", "weight": 1.0})
    conns = nest.GetConnections(synapse_model="stdp_synapse")
    with pytest.raises(nest.NESTErrors.BadProperty, match="must have the same sign"):
        conns.set(weight=-0.5)
    assert conns.get("weight") == 1.0
