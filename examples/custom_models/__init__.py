"""Neuron models defined outside spikesim, for ``examples/custom_model.py``."""
