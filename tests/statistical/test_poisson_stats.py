"""poisson_generator against NEST 3.10's figures in tests/data/nest-3.10/poisson_stats.json.

False-failure rate, chosen up front: every assertion below is a test at α = 1e-4 (two-sided
where a deviation either way is a bug), so a correct implementation fails a given check with
probability ≤ 1e-4; the seed is fixed, so a run is reproducible. Each case uses NEST's own
setup (one poisson_generator → N parrots, delay 1 ms, same N, T, h and window) so that the
figures are comparable, and statistics are computed from generator stamps as in
poisson_stats.py.

Checks per case:
* stamp window: no stamp outside (origin+start+h, origin+stop+h]; both ends are hit when the
  expected count at the end step is ≥ 10 (miss probability ≤ e^-10);
* total count: inside the central 1 − α interval of Poisson(N·steps·λ), and consistent with
  NEST's total (conditional binomial test of two Poisson counts);
* per-train counts: dispersion statistic Σ(c − c̄)²/c̄ against χ²(N − 1);
* multiplicity histogram: χ² goodness of fit to Poisson(λ) (cells pooled to expectation ≥ 5)
  and a 2 × K χ² homogeneity test against NEST's histogram;
* binned Fano factor (mean over trains, ddof = 1): unbiased with variance ≤ 2/(N(k − 1))
  for k bins (conditional multinomial χ² moments); z-tests against 1 and against NEST;
* ISI CV (mean over trains): z-test against NEST's mean with both reported spreads;
* first-spike time (window case): first stamp − first possible stamp ~ Geometric(1 − e^-λ).
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import spikesim as nest

pytestmark = pytest.mark.statistical

ALPHA = 1e-4
Z = stats.norm.isf(ALPHA / 2)  # two-sided critical value, ≈ 3.89
SEED = 20240611
DELAY = 1.0
REF = json.loads((Path(__file__).parents[1] / "data" / "nest-3.10" / "poisson_stats.json")
                 .read_text())["cases"]
CASES = {c["name"]: c for c in REF}


@cache
def simulate(name: str) -> dict:
    """Run NEST's setup of case ``name`` in spikesim; return generator stamps per train."""
    p = CASES[name]["params"]
    h, n, t_end = p["resolution"], p["n_targets"], p["T"]
    nest.ResetKernel()
    nest.resolution = h
    nest.rng_seed = SEED + sum(map(ord, name))
    params = {"rate": p["rate"], "start": p["start"], "origin": p["origin"]}
    if p["stop"] is not None:
        params["stop"] = p["stop"]
    pg = nest.Create("poisson_generator", params=params)
    par = nest.Create("parrot_neuron", n)
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(pg, par, syn_spec={"delay": DELAY})
    nest.Connect(par, sr)
    nest.Simulate(t_end + DELAY + 2 * h)
    ev = sr.get("events")
    steps = np.asarray(ev["times"], dtype=np.int64) - round(DELAY / h)
    snd = np.asarray(ev["senders"], dtype=np.int64) - par[0].global_id
    keep = steps * h <= t_end + 1e-9
    t_min = round((p["origin"] + p["start"]) / h)
    t_max = round((p["origin"] + p["stop"]) / h) if p["stop"] is not None else round(t_end / h)
    first, last = t_min + 2, min(t_max + 1, round(t_end / h))
    return {"steps": steps[keep], "snd": snd[keep], "n": n, "h": h, "lam": p["rate"] * h * 1e-3,
            "first": first, "last": last, "n_active": last - first + 1,
            "all_steps": steps, "t_end_steps": round(t_end / h)}


def pooled_chisquare(observed: np.ndarray, expected: np.ndarray) -> float:
    """χ² goodness-of-fit p-value with tail cells pooled until each expectation is ≥ 5."""
    obs, exp = list(observed.astype(float)), list(expected.astype(float))
    while len(exp) > 2 and exp[-1] < 5:
        tail_exp, tail_obs = exp.pop(), obs.pop()
        exp[-1] += tail_exp
        obs[-1] += tail_obs
    return float(stats.chisquare(obs, np.asarray(exp) * sum(obs) / sum(exp)).pvalue)


