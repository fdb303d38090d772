"""Integer codes of the node kinds: the devices the kernel implements itself, then the neuron
models, numbered from :data:`FIRST_NEURON_KIND` on in the order they are registered
(:mod:`spikesim.models.registry`; the built-in ones first)."""

POISSON_GENERATOR = 0
SPIKE_GENERATOR = 1
DC_GENERATOR = 2
SPIKE_RECORDER = 3
MULTIMETER = 4
VOLUME_TRANSMITTER = 5
WEIGHT_RECORDER = 6
#: the first kind code of a neuron model; every kind from here on is a neuron model
FIRST_NEURON_KIND = 7

#: kinds that send events straight to their targets during their own update
STIMULATOR_KINDS = (POISSON_GENERATOR, SPIKE_GENERATOR, DC_GENERATOR)
RECORDER_KINDS = (SPIKE_RECORDER, MULTIMETER, WEIGHT_RECORDER)


def is_neuron(kind: int) -> bool:
    """Whether ``kind`` is a neuron model (its spikes go through the slice register)."""
    return kind >= FIRST_NEURON_KIND
