"""Post-synaptic spike history of archiving nodes (NEST ``ArchivingNode``), for STDP.

Each neuron that is the target of a plastic connection archives its spikes: at a spike at
t_sp (ms) with multiplicity m, K− ← K−·exp((t_last − t_sp)/τ−) + 1 is applied m times and one
entry (t_sp, K− after the m increments, m) is stored; it stands for m entries at the same
time. Rows of the history arrays are node ids; entries of a row are sorted by time. Per
node, ``last_spike`` and ``k_minus`` are the latest entry's time and K−, and ``before_last``
the time of the entry before it (−inf if none), or +inf while the latest entry has
multiplicity > 1: a window that starts after ``before_last`` holds at most the latest spike,
once, which a send reads without touching the row.

Queries (``eps`` = 1e-6 ms, NEST's ``stdp_eps``):

* window (t1, t2]: entries with t1 + eps ≤ t_i < t2 + eps;
* K−(t) used for depression: the latest entry with t_i < t − eps, decayed to t; 0 if none.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from spikesim.kernel.jit import nrt_free
from spikesim.kernel.numerics import memo_exp

STDP_EPS = 1.0e-6

History = namedtuple(
    "History",
    ["archiving", "tau_minus", "last_spike", "k_minus", "count", "t", "k", "m", "before_last"],
)


def empty_history(n_nodes: int, capacity: int) -> History:
    """History arrays for node ids 0..n_nodes with ``capacity`` entries per node."""
    n = n_nodes + 1
    return History(
        np.zeros(n, np.bool_), np.full(n, 20.0), np.full(n, -1.0), np.zeros(n),
        np.zeros(n, np.int64), np.zeros((n, capacity)), np.zeros((n, capacity)),
        np.zeros((n, capacity), np.int64), np.full(n, -np.inf),
    )


@nrt_free
def archive(t: np.ndarray, k: np.ndarray, m_arr: np.ndarray, count: np.ndarray,
            last_spike: np.ndarray, k_minus: np.ndarray, tau_minus: np.ndarray,
            before_last: np.ndarray, gid: int, t_sp: float, m: int) -> bool:
    """Archive a spike of node ``gid``; return True if its history row is now full."""
    before = last_spike[gid] if count[gid] > 0 else -np.inf
    before_last[gid] = before if m == 1 else np.inf
    km = k_minus[gid]
    for _ in range(m):
        km = km * math.exp((last_spike[gid] - t_sp) / tau_minus[gid]) + 1.0
        last_spike[gid] = t_sp
    k_minus[gid] = km
    c = count[gid]
    t[gid, c] = t_sp
    k[gid, c] = km
    m_arr[gid, c] = m
    count[gid] = c + 1
    return c + 1 >= t.shape[1]


@njit(cache=True, inline="always")
def window_start(t: np.ndarray, count: np.ndarray, gid: int, t1: float) -> int:
    """Index of the first entry with t_i ≥ t1 + eps."""
    return _first_not_before(t, count, gid, t1 + STDP_EPS)


@njit(cache=True, inline="always")
def _first_not_before(t: np.ndarray, count: np.ndarray, gid: int, bound: float) -> int:
    """Index of the first entry with t_i ≥ bound (binary search; entries are sorted)."""
    lo = 0
    hi = count[gid]
    while lo < hi:
        mid = (lo + hi) // 2
        if t[gid, mid] < bound:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, inline="always")
def _first_not_before_from_end(t: np.ndarray, count: np.ndarray, gid: int, bound: float) -> int:
    """:func:`_first_not_before` by a scan from the latest entry back, for a ``bound``
    among the latest entries (a query near the present reads only the end of the row)."""
    i = count[gid]
    while i > 0 and t[gid, i - 1] >= bound:
        i -= 1
    return i


@njit(cache=True, inline="always")
def window_start_in(hist: History, gid: int, t1: float) -> int:
    """:func:`window_start` in the history ``hist``; ``count`` when node ``gid`` last spiked
    before t1 + eps (read from ``hist.last_spike``, without touching the row)."""
    if hist.last_spike[gid] < t1 + STDP_EPS:
        return hist.count[gid]
    return _first_not_before_from_end(hist.t, hist.count, gid, t1 + STDP_EPS)


@njit(cache=True, inline="always")
def k_minus_in(hist: History, gid: int, t_query: float, memo: np.ndarray) -> float:
    """K− of node ``gid`` just before ``t_query``: the latest entry with t_i < t_query − eps,
    decayed to t_query (0 if none), its exponential from ``memo``
    (:func:`~spikesim.kernel.numerics.memo_exp`). When node ``gid`` last spiked before
    t_query − eps, that spike is the row's last entry and ``hist.last_spike``,
    ``hist.k_minus`` hold its time and K−: the same value, without touching the row."""
    if hist.count[gid] > 0 and hist.last_spike[gid] < t_query - STDP_EPS:
        return hist.k_minus[gid] * memo_exp(memo, (hist.last_spike[gid] - t_query)
                                            / hist.tau_minus[gid])
    i = _first_not_before_from_end(hist.t, hist.count, gid, t_query - STDP_EPS) - 1
    if i < 0:
        return 0.0
    return hist.k[gid, i] * memo_exp(memo, (hist.t[gid, i] - t_query) / hist.tau_minus[gid])


@nrt_free
def prune(t: np.ndarray, k: np.ndarray, m: np.ndarray, count: np.ndarray, gid: int,
          t_needed: float) -> None:
    """Drop entries no synapse can read any more: all before ``t_needed`` except the latest
    one (which K−(t) may still need)."""
    c = count[gid]
    first_kept = 0
    while first_kept < c and t[gid, first_kept] < t_needed - STDP_EPS:
        first_kept += 1
    first_kept = max(first_kept - 1, 0)
    if first_kept == 0:
        return
    for i in range(first_kept, c):
        t[gid, i - first_kept] = t[gid, i]
        k[gid, i - first_kept] = k[gid, i]
        m[gid, i - first_kept] = m[gid, i]
    count[gid] = c - first_kept
