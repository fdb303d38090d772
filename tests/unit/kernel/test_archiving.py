"""The history queries that read a node's latest spike instead of its row give the same
results as the binary searches over the row, at and around every boundary."""

from __future__ import annotations

import math

import numpy as np

from spikesim.kernel import archiving
from spikesim.kernel.numerics import EXP_MEMO_LEN

EPS = archiving.STDP_EPS


def _memo() -> np.ndarray:
    """An empty exponential memo."""
    return np.full((2, EXP_MEMO_LEN), np.nan)


def _history(spike_times: list[float], mults: list[int]) -> archiving.History:
    """Node 1 archives ``spike_times`` (ms, sorted) with multiplicities ``mults``; node 0
    never spikes."""
    hist = archiving.empty_history(2, 16)
    hist.archiving[1] = True
    hist.tau_minus[1] = 13.0
    for t, m in zip(spike_times, mults, strict=True):
        archiving.archive(hist.t, hist.k, hist.m, hist.count, hist.last_spike, hist.k_minus,
                          hist.tau_minus, hist.before_last, 1, t, m)
    return hist


def _k_minus_by_search(hist: archiving.History, gid: int, t_query: float) -> float:
    """K− just before ``t_query`` by a search of the whole row (the definition)."""
    row = hist.t[gid, :hist.count[gid]]
    i = int(np.searchsorted(row, t_query - EPS, side="left")) - 1
    if i < 0:
        return 0.0
    return float(hist.k[gid, i] * math.exp((row[i] - t_query) / hist.tau_minus[gid]))


def _queries(spike_times: list[float]) -> list[float]:
    """Times at, just around and between the spikes, and beyond both ends."""
    out = [-5.0, 0.0, spike_times[-1] + 40.0]
    for t in spike_times:
        out += [t, t - EPS, t + EPS, t - 2 * EPS, t + 2 * EPS, t - 0.05, t + 0.05,
                np.nextafter(t - EPS, -np.inf), np.nextafter(t + EPS, np.inf)]
    return out


def test_queries_from_the_latest_spike_equal_the_searches_of_the_row() -> None:
    spike_times = [1.0, 2.5, 2.6, 7.3, 12.0]
    hist = _history(spike_times, [1, 2, 1, 1, 3])
    memo = _memo()
    for gid in (0, 1):
        for q in _queries(spike_times):
            assert archiving.window_start_in(hist, gid, q) == archiving.window_start(
                hist.t, hist.count, gid, q), (gid, q)
            fast = archiving.k_minus_in(hist, gid, q, memo)
            row = _k_minus_by_search(hist, gid, q)
            assert fast == row, (gid, q)  # the same bits, not only close
    assert archiving.k_minus_in(hist, 1, 12.5, memo) > 0.0  # the fast path was taken and is not 0


def test_queries_after_pruning_keep_their_results() -> None:
    spike_times = [1.0, 3.0, 5.0, 8.0, 9.5, 11.0]
    hist = _history(spike_times, [1] * 6)
    memo = _memo()
    queries = [q for q in _queries(spike_times) if q >= 8.0]
    before = [(archiving.window_start_in(hist, 1, q) - hist.count[1],
               archiving.k_minus_in(hist, 1, q, memo)) for q in queries]
    archiving.prune(hist.t, hist.k, hist.m, hist.count, 1, 8.0)
    assert hist.count[1] == 4  # 5.0 kept: K- just after 8.0 needs it
    after = [(archiving.window_start_in(hist, 1, q) - hist.count[1],
              archiving.k_minus_in(hist, 1, q, memo)) for q in queries]
    assert after == before


def test_before_last_is_the_spike_before_the_latest_or_inf_while_that_one_is_multiple() -> None:
    assert _history([1.0], [1]).before_last[1] == -np.inf
    assert _history([1.0, 2.5], [1, 1]).before_last[1] == 1.0
    assert _history([1.0, 2.5], [1, 2]).before_last[1] == np.inf
    assert _history([1.0, 2.5, 3.0], [1, 2, 1]).before_last[1] == 2.5
    hist = _history([1.0, 3.0, 5.0, 8.0], [1] * 4)
    archiving.prune(hist.t, hist.k, hist.m, hist.count, 1, 7.0)
    assert hist.before_last[1] == 5.0 and hist.count[1] == 2  # pruning keeps it
