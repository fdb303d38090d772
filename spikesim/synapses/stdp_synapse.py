"""Reimplements NEST 3.10 ``stdp_synapse``: pair-based STDP with Gütig et al. (2003) weight
dependence.

At each presynaptic spike (delivered at the start of the slice after its emission, once per
unit of multiplicity) the synapse facilitates for every post-synaptic spike t_p in
(t_last − d, t − d] with the pre trace seen at t_p + d, then depresses with the post trace
K−(t − d) (strictly before), transmits the new weight, and adds 1 to its trace K+:

    facilitation:  w ← Wmax·min(1, w/Wmax + λ·(1 − w/Wmax)^μ+ · K+·exp((t_last − t_p − d)/τ+))
    depression:    w ← Wmax·max(0, w/Wmax − α·λ·(w/Wmax)^μ− · K−(t − d))

The whole delay counts as dendritic delay. ``tau_minus`` belongs to the post-synaptic neuron.
``weight`` and ``Wmax`` must have the same sign (0 counts as positive).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any

import numpy as np
from numba import njit

from spikesim.errors import BadProperty
from spikesim.kernel import archiving
from spikesim.kernel.jit import nrt_free_inline
from spikesim.kernel.numerics import memo_exp
from spikesim.params import Param, param

NAME = "stdp_synapse"
KIND = "stdp"
#: reads the post-synaptic spike history (the targets archive their spikes)
ARCHIVES_POST = True
#: no common (model-wide) properties
COMMON: dict[str, Param] = {}

PARAMS: dict[str, Param] = {
    "weight": param(1.0, "pA", "Synaptic weight"),
    "delay": param(1.0, "ms", "Synaptic (dendritic) delay", gt=0.0),
    "receptor_type": param(0, "", "Receptor port of the target", kind="int", ge=0),
    "tau_plus": param(20.0, "ms", "Time constant of the pre-synaptic trace", gt=0.0),
    "lambda": param(0.01, "", "Step size"),
    "alpha": param(1.0, "", "Asymmetry between depression and facilitation"),
    "mu_plus": param(1.0, "", "Weight dependence exponent of facilitation"),
    "mu_minus": param(1.0, "", "Weight dependence exponent of depression"),
    "Wmax": param(100.0, "pA", "Maximum weight (same sign as weight)"),
    "Kplus": param(0.0, "", "Pre-synaptic trace", ge=0.0),
}

#: per-connection columns of the connection table besides the base columns
COLUMNS = {"Kplus": np.float64, "t_lastspike": np.float64, "tau_plus": np.float64,
           "lambda": np.float64, "alpha": np.float64, "mu_plus": np.float64,
           "mu_minus": np.float64, "Wmax": np.float64}
#: columns the kernels only read: stored once while every connection has the same value
READ_ONLY = ("tau_plus", "lambda", "alpha", "mu_plus", "mu_minus", "Wmax")


@njit(cache=True, inline="always")
def _power(x: float, mu: float) -> float:
    """``x ** mu``; the common exponents 1 (additive STDP) and 0 skip ``pow`` (whose result
    for them is exact: x and 1)."""
    if mu == 1.0:
        return x
    if mu == 0.0:
        return 1.0
    return math.pow(x, mu)


@njit(cache=True, inline="always")
def _facilitate(w: float, wm: float, k_pre: float, lam: float, mu_plus: float) -> float:
    """The weight after one facilitation with pre trace ``k_pre``."""
    norm = w / wm + lam * _power(1.0 - w / wm, mu_plus) * k_pre
    return norm * wm if norm < 1.0 else wm


StdpConns = namedtuple("StdpConns", [
    "ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "Kplus", "t_lastspike", "tau_plus",
    "lam", "alpha", "mu_plus", "mu_minus", "Wmax"])


def conn_arrays(table: Any, common: np.ndarray) -> StdpConns:
    """The arrays :func:`send` reads (``common``: no common properties)."""
    c = table.cols
    return StdpConns(table.ptr, c["target"], c["weight"], c["delay"], c["receptor"],
                     c["synapse_id"], c["Kplus"], c["t_lastspike"], c["tau_plus"], c["lambda"],
                     c["alpha"], c["mu_plus"], c["mu_minus"], c["Wmax"])


def new_columns(name: str, weights: np.ndarray, n: int, extra: dict[str, np.ndarray],
                params_given: bool) -> dict[str, np.ndarray]:
    """State of new connections; weight and Wmax must have the same sign (checked, as in
    NEST, only when the synapse specification set more than weight and delay)."""
    if params_given:
        check_same_sign(name, weights, extra["Wmax"])
    extra["t_lastspike"] = np.zeros(n)
    return extra


def check_updates(name: str, updates: dict[str, np.ndarray], table: Any,
                  rows: np.ndarray) -> None:
    """A set of weight or Wmax keeps their signs equal."""
    if "weight" in updates or "Wmax" in updates:
        weights = updates.get("weight", table.cols["weight"][rows])
        check_same_sign(name, weights, updates.get("Wmax", table.cols["Wmax"][rows]))


def check_defaults(name: str, defaults: dict[str, Any]) -> None:
    """The model's default connection obeys the same rule (NEST checks it like any other)."""
    check_same_sign(name, np.asarray([defaults["weight"]]), np.asarray([defaults["Wmax"]]))


