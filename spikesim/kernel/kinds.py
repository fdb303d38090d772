"""Integer codes of the node kinds: the devices the kernel implements itself, then the current
generators (plug-ins, numbered from :data:`FIRST_CURRENT_GENERATOR_KIND` on), then the neuron
models (from :data:`FIRST_NEURON_KIND` on), each in the order they are registered
(:mod:`spikesim.models.registry`; the built-in ones first)."""

POISSON_GENERATOR = 0
SPIKE_GENERATOR = 1
SPIKE_RECORDER = 2
MULTIMETER = 3
VOLUME_TRANSMITTER = 4
WEIGHT_RECORDER = 5
#: the first kind code of a current generator (``CurrentGeneratorKind``); up to
#: FIRST_NEURON_KIND - 1
FIRST_CURRENT_GENERATOR_KIND = 6
#: the first kind code of a neuron model; every kind from here on is a neuron model
FIRST_NEURON_KIND = 16

#: the stimulators the kernel implements itself (they send spikes)
SPIKE_STIMULATOR_KINDS = (POISSON_GENERATOR, SPIKE_GENERATOR)
RECORDER_KINDS = (SPIKE_RECORDER, MULTIMETER, WEIGHT_RECORDER)


def is_neuron(kind: int) -> bool:
    """Whether ``kind`` is a neuron model (its spikes go through the slice register)."""
    return kind >= FIRST_NEURON_KIND


def is_current_generator(kind: int) -> bool:
    """Whether ``kind`` is a current generator plug-in (it sends currents to neurons)."""
    return FIRST_CURRENT_GENERATOR_KIND <= kind < FIRST_NEURON_KIND


def is_stimulator(kind: int) -> bool:
    """Whether ``kind`` sends events straight to its targets during its own update."""
    return kind in SPIKE_STIMULATOR_KINDS or is_current_generator(kind)
