"""Integer codes of the node kinds the compiled kernel knows (one per model implementation)."""

IAF_PSC_ALPHA = 0
PARROT_NEURON = 1
POISSON_GENERATOR = 2
SPIKE_GENERATOR = 3
DC_GENERATOR = 4
SPIKE_RECORDER = 5
MULTIMETER = 6
VOLUME_TRANSMITTER = 7
WEIGHT_RECORDER = 8
N_KINDS = 9

#: kinds whose spikes go through the slice register (neurons)
NEURON_KINDS = (IAF_PSC_ALPHA, PARROT_NEURON)
#: kinds that send events straight to their targets during their own update
STIMULATOR_KINDS = (POISSON_GENERATOR, SPIKE_GENERATOR, DC_GENERATOR)
RECORDER_KINDS = (SPIKE_RECORDER, MULTIMETER, WEIGHT_RECORDER)
