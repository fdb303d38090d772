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

import numpy as np
from numba import njit

from spikesim.kernel import archiving
from spikesim.params import Param, param

KIND = "stdp"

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
def send(j: int, t_spike: float, d_ms: float, post: int, weight: np.ndarray,
         kplus: np.ndarray, t_last: np.ndarray, tau_plus: np.ndarray, lam: np.ndarray,
         alpha: np.ndarray, mu_plus: np.ndarray, mu_minus: np.ndarray, wmax: np.ndarray,
         ht: np.ndarray, hk: np.ndarray, hm: np.ndarray, hcount: np.ndarray,
         tau_minus: np.ndarray) -> float:
    """Update connection ``j`` for one pre spike at ``t_spike`` (ms); return the weight sent."""
    w = weight[j]
    wm = wmax[j]
    i = archiving.window_start(ht, hcount, post, t_last[j] - d_ms)
    while i < hcount[post] and ht[post, i] < t_spike - d_ms + archiving.STDP_EPS:
        k_pre = kplus[j] * math.exp((t_last[j] - (ht[post, i] + d_ms)) / tau_plus[j])
        for _ in range(hm[post, i]):
            norm = w / wm + lam[j] * _power(1.0 - w / wm, mu_plus[j]) * k_pre
            w = norm * wm if norm < 1.0 else wm
        i += 1
    k_post = archiving.k_minus_before(ht, hk, hcount, tau_minus, post, t_spike - d_ms)
    norm = w / wm - alpha[j] * lam[j] * _power(w / wm, mu_minus[j]) * k_post
    w = norm * wm if norm > 0.0 else 0.0
    weight[j] = w
    kplus[j] = kplus[j] * math.exp((t_last[j] - t_spike) / tau_plus[j]) + 1.0
    t_last[j] = t_spike
    return w
