"""The Poisson CDF table gives exactly the counts of the sequential inversion search."""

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
def _tabled(u: float, cdf: np.ndarray, lam: float, exp_neg_lam: float) -> int:
    return rng.inversion_in_table(u, cdf, 0, lam, exp_neg_lam)


def _table(lam: float, length: int = rng.INVERSION_TABLE_LEN) -> np.ndarray:
    cdf = np.empty((1, length))
    rng.inversion_table(lam, math.exp(-lam), cdf[0])
    return cdf


@pytest.mark.parametrize("lam", [0.5000001, 0.73, 1.7775, 3.0, 6.5, 9.999])
def test_table_search_equals_sequential_search(lam: float) -> None:
    cdf = _table(lam)
    e = math.exp(-lam)
    u = np.random.default_rng(3).random(20_000)
    # the edges: 0, the largest double below 1, and every table entry and its neighbours
    edges = np.concatenate([[0.0, np.nextafter(1.0, 0.0)], cdf[0][np.isfinite(cdf[0])]])
    u = np.concatenate([u, edges, np.nextafter(edges, 0.0), np.nextafter(edges, 1.0)])
    u = u[(u >= 0.0) & (u < 1.0)]
    got = np.array([_tabled(x, cdf, lam, e) for x in u])
    want = np.array([_sequential(x, lam, e) for x in u])
    np.testing.assert_array_equal(got, want)


def test_search_past_the_table_end_falls_back_to_the_sequential_search() -> None:
    lam = 6.0
    e = math.exp(-lam)
    cdf = _table(lam, length=4)  # P(X <= 3) ~ 0.15: most draws run past the table
    u = np.random.default_rng(4).random(5_000)
    got = np.array([_tabled(x, cdf, lam, e) for x in u])
    want = np.array([_sequential(x, lam, e) for x in u])
    assert np.mean(want >= 4) > 0.5
    np.testing.assert_array_equal(got, want)


def test_vanishing_terms_end_the_table_where_the_sequential_search_stops() -> None:
    lam = 1e-300  # the second term underflows to 0: the sequential search stops at k = 2
    e = math.exp(-lam)
    cdf = _table(lam)
    assert np.isinf(cdf[0][2:]).all()
    for u in (0.0, 0.5, np.nextafter(1.0, 0.0)):
        assert _tabled(u, cdf, lam, e) == _sequential(u, lam, e)
