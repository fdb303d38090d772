"""Reimplements NEST 3.10 ``tsodyks2_synapse``: short-term depression and facilitation
(Tsodyks & Markram 1997; Fuhrmann et al. 2002; Maass & Markram 2002).

At each presynaptic spike (delivered at the start of the slice after its emission, once per
unit of multiplicity) after the first, with h the time since the last one:

    x ← 1 + (x − x·u − 1)·exp(−h/τ_rec)          (resources)
    u ← U + u·(1 − U)·exp(−h/τ_fac)              (utilisation; 0 decay term if τ_fac = 0)

and the target receives x·u·weight. The first spike sends x·u·weight of the initial x, u.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel.jit import nrt_free_inline
from spikesim.kernel.numerics import memo_exp
from spikesim.params import Param, param

NAME = "tsodyks2_synapse"
KIND = "tsodyks2"
ARCHIVES_POST = False
COMMON: dict[str, Param] = {}

PARAMS: dict[str, Param] = {
    "weight": param(1.0, "pA", "Synaptic weight (scaled by x·u at each spike)"),
    "delay": param(1.0, "ms", "Synaptic delay", gt=0.0),
    "receptor_type": param(0, "", "Receptor port of the target", kind="int", ge=0),
    "U": param(0.5, "", "Increment of u at each spike, in [0, 1]", ge=0.0),
    "u": param(0.5, "", "Utilisation of the resources (state), in [0, 1]", ge=0.0),
    "x": param(1.0, "", "Fraction of available resources (state)"),
    "tau_rec": param(800.0, "ms", "Recovery time constant of the resources", gt=0.0),
    "tau_fac": param(0.0, "ms", "Facilitation time constant (0: none)", ge=0.0),
}

COLUMNS = {"U": np.float64, "u": np.float64, "x": np.float64, "tau_rec": np.float64,
           "tau_fac": np.float64, "t_lastspike": np.float64}
#: columns the kernels only read: stored once while every connection has the same value
READ_ONLY = ("U", "tau_rec", "tau_fac")

Tsodyks2Conns = namedtuple("Tsodyks2Conns", [
    "ptr", "tgt", "weight", "delay", "receptor", "synapse_id", "U", "u", "x", "tau_rec", "tau_fac",
    "t_lastspike"])


def conn_arrays(table: Any, common: np.ndarray) -> Tsodyks2Conns:
    """The arrays :func:`send` reads."""
    c = table.cols
    return Tsodyks2Conns(table.ptr, c["target"], c["weight"], c["delay"], c["receptor"],
                         c["synapse_id"], c["U"], c["u"], c["x"], c["tau_rec"], c["tau_fac"],
                         c["t_lastspike"])


def _check_unit_interval(name: str, values: dict[str, Any]) -> None:
    for key in ("U", "u"):
        if key in values and np.any(np.asarray(values[key]) > 1.0):
            bad = np.asarray(values[key])[np.asarray(values[key]) > 1.0].ravel()[0]
            raise BadProperty(f"{name}: '{key}' must be in [0,1], got {bad}.")


def new_columns(name: str, weights: np.ndarray, n: int, extra: dict[str, np.ndarray],
                params_given: bool) -> dict[str, np.ndarray]:
    """State of new connections: no spike yet (NEST's t_lastspike = -1)."""
    _check_unit_interval(name, extra)
    extra["t_lastspike"] = np.full(n, -1.0)
    return extra


def check_updates(name: str, updates: dict[str, np.ndarray], table: Any,
                  rows: np.ndarray) -> None:
    """U and u stay in [0, 1]."""
    _check_unit_interval(name, updates)


def check_defaults(name: str, defaults: dict[str, Any]) -> None:
    """U and u of the default connection stay in [0, 1]."""
    _check_unit_interval(name, defaults)


@nrt_free_inline
def send(c: Any, j: int, t_spike: float, d_ms: float, post: int, hist: Any,
         memo: np.ndarray) -> float:
    """Update connection ``j`` for one pre spike at ``t_spike`` (ms); return the weight
    sent (NEST's ``tsodyks2_synapse::send``, operation for operation; exponentials from
    ``memo``)."""
    t_last = c.t_lastspike[j]
    if t_last >= 0.0:
        h = t_spike - t_last
        x_decay = memo_exp(memo, -h / c.tau_rec[j])
        u_decay = 0.0 if c.tau_fac[j] == 0.0 else memo_exp(memo, -h / c.tau_fac[j])
        x, u = c.x[j], c.u[j]
        c.x[j] = 1.0 + (x - x * u - 1.0) * x_decay
        c.u[j] = c.U[j] + u * (1.0 - c.U[j]) * u_decay
    c.t_lastspike[j] = t_spike
    return c.x[j] * c.u[j] * c.weight[j]
