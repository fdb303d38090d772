"""Reimplements NEST 3.10 ``stdp_pl_synapse_hom``: power-law STDP (Morrison et al. 2007)
with parameters common to all connections of the model.

At each presynaptic spike (delivered at the start of the slice after its emission, once per
unit of multiplicity) the synapse facilitates for every post-synaptic spike t_p in
(t_last − d, t − d], then depresses with the post trace K−(t − d):

    facilitation:  w ← w + λ · w^μ · K+·exp((t_last − (t_p + d))/τ+)
    depression:    w ← max(0, w − λ·α·w·K−(t − d))

transmits the weight and adds 1 to K+. ``tau_plus``, ``lambda``, ``alpha`` and ``mu`` are
common properties (set with SetDefaults or CopyModel); ``tau_minus`` belongs to the target.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any

import numpy as np

from spikesim.kernel import archiving
from spikesim.kernel.jit import nrt_free_inline
from spikesim.kernel.numerics import memo_exp
from spikesim.params import Param, param

NAME = "stdp_pl_synapse_hom"
KIND = "stdp_pl_hom"
ARCHIVES_POST = True

PARAMS: dict[str, Param] = {
    "weight": param(1.0, "pA", "Synaptic weight"),
    "delay": param(1.0, "ms", "Synaptic (dendritic) delay", gt=0.0),
    "receptor_type": param(0, "", "Receptor port of the target", kind="int", ge=0),
    "Kplus": param(0.0, "", "Pre-synaptic trace", ge=0.0),
}
#: common properties, in the order of the ``common`` rows
COMMON: dict[str, Param] = {
    "tau_plus": param(20.0, "ms", "Time constant of the pre-synaptic trace", gt=0.0),
    "lambda": param(0.1, "", "Step size"),
    "alpha": param(1.0, "", "Asymmetry between depression and facilitation"),
    "mu": param(0.4, "", "Exponent of the weight dependence of facilitation"),
}
TAU_PLUS_INV, LAMBDA, ALPHA, MU = range(4)

COLUMNS = {"Kplus": np.float64, "t_lastspike": np.float64}

StdpPlConns = namedtuple("StdpPlConns", [
    "ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "Kplus", "t_lastspike", "common"])


def common_row(common: dict[str, Any]) -> list[float]:
    """The numbers :func:`send` reads from a model's common properties (NEST keeps 1/τ+)."""
    return [1.0 / common["tau_plus"], common["lambda"], common["alpha"], common["mu"]]


def conn_arrays(table: Any, common: np.ndarray) -> StdpPlConns:
    """The arrays :func:`send` reads; ``common`` has one :func:`common_row` per synapse
    model id."""
    c = table.cols
    return StdpPlConns(table.ptr, c["target"], c["weight"], c["delay"], c["receptor"],
                       c["synapse_id"], c["Kplus"], c["t_lastspike"], common)


def new_columns(name: str, weights: np.ndarray, n: int, extra: dict[str, np.ndarray],
                params_given: bool) -> dict[str, np.ndarray]:
    """State of new connections."""
    extra["t_lastspike"] = np.zeros(n)
    return extra


@nrt_free_inline
def send(c: Any, j: int, t_spike: float, d_ms: float, post: int, hist: Any,
         memo: np.ndarray) -> float:
    """Update connection ``j`` for one pre spike at ``t_spike`` (ms) through dendritic delay
    ``d_ms`` to node ``post``; return the weight sent (NEST's order of operations;
    exponentials from ``memo``)."""
    cp = c.common[c.synapse_id[j]]
    w = c.weight[j]
    t_last = c.t_lastspike[j]
    ht, hcount = hist.t, hist.count
    i = archiving.window_start_in(hist, post, t_last - d_ms)
    while i < hcount[post] and ht[post, i] < t_spike - d_ms + archiving.STDP_EPS:
        minus_dt = t_last - (ht[post, i] + d_ms)
        kplus = c.Kplus[j] * memo_exp(memo, minus_dt * cp[TAU_PLUS_INV])
        for _ in range(hist.m[post, i]):
            w = w + (cp[LAMBDA] * math.pow(w, cp[MU]) * kplus)
        i += 1
    k_minus = archiving.k_minus_in(hist, post, t_spike - d_ms, memo)
    new_w = w - (cp[LAMBDA] * cp[ALPHA] * w * k_minus)
    w = new_w if new_w > 0.0 else 0.0
    c.weight[j] = w
    c.Kplus[j] = c.Kplus[j] * memo_exp(memo, (t_last - t_spike) * cp[TAU_PLUS_INV]) + 1.0
    c.t_lastspike[j] = t_spike
    return w


@nrt_free_inline
def history_needed(c: Any, j: int, d_ms: float) -> float:
    """The earliest post-synaptic spike time connection ``j`` may still read."""
    return c.t_lastspike[j] - d_ms
