"""K− queries of the spike history: the shortcut used by stdp_synapse equals the full search."""

from __future__ import annotations

import numpy as np

from spikesim.kernel import archiving


def test_k_minus_below_equals_k_minus_before() -> None:
    rng = np.random.default_rng(5)
    cap = 12
    t = np.zeros((1, cap))
    k = np.zeros((1, cap))
    tau_minus = np.array([15.0])
    for _ in range(300):
        count = int(rng.integers(0, cap + 1))
        times = np.sort(np.round(rng.uniform(0.0, 20.0, count), 1))  # on the grid: ties happen
        t[0, :count] = times
        k[0, :count] = rng.uniform(0.5, 3.0, count)
        counts = np.array([count])
        t_query = float(np.round(rng.uniform(0.0, 22.0), 1))
        # the index stdp_synapse.send has after its window loop
        below = archiving.window_start(t, counts, 0, t_query)
        want = archiving.k_minus_before(t, k, counts, tau_minus, 0, t_query)
        got = archiving.k_minus_below(t, k, tau_minus, 0, below, t_query)
        assert got == want
