"""Random streams of the compiled kernel.

The kernel draws from one xoshiro256** generator whose 4-word state lives in a ``uint64``
array, so it can be saved, restored and advanced in compiled code. The state is seeded from
``rng_seed`` through :class:`numpy.random.SeedSequence`. Poisson variates use inversion by
sequential search for small means and Hörmann's PTRS transformed rejection for means ≥ 10
(both exact).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

STREAM_SIMULATION = 0
STREAM_CONSTRUCTION = 1


def seeded_state(seed: int, stream: int = STREAM_SIMULATION) -> np.ndarray:
    """Return a fresh xoshiro256** state (4 × uint64) for ``seed`` and stream number."""
    words = np.random.SeedSequence([int(seed), int(stream)]).generate_state(4, np.uint64)
    if not words.any():
        words[0] = 1
    return words.astype(np.uint64)


def construction_rng(seed: int, counter: int) -> np.random.Generator:
    """Return the numpy Generator used for the ``counter``-th randomised network call."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), STREAM_CONSTRUCTION, counter]))


@njit(inline="always")
def _rotl(x, k):
    return (x << uint64(k)) | (x >> uint64(64 - k))


@njit
def next_uint64(state: np.ndarray) -> np.uint64:
    """Advance the xoshiro256** ``state`` in place and return the next 64-bit word."""
    result = _rotl(state[1] * uint64(5), 7) * uint64(9)
    t = state[1] << uint64(17)
    state[2] ^= state[0]
    state[3] ^= state[1]
    state[1] ^= state[2]
    state[0] ^= state[3]
    state[2] ^= t
    state[3] = _rotl(state[3], 45)
    return result


@njit
def uniform(state: np.ndarray) -> float:
    """Return a double uniformly distributed on [0, 1)."""
    return float(next_uint64(state) >> uint64(11)) * (1.0 / 9007199254740992.0)


@njit
def poisson(state: np.ndarray, lam: float, exp_neg_lam: float) -> int:
    """Return a Poisson(``lam``) variate; ``exp_neg_lam`` must be ``exp(-lam)``; ``lam`` ≤ 0 gives 0."""
    if lam <= 0.0:
        return 0
    if lam < 10.0:
        # inversion by sequential search
        u = uniform(state)
        p = exp_neg_lam
        cdf = p
        k = 0
        while u > cdf:
            k += 1
            p *= lam / k
            cdf += p
            if p == 0.0 and cdf < u:  # numerical tail guard
                break
        return k
    # PTRS (Hörmann 1993)
    slam = math.sqrt(lam)
    loglam = math.log(lam)
    b = 0.931 + 2.53 * slam
    a = -0.059 + 0.02483 * b
    invalpha = 1.1239 + 1.1328 / (b - 3.4)
    vr = 0.9277 - 3.6224 / (b - 2.0)
    while True:
        u = uniform(state) - 0.5
        v = uniform(state)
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
