"""Integer codes of the node kinds: the devices the kernel implements itself, then the spike
generators (plug-ins, numbered from :data:`FIRST_SPIKE_GENERATOR_KIND` on), the train
generators (plug-ins, from :data:`FIRST_TRAIN_GENERATOR_KIND` on), the current generators
(plug-ins, from :data:`FIRST_CURRENT_GENERATOR_KIND` on) and the neuron models (from
:data:`FIRST_NEURON_KIND` on), each in the order they are registered
(:mod:`spikesim.models.registry`; the built-in ones first).

The tests below take a kind code or an array of them."""

from __future__ import annotations

from typing import Any

SPIKE_RECORDER = 1
MULTIMETER = 2
VOLUME_TRANSMITTER = 3
WEIGHT_RECORDER = 4
#: the first kind code of a spike generator (``SpikeGeneratorKind``: one spike train sent to
#: all its targets); up to FIRST_TRAIN_GENERATOR_KIND - 1
FIRST_SPIKE_GENERATOR_KIND = 8
#: the first kind code of a train generator (``TrainGeneratorKind``: a train of its own to
#: each target); up to FIRST_CURRENT_GENERATOR_KIND - 1
FIRST_TRAIN_GENERATOR_KIND = 20
#: the first kind code of a current generator (``CurrentGeneratorKind``); up to
#: FIRST_NEURON_KIND - 1
FIRST_CURRENT_GENERATOR_KIND = 32
#: the first kind code of a neuron model; every kind from here on is a neuron model
FIRST_NEURON_KIND = 64

RECORDER_KINDS = (SPIKE_RECORDER, MULTIMETER, WEIGHT_RECORDER)


def is_neuron(kind: Any) -> Any:
    """Whether ``kind`` is a neuron model (its spikes go through the slice register)."""
    return kind >= FIRST_NEURON_KIND


def is_spike_generator(kind: Any) -> Any:
    """Whether ``kind`` is a spike generator plug-in."""
    return (kind >= FIRST_SPIKE_GENERATOR_KIND) & (kind < FIRST_TRAIN_GENERATOR_KIND)


def is_train_generator(kind: Any) -> Any:
    """Whether ``kind`` is a train generator plug-in (a train of its own to each target)."""
    return (kind >= FIRST_TRAIN_GENERATOR_KIND) & (kind < FIRST_CURRENT_GENERATOR_KIND)


def is_current_generator(kind: Any) -> Any:
    """Whether ``kind`` is a current generator plug-in (it sends currents to neurons)."""
    return (kind >= FIRST_CURRENT_GENERATOR_KIND) & (kind < FIRST_NEURON_KIND)


def sends_spikes(kind: Any) -> Any:
    """Whether ``kind`` is a device that sends spikes: a spike or train generator plug-in."""
    return is_spike_generator(kind) | is_train_generator(kind)


def is_stimulator(kind: Any) -> Any:
    """Whether ``kind`` sends events straight to its targets during its own update."""
    return sends_spikes(kind) | is_current_generator(kind)
