"""The exponential memo of the plastic synapses returns ``math.exp`` to the bit, hit or miss."""

from __future__ import annotations

import math

import numpy as np

from spikesim.kernel.numerics import EXP_MEMO_LEN, memo_exp


def test_memo_exp_is_the_c_library_exp_for_hits_misses_and_collisions() -> None:
    rng = np.random.default_rng(3)
    # grid differences as the synapses meet them (repeated: hits), random doubles (misses)
    # and more distinct arguments than the memo has slots (collisions evict entries)
    grid = -np.round(rng.uniform(0.0, 50.0, 4000), 1) / 20.0
    args = np.concatenate([grid, rng.normal(0.0, 3.0, 4 * EXP_MEMO_LEN), grid[::-1],
                           [0.0, -0.0, -745.2, 709.0, -np.inf, np.inf, np.nan]])
    memo = np.full((2, EXP_MEMO_LEN), np.nan)
    for x in args:
        got = memo_exp(memo, float(x))
        want = math.exp(float(x))
        assert got == want or (math.isnan(got) and math.isnan(want)), x
    assert np.count_nonzero(~np.isnan(memo[0])) > EXP_MEMO_LEN // 2  # the slots are spread
