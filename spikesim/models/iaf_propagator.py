"""NEST's exact-integration propagators from a synaptic current to V_m (its
``libnestutil/iaf_propagator``), shared by ``iaf_psc_alpha`` and ``iaf_psc_exp``.

The arithmetic is NEST's operation for operation (reciprocals computed once, then
multiplied), so the propagators are the same doubles: for τ_m = τ_syn, or close to it, the
regular formulas are singular and NEST's limits are used.
"""

from __future__ import annotations

import math

from spikesim.kernel.numerics import nest_expm1

#: below h = NUMERICAL_STABILITY_FACTOR·τ_m²/abs(τ_m − τ_syn) P31 uses the singular limit
NUMERICAL_STABILITY_FACTOR = 1e-7


def _div(a: float, b: float) -> float:
    """a / b with IEEE semantics for b = 0 (C++: ±inf, or nan for 0/0)."""
    if b != 0.0:
        return a / b
    if a == 0.0 or math.isnan(a):
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


class IafPropagator:
    """Propagators for one synaptic time constant τ_syn (ms), τ_m (ms) and C_m (pF)."""

    def __init__(self, tau_syn: float, tau_m: float, c_m: float) -> None:
        self.h_min_regular = _div(NUMERICAL_STABILITY_FACTOR * tau_m * tau_m,
                                  abs(tau_m - tau_syn))
        self.beta = _div(tau_syn * tau_m, tau_m - tau_syn)  # inf if τ_m == τ_syn
        self.gamma = self.beta / c_m
        self.inv_tau_syn = 1 / tau_syn
        self.inv_tau_m = 1 / tau_m
        self.inv_c_m = 1 / c_m
        self.inv_beta = (tau_m - tau_syn) / (tau_syn * tau_m)

    def _p32(self, h: float) -> tuple[float, float, float, float]:
        """(P32, exp(−h/τ_syn), expm1(h/β), exp(−h/τ_m) or nan if not needed)."""
        exp_h_tau_syn = math.exp(-h * self.inv_tau_syn)
        expm1_h_tau = nest_expm1(h * self.inv_beta)
        p32 = self.gamma * exp_h_tau_syn * expm1_h_tau
        if math.isfinite(p32) and p32 >= 2.2250738585072014e-308:  # normal and > 0
            return p32, exp_h_tau_syn, expm1_h_tau, math.nan
        exp_h_tau = math.exp(-h * self.inv_tau_m)
        return h * self.inv_c_m * exp_h_tau, exp_h_tau_syn, expm1_h_tau, exp_h_tau

    def exp(self, h: float) -> float:
        """P_VI of an exponential current (``IAFPropagatorExp::evaluate``)."""
        return self._p32(h)[0]

    def alpha(self, h: float) -> tuple[float, float]:
        """(P31, P32) of an alpha current (``IAFPropagatorAlpha::evaluate``)."""
        p32, exp_h_tau_syn, expm1_h_tau, exp_h_tau = self._p32(h)
        if h > self.h_min_regular:
            return self.gamma * exp_h_tau_syn * (self.beta * expm1_h_tau - h), p32
        if math.isnan(exp_h_tau):
            exp_h_tau = math.exp(-h * self.inv_tau_m)
        return 0.5 * h * h * self.inv_c_m * exp_h_tau, p32
