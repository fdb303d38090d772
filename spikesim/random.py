"""Random parameters for Create, set and Connect (PyNEST ``nest.random``)."""

from spikesim.api.random import (
    Parameter,
    constant,
    exponential,
    lognormal,
    normal,
    uniform,
    uniform_int,
)

__all__ = ["Parameter", "constant", "exponential", "lognormal", "normal", "uniform", "uniform_int"]