def multiplicity_hist(r: dict) -> np.ndarray:
    key = r["snd"] * (r["t_end_steps"] + 10) + r["steps"]
    _, per_step = np.unique(key, return_counts=True)
    hist = np.bincount(per_step).astype(np.int64)
    hist[0] = r["n"] * r["n_active"] - len(per_step)
    return hist


def binned_fano(r: dict, b: float) -> tuple[float, int]:
    h = r["h"]
    nb = int(np.floor(r["n_active"] * h / b))
    bi = ((r["steps"] - r["first"]) * h // b).astype(np.int64)
    ok = (bi >= 0) & (bi < nb)
    m = np.zeros((r["n"], nb))
    np.add.at(m, (r["snd"][ok], bi[ok]), 1)
    return float(np.mean(m.var(axis=1, ddof=1) / np.maximum(m.mean(axis=1), 1e-300))), nb


def isi_cvs(r: dict) -> np.ndarray:
    order = np.lexsort((r["steps"], r["snd"]))
    s, n = r["steps"][order], r["snd"][order]
    same = n[1:] == n[:-1]
    isi, train = (np.diff(s) * r["h"])[same], n[1:][same]
    cvs = []
    for i in range(r["n"]):
        x = isi[train == i]
        if len(x) > 2:
            cvs.append(np.std(x) / np.mean(x))
    return np.asarray(cvs)


@pytest.mark.parametrize("name", list(CASES))
def test_stamp_window(name: str) -> None:
    r, ref = simulate(name), CASES[name]
    assert [r["first"], r["last"]] == ref["active_stamp_window_steps"]
    st = r["all_steps"]
    assert st.min() >= r["first"]
    assert st[st <= r["t_end_steps"]].max() <= r["last"]
    if ref["params"]["stop"] is not None:
        assert st.max() <= r["last"]  # nothing after the window, even past T
    if r["n"] * r["lam"] >= 10:
        assert st.min() == r["first"] and r["steps"].max() == r["last"]


@pytest.mark.parametrize("name", list(CASES))
def test_total_count(name: str) -> None:
    r, ref = simulate(name), CASES[name]
    total = len(r["steps"])
    mu = r["n"] * r["n_active"] * r["lam"]
    lo, hi = stats.poisson.interval(1 - ALPHA, mu)
    assert lo <= total <= hi
    n_nest = ref["n_spikes_total"]
    assert stats.binomtest(total, total + n_nest, 0.5).pvalue > ALPHA


@pytest.mark.parametrize("name", list(CASES))
def test_train_count_dispersion(name: str) -> None:
    r = simulate(name)
    counts = np.bincount(r["snd"], minlength=r["n"]).astype(float)
    x2 = float(np.sum((counts - counts.mean()) ** 2) / counts.mean())
    df = r["n"] - 1
    assert stats.chi2.ppf(ALPHA / 2, df) <= x2 <= stats.chi2.isf(ALPHA / 2, df)


@pytest.mark.parametrize("name", list(CASES))
def test_multiplicity_histogram(name: str) -> None:
    r, ref = simulate(name), CASES[name]
    hist = multiplicity_hist(r)
    assert hist.sum() == r["n"] * r["n_active"]
    k = np.arange(len(hist) + 10)
    expected = stats.poisson.pmf(k, r["lam"]) * hist.sum()
    observed = np.concatenate([hist, np.zeros(10)])
    assert pooled_chisquare(observed, expected) > ALPHA
    nest_hist = np.asarray(ref["multiplicity_hist_per_train_step"], dtype=float)
    kk = max(len(hist), len(nest_hist))
    table = np.zeros((2, kk))
    table[0, : len(hist)] = hist
    table[1, : len(nest_hist)] = nest_hist
    while table.shape[1] > 2 and stats.contingency.expected_freq(table)[:, -1].min() < 5:
        table[:, -2] += table[:, -1]
        table = table[:, :-1]
    assert stats.chi2_contingency(table).pvalue > ALPHA


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("b", ["1.0", "10.0", "100.0"])
def test_binned_fano(name: str, b: str) -> None:
    r, ref = simulate(name), CASES[name]
    if b not in ref["binned_fano_mean_over_trains"]:
        pytest.skip(f"NEST reports no {b} ms Fano factor for {name}")
    fano, nb = binned_fano(r, float(b))
    sd = np.sqrt(2.0 / (r["n"] * (nb - 1)))
    assert abs(fano - 1.0) < Z * sd
    assert abs(fano - ref["binned_fano_mean_over_trains"][b]) < Z * np.sqrt(2) * sd


@pytest.mark.parametrize("name", list(CASES))
def test_isi_cv(name: str) -> None:
    r, ref = simulate(name), CASES[name]
    cvs = isi_cvs(r)
    se = np.sqrt(cvs.var(ddof=1) / len(cvs) + ref["isi_cv_std_over_trains"] ** 2 / r["n"])
    assert abs(cvs.mean() - ref["isi_cv_mean_over_trains"]) < Z * se


def test_first_spike_in_window() -> None:
    """rate500_window: waiting time from the first possible stamp is geometric."""
    r, ref = simulate("rate500_window"), CASES["rate500_window"]
    first = np.array([r["steps"][r["snd"] == i].min() for i in range(r["n"])
                      if np.any(r["snd"] == i)])
    assert len(first) == r["n"]
    wait = first - r["first"]
    p = 1.0 - np.exp(-r["lam"])
    mean, var = (1 - p) / p, (1 - p) / p**2
    assert abs(wait.mean() - mean) < Z * np.sqrt(var / len(wait))
    nest_wait = ref["first_spike_time_ms_mean"] / r["h"] - r["first"]
    assert abs(wait.mean() - nest_wait) < Z * np.sqrt(2 * var / len(wait))
    assert first.min() * r["h"] >= ref["first_spike_time_ms_min"] - 1e-9


def test_first_spikes_after_rate_change() -> None:
    """Port of test_poisson_generator_rate_change (grid version): h 0.25, rate 100 → 0 → 100.

    No stamps in the rate-0 phase; after the change at t0 = 200 ms the first stamp of each
    train lies at t0 + h + G·h with G ~ Geometric(1 − e^-λ) (χ² goodness of fit at α).
    """
    nest.ResetKernel()
    nest.resolution = 0.25
    nest.rng_seed = SEED
    n = 2500
    pg = nest.Create("poisson_generator", params={"rate": 100.0})
    par = nest.Create("parrot_neuron", n)
    sr = nest.Create("spike_recorder", params={"time_in_steps": True})
    nest.Connect(pg, par, syn_spec={"delay": DELAY})
    nest.Connect(par, sr)
    nest.Simulate(100.0)
    pg.rate = 0.0
    nest.Simulate(100.0)
    pg.rate = 100.0
    nest.Simulate(100.0 + DELAY)
    ev = sr.get("events")
    steps = np.asarray(ev["times"]) - 4
    snd = np.asarray(ev["senders"]) - par[0].global_id
    assert steps[steps <= 400].size > 0
    assert np.count_nonzero((steps > 400) & (steps <= 800)) == 0
    after = steps > 800
    first = np.full(n, -1)
    for s, i in zip(steps[after], snd[after], strict=True):
        if first[i] < 0 or s < first[i]:
            first[i] = s
    first = first[(first > 0) & (first <= 1200)]
    wait = first - 801
    lam = 100.0 * 0.25e-3
    p = 1.0 - np.exp(-lam)
    edges = np.unique(np.round(stats.geom.ppf(np.linspace(0, 1, 21)[1:-1], p))).astype(int)
    bins = np.concatenate([[0], edges, [400]])
    observed = np.histogram(wait, bins=bins)[0]
    cdf = stats.geom.cdf(bins, p)  # P(G < edge) = P(G + 1 <= edge), G + 1 ~ scipy geom
    probs = np.diff(cdf)
    assert wait.min() >= 0
    assert pooled_chisquare(observed, probs) > ALPHA
