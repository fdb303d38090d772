"""NEST's own ``expm1``, so that propagators and weights agree with NEST 3.10 to the bit.

NEST's build looks for the C library's ``expm1`` with a malformed CMake check
(``check_function_exists(expm1 "math.h" HAVE_EXPM1)`` stores its answer in a variable named
``math.h``), so ``HAVE_EXPM1`` is never set and ``nest::numerics::expm1`` always takes its
fallback: the Taylor series for ``|x| <= ln 2``, ``exp(x) - 1`` beyond. It differs from the
C library's ``expm1`` in the last bits (e.g. x = -0.01: 2 ulp), and so do NEST's membrane
potentials; spikesim computes the same series.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_LN2 = math.log(2.0)
_EPS = float(np.finfo(np.float64).eps)


@njit(cache=True, inline="always")
def nest_expm1(x: float) -> float:
    """``exp(x) - 1`` as NEST 3.10 computes it (``libnestutil/numerics.h``)."""
    if x == 0.0:
        return 0.0
    if abs(x) > _LN2:
        return math.exp(x) - 1.0
    total = x
    term = x * x / 2.0
    n = 2
    while abs(term) > abs(total) * _EPS:
        total += term
        n += 1
        term *= x / n
    return total


@njit(cache=True)
def nest_expm1_array(x: np.ndarray) -> np.ndarray:
    """:func:`nest_expm1` of every element."""
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = nest_expm1(x[i])
    return out


@njit(cache=True, inline="always")
def hash_slot(x: float, bits: int) -> int:
    """A slot 0 … 2**bits − 1 of a memo keyed by ``x``: the top ``bits`` bits of the product of
    x's bits with 2**64/φ (Fibonacci hashing), which spreads nearby doubles."""
    return ((np.float64(x).view(np.int64) * -7046029254386353131) >> (64 - bits)) \
        & ((1 << bits) - 1)


#: log2 of the entries of an exponential memo
EXP_MEMO_BITS = 10
#: entries of an exponential memo (16 KiB, so it stays in the L1 cache)
EXP_MEMO_LEN = 1 << EXP_MEMO_BITS


@njit(cache=True, inline="always")
def memo_exp(memo: np.ndarray, x: float) -> float:
    """``math.exp(x)``, looked up in ``memo`` (row 0 the arguments, row 1 their values; one
    slot per hash of x's bits) and computed only on a miss: the same double either way. Plastic
    synapses meet the same time differences over and over (spike times lie on the grid, and
    the connections of one source share their last spike), so most exponentials are hits."""
    slot = hash_slot(x, EXP_MEMO_BITS)
    if memo[0, slot] != x:
        memo[0, slot] = x
        memo[1, slot] = math.exp(x)
    return memo[1, slot]
