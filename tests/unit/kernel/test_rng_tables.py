"""The Poisson CDF table (searched from its guide) gives exactly the counts of the sequential
inversion search."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from spikesim.kernel import rng


@njit
def _sequential(u: float, lam: float, exp_neg_lam: float) -> int:
    return rng._inversion(u, lam, exp_neg_lam)


@njit
def _search(u: float, cdf: np.ndarray, guide: np.ndarray, lam: float, exp_neg_lam: float) -> int:
    return rng.inversion_in_table(u, cdf, guide, 0, lam, exp_neg_lam)


def _table(lam: float, length: int = rng.INVERSION_TABLE_LEN) -> tuple[np.ndarray, np.ndarray]:
    cdf = np.empty((1, length))
    guide = np.zeros((1, rng.INVERSION_GUIDE_LEN), np.int16)
    rng.inversion_table(lam, math.exp(-lam), cdf[0], guide[0])
    return cdf, guide


def _tabled(u: float, tables: tuple[np.ndarray, np.ndarray], lam: float, e: float) -> int:
    return _search(u, tables[0], tables[1], lam, e)


@pytest.mark.parametrize("lam", [0.5000001, 0.73, 1.7775, 3.0, 6.5, 9.999])
def test_table_search_equals_sequential_search(lam: float) -> None:
    tables = _table(lam)
    cdf = tables[0]
    e = math.exp(-lam)
    u = np.random.default_rng(3).random(20_000)
    # the edges: 0, the largest double below 1, every table entry, every guide boundary
    # i / len and their neighbours
    guide_edges = np.arange(rng.INVERSION_GUIDE_LEN) / rng.INVERSION_GUIDE_LEN
    edges = np.concatenate([[0.0, np.nextafter(1.0, 0.0)], cdf[0][np.isfinite(cdf[0])],
                            guide_edges])
    u = np.concatenate([u, edges, np.nextafter(edges, 0.0), np.nextafter(edges, 1.0)])
    u = u[(u >= 0.0) & (u < 1.0)]
    got = np.array([_tabled(x, tables, lam, e) for x in u])
    want = np.array([_sequential(x, lam, e) for x in u])
    np.testing.assert_array_equal(got, want)
    assert tables[1][0, 0] == 0 and np.all(np.diff(tables[1][0]) >= 0)


def test_search_past_the_table_end_falls_back_to_the_sequential_search() -> None:
    lam = 6.0
    e = math.exp(-lam)
    tables = _table(lam, length=4)  # P(X <= 3) ~ 0.15: most draws run past the table
    u = np.random.default_rng(4).random(5_000)
    got = np.array([_tabled(x, tables, lam, e) for x in u])
    want = np.array([_sequential(x, lam, e) for x in u])
    assert np.mean(want >= 4) > 0.5
    np.testing.assert_array_equal(got, want)


def test_vanishing_terms_end_the_table_where_the_sequential_search_stops() -> None:
    lam = 1e-300  # the second term underflows to 0: the sequential search stops at k = 2
    e = math.exp(-lam)
    tables = _table(lam)
    assert np.isinf(tables[0][0][2:]).all()
    for u in (0.0, 0.5, np.nextafter(1.0, 0.0)):
        assert _tabled(u, tables, lam, e) == _sequential(u, lam, e)
