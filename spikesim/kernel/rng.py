"""Random streams of the compiled kernel: one counter-based stream per generator connection.

Every poisson_generator → target connection draws from its own stream, a SplitMix64 sequence
whose key is derived from ``rng_seed`` and the connection's permanent id: draw number c of
the connection is ``mix64(key + c·γ)``. The stream does not depend on the order in which the
kernel processes connections or on how a simulation is split into runs, and adding nodes or
connections does not change the spikes of existing connections. Poisson counts use inversion
by sequential search for small means and Hörmann's PTRS transformed rejection for means ≥ 10;
gaps between non-empty steps are drawn from the geometric distribution (all exact).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
STREAM_CONSTRUCTION = 1


def construction_rng(seed: int, counter: int) -> np.random.Generator:
    """Return the numpy Generator used for the ``counter``-th randomised network call."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), STREAM_CONSTRUCTION, counter]))


def _mix64_np(z: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
        return z ^ (z >> np.uint64(31))


def connection_keys(seed: int, conn_ids: np.ndarray) -> np.ndarray:
    """Stream keys (uint64) of generator connections with permanent ids ``conn_ids``."""
    base = _mix64_np(np.array([seed], dtype=np.uint64) * GAMMA + np.uint64(0x5851F42D4C957F2D))
    with np.errstate(over="ignore"):
        return _mix64_np(base + (np.asarray(conn_ids, dtype=np.uint64) + np.uint64(1)) * GAMMA)


@njit(inline="always")
def _mix64(z):
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit
def uniform(keys: np.ndarray, counters: np.ndarray, q: int) -> float:
    """Next double on [0, 1) of stream ``q`` (advances ``counters[q]``)."""
    c = counters[q]
    counters[q] = c + uint64(1)
    z = _mix64(keys[q] + (c + uint64(1)) * uint64(0x9E3779B97F4A7C15))
    return float(z >> uint64(11)) * (1.0 / 9007199254740992.0)


@njit(inline="always")
def _inversion(u: float, lam: float, exp_neg_lam: float) -> int:
    """Smallest k with u ≤ P(X ≤ k) for X ~ Poisson(lam), by sequential search."""
    p = exp_neg_lam
    cdf = p
    k = 0
    while u > cdf:
        k += 1
        p *= lam / k
        cdf += p
        if p == 0.0:
            break
    return k


@njit
def poisson(keys: np.ndarray, counters: np.ndarray, q: int, lam: float,
            exp_neg_lam: float) -> int:
    """Poisson(``lam``) variate from stream ``q``; ``exp_neg_lam`` must be ``exp(-lam)``."""
    if lam <= 0.0:
        return 0
    if lam < 10.0:
        return _inversion(uniform(keys, counters, q), lam, exp_neg_lam)
    # PTRS (Hörmann 1993)
    slam = math.sqrt(lam)
    loglam = math.log(lam)
    b = 0.931 + 2.53 * slam
    a = -0.059 + 0.02483 * b
    invalpha = 1.1239 + 1.1328 / (b - 3.4)
    vr = 0.9277 - 3.6224 / (b - 2.0)
    while True:
        u = uniform(keys, counters, q) - 0.5
        v = uniform(keys, counters, q)
        us = 0.5 - abs(u)
        k = math.floor((2.0 * a / us + b) * u + lam + 0.43)
        if us >= 0.07 and v <= vr:
            return int(k)
        if k < 0 or (us < 0.013 and v > us):
            continue
        if (math.log(v) + math.log(invalpha) - math.log(a / (us * us) + b)) <= (
            -lam + k * loglam - math.lgamma(k + 1.0)
        ):
            return int(k)


@njit
def geometric_steps(keys: np.ndarray, counters: np.ndarray, q: int, lam: float) -> int:
    """Steps until the next step with at least one Poisson(``lam``) event, counting the
    current step as 1: ``1 + floor(E/lam)`` with E ~ Exp(1) (``P(no event) = exp(-lam)``)."""
    u = 1.0 - uniform(keys, counters, q)  # in (0, 1]
    gap = -math.log(u) / lam
    if gap > 4.0e18:
        return 2**62
    return 1 + int(gap)


@njit
def poisson_nonzero(keys: np.ndarray, counters: np.ndarray, q: int, lam: float,
                    exp_neg_lam: float) -> int:
    """Poisson(``lam``) conditioned on being ≥ 1 (inversion on the truncated distribution)."""
    u = exp_neg_lam + uniform(keys, counters, q) * (1.0 - exp_neg_lam)
    return max(_inversion(u, lam, exp_neg_lam), 1)
