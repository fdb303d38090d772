"""Random parameters for Create, set and Connect (PyNEST ``nest.random``)."""

from spikesim.api.random import (
    Parameter,
    exponential,
    lognormal,
    normal,
    uniform,
    uniform_int,
)

__all__ = ["Parameter", "exponential", "lognormal", "normal", "uniform", "uniform_int"]