def check_same_sign(model: str, weights: np.ndarray, wmax: np.ndarray) -> None:
    """weight and Wmax must have the same sign (0 counts as positive)."""
    bad = (np.asarray(weights) >= 0) != (np.asarray(wmax) >= 0)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise BadProperty(
            f"{model}: weight ({np.asarray(weights)[i]}) and Wmax ({np.asarray(wmax)[i]}) "
            "must have the same sign."
        )


@nrt_free_inline
def send(c: Any, j: int, t_spike: float, d_ms: float, post: int, hist: Any,
         memo: np.ndarray) -> float:
    """Update connection ``j`` for one pre spike at ``t_spike`` (ms) through dendritic delay
    ``d_ms`` to node ``post``; return the weight sent (exponentials from ``memo``)."""
    w = c.weight[j]
    wm = c.Wmax[j]
    t_last = c.t_lastspike[j]
    window_start = t_last - d_ms + archiving.STDP_EPS  # post spikes t_p: start <= t_p < end
    window_end = t_spike - d_ms + archiving.STDP_EPS
    if hist.before_last[post] < window_start:
        # at most the latest post spike, once, lies in the window: the weight facilitated by
        # it is computed either way and kept if it does (a select, not a branch that the
        # processor would mispredict from one connection to the next)
        t_p = hist.last_spike[post]
        facilitated = _facilitate(w, wm, c.Kplus[j] * memo_exp(
            memo, (t_last - (t_p + d_ms)) / c.tau_plus[j]), c.lam[j], c.mu_plus[j])
        if (hist.count[post] > 0) & (t_p >= window_start) & (t_p < window_end):
            w = facilitated
    else:
        ht, hcount = hist.t, hist.count
        i = archiving.window_start_in(hist, post, t_last - d_ms)
        while i < hcount[post] and ht[post, i] < window_end:
            k_pre = c.Kplus[j] * memo_exp(memo, (t_last - (ht[post, i] + d_ms)) / c.tau_plus[j])
            for _ in range(hist.m[post, i]):
                w = _facilitate(w, wm, k_pre, c.lam[j], c.mu_plus[j])
            i += 1
    k_post = archiving.k_minus_in(hist, post, t_spike - d_ms, memo)
    norm = w / wm - c.alpha[j] * c.lam[j] * _power(w / wm, c.mu_minus[j]) * k_post
    w = norm * wm if norm > 0.0 else 0.0
    c.weight[j] = w
    c.Kplus[j] = c.Kplus[j] * memo_exp(memo, (t_last - t_spike) / c.tau_plus[j]) + 1.0
    c.t_lastspike[j] = t_spike
    return w


@nrt_free_inline
def history_needed(c: Any, j: int, d_ms: float) -> float:
    """The earliest post-synaptic spike time connection ``j`` may still read."""
    return c.t_lastspike[j] - d_ms
