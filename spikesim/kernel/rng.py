"""Random streams of the compiled kernel: one counter-based stream per generator connection.

Every poisson_generator → target connection draws from its own stream, a SplitMix64 sequence
whose key is derived from ``rng_seed`` and the connection's permanent id: draw number c of
the connection is ``mix64(key + c·γ)``. The stream does not depend on the order in which the
kernel processes connections or on how a simulation is split into runs, and adding nodes or
connections does not change the spikes of existing connections. Poisson counts use inversion
by sequential search for small means (searched in a CDF table made the same way when a
generator draws every step) and Hörmann's PTRS transformed rejection for means ≥ 10; gaps
between non-empty steps are drawn from the geometric distribution (all exact).

Connection rules and random parameters draw from a numpy ``Generator`` whose bit generator is
the kernel's ``rng_type``: NEST's six types, the same algorithms (Random123's Philox and
Threefry in 4x32 and 4x64, the 32- and 64-bit Mersenne Twister; from ``randomgen``), seeded
from ``rng_seed`` through a numpy ``SeedSequence`` (so the draws are NEST's distributions,
not NEST's numbers).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import randomgen
from numba import njit, uint64

GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
STREAM_CONSTRUCTION = 1

#: the streams of a train generator's connections, one entry per connection: its row in the
#: static table, its generator (local index), permanent id, stream key and draw counter, and
#: the model's own int64 ``state`` (-1: none yet)
TrainStreams = namedtuple("TrainStreams",
                          ["rows", "owner", "ids", "keys", "counters", "state"])


#: NEST's ``rng_types`` and the bit generator of each
BIT_GENERATORS = {
    "Philox_32": lambda seq: randomgen.Philox(seq, number=4, width=32),
    "Philox_64": lambda seq: randomgen.Philox(seq, number=4, width=64),
    "Threefry_32": lambda seq: randomgen.ThreeFry(seq, number=4, width=32),
    "Threefry_64": lambda seq: randomgen.ThreeFry(seq, number=4, width=64),
    "mt19937": randomgen.MT19937,
    "mt19937_64": randomgen.MT64,
}
DEFAULT_RNG_TYPE = "mt19937_64"


def construction_rng(seed: int, counter: int, rng_type: str = DEFAULT_RNG_TYPE
                     ) -> np.random.Generator:
    """Return the numpy Generator used for the ``counter``-th randomised network call."""
    seq = np.random.SeedSequence([int(seed), STREAM_CONSTRUCTION, counter])
    return np.random.Generator(BIT_GENERATORS[rng_type](seq))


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


@njit(inline="always")
def uniform_at(key: np.uint64, c: np.uint64) -> float:
    """Double on [0, 1) number ``c`` (counting from 1) of the stream with ``key``."""
    z = _mix64(key + c * uint64(0x9E3779B97F4A7C15))
    return float(z >> uint64(11)) * (1.0 / 9007199254740992.0)


@njit
def uniform(keys: np.ndarray, counters: np.ndarray, q: int) -> float:
    """Next double on [0, 1) of stream ``q`` (advances ``counters[q]``)."""
    c = counters[q] + uint64(1)
    counters[q] = c
    return uniform_at(keys[q], c)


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


#: entries of a Poisson CDF table (:func:`inversion_table`); P(X ≥ 32) < 3e-8 for λ < 10,
#: the means that :func:`poisson` draws by inversion
INVERSION_TABLE_LEN = 32
#: entries of the guide table of each CDF table (a power of two: u · len is exact); with 128
#: a search needs a second comparison for about one u in 20 at λ ≈ 2 (int16 entries: 256 B)
INVERSION_GUIDE_LEN = 128
#: below this mean Poisson counts are drawn by inversion, from it on by PTRS
INVERSION_MAX_LAMBDA = 10.0


@njit
def inversion_table(lam: float, exp_neg_lam: float, cdf: np.ndarray, guide: np.ndarray) -> None:
    """Fill ``cdf[k]`` with P(X ≤ k) for X ~ Poisson(``lam``), computed exactly as the
    sequential search of :func:`_inversion` computes it (so a search in the table returns the
    same k for the same u); entries past the first vanishing term are +inf, where the
    sequential search stops. ``guide[i]`` is the first k with ``cdf[k] ≥ i / len(guide)``
    (the last entry if none): where a search for u in [i/len, (i+1)/len) may start (Chen and
    Asau's guide table)."""
    p = exp_neg_lam
    total = p
    cdf[0] = total
    n = cdf.shape[0]
    for k in range(1, n):
        p *= lam / k
        if p == 0.0:
            for r in range(k, n):
                cdf[r] = np.inf
            break
        total += p
        cdf[k] = total
    k = 0
    for i in range(guide.shape[0]):
        while k < n - 1 and cdf[k] < i / guide.shape[0]:
            k += 1
        guide[i] = k


@njit(inline="always")
def inversion_in_table(u: float, cdf: np.ndarray, guide: np.ndarray, row: int, lam: float,
                       exp_neg_lam: float) -> int:
    """:func:`_inversion` by search in row ``row`` of the tables made by
    :func:`inversion_table`, from the guide's start (comparisons only, about one for any λ:
    fewer mispredicted branches than a search from 0); past the table's end the sequential
    search is run from the start. Every k below the guide's start has cdf[k] < u, so the
    result is the sequential search's."""
    k = guide[row, int(u * guide.shape[1])]
    n = cdf.shape[1]
    while u > cdf[row, k]:
        k += 1
        if k == n:
            return _inversion(u, lam, exp_neg_lam)
    return k


@njit
def poisson(keys: np.ndarray, counters: np.ndarray, q: int, lam: float,
            exp_neg_lam: float) -> int:
    """Poisson(``lam``) variate from stream ``q``; ``exp_neg_lam`` must be ``exp(-lam)``."""
    if lam <= 0.0:
        return 0
    if lam < INVERSION_MAX_LAMBDA:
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
