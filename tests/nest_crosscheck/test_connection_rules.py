"""Live cross-check of connection rules against NEST 3.10.

Deterministic rules (``all_to_all``, ``one_to_one``) with weight and delay arrays must give the
same connection list as NEST. Random rules draw different graphs (the RNGs differ), so only
their statistics are compared: the fixed degree is exact in both, autapse/multapse options
are honoured by both, and the free degree (or the total count of ``pairwise_bernoulli``) of the
two simulators is compatible (two-sample tests at a false-failure rate of 1e-4 each; the
seeds are fixed, so the outcome is deterministic).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy import stats

nest = pytest.importorskip("nest")

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
ALPHA = 1e-4
N_PRE, N_POST = 60, 50

nest.verbosity = nest.VerbosityLevel.ERROR


def edges(sim: Any, pre_n: int, post_n: int, conn_spec: dict[str, Any], same: bool = False,
          syn_spec: dict[str, Any] | None = None, seed: int = 7) -> dict[str, np.ndarray]:
    """Connect two populations (or one to itself) on ``sim``; the edge list, 0-based ids."""
    sim.ResetKernel()
    sim.set(resolution=0.1, rng_seed=seed)
    pre = sim.Create("iaf_psc_alpha", pre_n)
    post = pre if same else sim.Create("iaf_psc_alpha", post_n)
    sim.Connect(pre, post, conn_spec, syn_spec)
    conns = sim.GetConnections(pre, post)
    out = {k: np.atleast_1d(np.asarray(conns.get(k))) for k in ("source", "target", "weight",
                                                                "delay")}
    out["source"] = out["source"] - pre[0].global_id
    out["target"] = out["target"] - post[0].global_id
    return out


def sorted_rows(e: dict[str, np.ndarray]) -> np.ndarray:
    rows = np.column_stack([e["source"], e["target"], e["weight"], np.rint(e["delay"] / 0.1)])
    return rows[np.lexsort(rows.T[::-1])]


def test_all_to_all_with_arrays_matches_nest() -> None:
    rng = np.random.default_rng(3)
    weights = rng.uniform(-50.0, 50.0, (7, 5))
    delays = np.round(rng.integers(1, 30, (7, 5)) * 0.1, 6)
    spec = {"weight": weights, "delay": delays}
    ref = edges(nest, 5, 7, {"rule": "all_to_all"}, syn_spec=spec)
    ours = edges(spikesim, 5, 7, {"rule": "all_to_all"}, syn_spec=spec)
    np.testing.assert_array_equal(sorted_rows(ref), sorted_rows(ours))


def test_one_to_one_with_arrays_matches_nest() -> None:
    rng = np.random.default_rng(4)
    spec = {"weight": rng.uniform(-5.0, 5.0, 9), "delay": np.round(rng.integers(1, 9, 9) * 0.1, 6)}
    ref = edges(nest, 9, 9, "one_to_one", syn_spec=spec)
    ours = edges(spikesim, 9, 9, "one_to_one", syn_spec=spec)
    np.testing.assert_array_equal(sorted_rows(ref), sorted_rows(ours))


@pytest.mark.parametrize("autapses", [True, False])
def test_all_to_all_autapses_match_nest(autapses: bool) -> None:
    spec = {"rule": "all_to_all", "allow_autapses": autapses}
    ref = edges(nest, 6, 6, spec, same=True)
    ours = edges(spikesim, 6, 6, spec, same=True)
    np.testing.assert_array_equal(sorted_rows(ref), sorted_rows(ours))


def check_options(e: dict[str, np.ndarray], spec: dict[str, Any], same: bool) -> None:
    pairs = e["source"] * 10_000 + e["target"]
    if same and not spec.get("allow_autapses", True):
        assert not np.any(e["source"] == e["target"]), "autapse despite allow_autapses=False"
    if not spec.get("allow_multapses", True):
        assert len(np.unique(pairs)) == len(pairs), "multapse despite allow_multapses=False"


DEGREE_CASES = [
    ({"rule": "fixed_indegree", "indegree": 12}, False),
    ({"rule": "fixed_indegree", "indegree": 12, "allow_multapses": False}, False),
    ({"rule": "fixed_indegree", "indegree": 12, "allow_autapses": False,
      "allow_multapses": False}, True),
    ({"rule": "fixed_outdegree", "outdegree": 9}, False),
    ({"rule": "fixed_outdegree", "outdegree": 9, "allow_autapses": False,
      "allow_multapses": False}, True),
]


@pytest.mark.parametrize(("spec", "same"), DEGREE_CASES)
def test_fixed_degree_statistics_match_nest(spec: dict[str, Any], same: bool) -> None:
    n_post = N_PRE if same else N_POST
    fixed_key = "target" if spec["rule"] == "fixed_indegree" else "source"
    free_key = "source" if fixed_key == "target" else "target"
    k = spec.get("indegree", spec.get("outdegree"))
    n_fixed = n_post if fixed_key == "target" else N_PRE
    n_free = N_PRE if fixed_key == "target" else n_post
    free_degrees = {}
    for sim in (nest, spikesim):
        e = edges(sim, N_PRE, N_POST, spec, same=same)
        check_options(e, spec, same)
        fixed = np.bincount(e[fixed_key], minlength=n_fixed)
        assert np.all(fixed == k), f"{sim.__name__}: {spec['rule']} degrees {set(fixed)}"
        free_degrees[sim.__name__] = np.bincount(e[free_key], minlength=n_free)
    a, b = free_degrees["nest"], free_degrees["spikesim"]
    assert a.sum() == b.sum()
    # the free degrees: same mean by construction; compare their spread and distribution
    assert stats.ks_2samp(a, b).pvalue > ALPHA
    assert stats.levene(a, b).pvalue > ALPHA


@pytest.mark.parametrize("autapses", [True, False])
def test_fixed_total_number_statistics_match_nest(autapses: bool) -> None:
    spec = {"rule": "fixed_total_number", "N": 900, "allow_autapses": autapses}
    indegrees = {}
    for sim in (nest, spikesim):
        e = edges(sim, N_PRE, N_PRE, spec, same=True)
        check_options(e, spec, True)
        assert len(e["source"]) == 900
        indegrees[sim.__name__] = np.bincount(e["target"], minlength=N_PRE)
    assert stats.ks_2samp(indegrees["nest"], indegrees["spikesim"]).pvalue > ALPHA


@pytest.mark.parametrize("autapses", [True, False])
def test_pairwise_bernoulli_statistics_match_nest(autapses: bool) -> None:
    p = 0.15
    spec = {"rule": "pairwise_bernoulli", "p": p, "allow_autapses": autapses}
    pairs = N_PRE * (N_PRE - (0 if autapses else 1))
    for sim in (nest, spikesim):
        e = edges(sim, N_PRE, N_PRE, spec, same=True)
        check_options(e, {**spec, "allow_multapses": False}, True)
        n = len(e["source"])
        lo, hi = stats.binom.interval(1 - ALPHA, pairs, p)
        assert lo <= n <= hi, f"{sim.__name__}: {n} connections, expected in [{lo}, {hi}]"
        indegree = np.bincount(e["target"], minlength=N_PRE)
        # in-degrees are Binomial(n_candidates, p): a chi-square dispersion test
        n_cand = N_PRE - (0 if autapses else 1)
        dispersion = np.sum((indegree - n_cand * p) ** 2) / (n_cand * p * (1 - p))
        assert stats.chi2.sf(dispersion, N_PRE) > ALPHA / 2
        assert stats.chi2.cdf(dispersion, N_PRE) > ALPHA / 2
