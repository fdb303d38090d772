"""GSL's adaptive Runge-Kutta-Fehlberg (4, 5) integration, as NEST's conductance-based models
call it (``gsl_odeiv_evolve_apply`` with ``gsl_odeiv_step_rkf45`` and
``gsl_odeiv_control_y_new`` or ``gsl_odeiv_control_yp_new``), written out for Numba.

The arithmetic follows GSL's ``ode-initval/rkf45.c``, ``cstd.c`` and ``evolve.c`` operation
for operation (the step, its error estimate, GSL's standard step-size control with its
scaling ``a_y``, ``a_dydt`` (1, 0 for ``control_y_new``; 0, 1 for ``control_yp_new``), and
the retry of a step whose error is too large), so that a model integrated
here takes the same steps as in NEST and lands on the same doubles up to the last bits of the
C library's ``pow``. The system is autonomous (NEST's right-hand sides do not read t):
``rhs(y, f, a, i)`` writes dy/dt of neuron ``i`` (parameters in the model's arrays ``a``).

``work`` holds the scratch vectors, one row each (:data:`WORK_ROWS` rows of the system's
dimension), one such block per thread. The functions are inlined into the model's update
(Numba cannot cache a function that calls a function passed as an argument from a loop
unless the call is inlined).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from spikesim.kernel.jit import nrt_free_inline

AH0, AH1, AH2, AH3, AH4 = 1.0 / 4.0, 3.0 / 8.0, 12.0 / 13.0, 1.0, 1.0 / 2.0
B3_0, B3_1 = 3.0 / 32.0, 9.0 / 32.0
B4_0, B4_1, B4_2 = 1932.0 / 2197.0, -7200.0 / 2197.0, 7296.0 / 2197.0
B5_0, B5_1, B5_2, B5_3 = 8341.0 / 4104.0, -32832.0 / 4104.0, 29440.0 / 4104.0, -845.0 / 4104.0
B6_0, B6_1, B6_2, B6_3, B6_4 = (-6080.0 / 20520.0, 41040.0 / 20520.0, -28352.0 / 20520.0,
                                9295.0 / 20520.0, -5643.0 / 20520.0)
C1, C3, C4, C5, C6 = (902880.0 / 7618050.0, 3953664.0 / 7618050.0, 3855735.0 / 7618050.0,
                      -1371249.0 / 7618050.0, 277020.0 / 7618050.0)
EC1, EC3, EC4, EC5, EC6 = 1.0 / 360.0, -128.0 / 4275.0, -2197.0 / 75240.0, 1.0 / 50.0, 2.0 / 55.0
#: rkf45's order, the exponent of the step-size control
ORDER = 5
DBL_MIN = 2.2250738585072014e-308
K1, K2, K3, K4, K5, K6, YTMP, Y0, YERR, DYDT_IN, DYDT_OUT = range(11)
WORK_ROWS = 11


def new_work(parts: int, dim: int) -> np.ndarray:
    """Scratch space for one integration at a time in each of ``parts`` threads (the loop's
    ranges of neurons): ``work[part]`` is (:data:`WORK_ROWS`, dim)."""
    return np.zeros((parts, WORK_ROWS, dim))


@nrt_free_inline
def rkf45_step(rhs: Any, a: Any, i: int, h: float, y: np.ndarray, w: np.ndarray) -> None:
    """One RKF45 step of size ``h`` from ``y`` (overwritten), k1 from ``w[DYDT_IN]``; the
    error estimate goes to ``w[YERR]``, the derivative at the end to ``w[DYDT_OUT]``."""
    k1, k2, k3, k4, k5, k6, ytmp = w[K1], w[K2], w[K3], w[K4], w[K5], w[K6], w[YTMP]
    dim = y.shape[0]
    for j in range(dim):
        k1[j] = w[DYDT_IN, j]
    for j in range(dim):
        ytmp[j] = y[j] + AH0 * h * k1[j]
    rhs(ytmp, k2, a, i)
    for j in range(dim):
        ytmp[j] = y[j] + h * (B3_0 * k1[j] + B3_1 * k2[j])
    rhs(ytmp, k3, a, i)
    for j in range(dim):
        ytmp[j] = y[j] + h * (B4_0 * k1[j] + B4_1 * k2[j] + B4_2 * k3[j])
    rhs(ytmp, k4, a, i)
    for j in range(dim):
        ytmp[j] = y[j] + h * (B5_0 * k1[j] + B5_1 * k2[j] + B5_2 * k3[j] + B5_3 * k4[j])
    rhs(ytmp, k5, a, i)
    for j in range(dim):
        ytmp[j] = y[j] + h * (B6_0 * k1[j] + B6_1 * k2[j] + B6_2 * k3[j] + B6_3 * k4[j]
                              + B6_4 * k5[j])
    rhs(ytmp, k6, a, i)
    for j in range(dim):
        d = C1 * k1[j] + C3 * k3[j] + C4 * k4[j] + C5 * k5[j] + C6 * k6[j]
        y[j] += h * d
    rhs(y, w[DYDT_OUT], a, i)
    for j in range(dim):
        w[YERR, j] = h * (EC1 * k1[j] + EC3 * k3[j] + EC4 * k4[j] + EC5 * k5[j] + EC6 * k6[j])


@nrt_free_inline
def adjusted_step(y: np.ndarray, yerr: np.ndarray, yp: np.ndarray, h_old: float,
                  eps_abs: float, eps_rel: float, a_y: float, a_dydt: float
                  ) -> tuple[int, float]:
    """GSL's ``std_control_hadjust``: (-1, smaller step) if the error is too large, (1,
    larger step) if it is small, (0, h_old) otherwise."""
    rmax = DBL_MIN
    for j in range(y.shape[0]):
        d0 = eps_rel * (a_y * abs(y[j]) + a_dydt * abs(h_old * yp[j])) + eps_abs
        r = abs(yerr[j]) / abs(d0)
        rmax = r if r > rmax else rmax
    if rmax > 1.1:
        r = 0.9 / rmax ** (1.0 / ORDER)
        if r < 0.2:
            r = 0.2
        return -1, r * h_old
    if rmax < 0.5:
        r = 0.9 / rmax ** (1.0 / (ORDER + 1.0))
        if r > 5.0:
            r = 5.0
        if r < 1.0:
            r = 1.0
        return 1, r * h_old
    return 0, h_old


@nrt_free_inline
def evolve_apply(rhs: Any, a: Any, i: int, t: float, t1: float, h: float, y: np.ndarray,
                 w: np.ndarray, eps_abs: float, eps_rel: float, a_y: float,
                 a_dydt: float) -> tuple[float, float]:
    """GSL's ``gsl_odeiv_evolve_apply``: one accepted step from ``t`` towards ``t1`` with
    step-size suggestion ``h``; returns (new t, suggested next h); ``y`` is advanced."""
    t0 = t
    h0 = h
    dt = t1 - t0
    dim = y.shape[0]
    for j in range(dim):
        w[Y0, j] = y[j]
    rhs(y, w[DYDT_IN], a, i)
    while True:
        final_step = (dt >= 0.0 and h0 > dt) or (dt < 0.0 and h0 < dt)
        if final_step:
            h0 = dt
        rkf45_step(rhs, a, i, h0, y, w)
        t_new = t1 if final_step else t0 + h0
        h_old = h0
        status, h0 = adjusted_step(y, w[YERR], w[DYDT_OUT], h_old, eps_abs, eps_rel, a_y,
                                   a_dydt)
        if status == -1:
            if abs(h0) < abs(h_old) and t_new + h0 != t_new:
                for j in range(dim):
                    y[j] = w[Y0, j]
                continue
            h0 = h_old
        return t_new, h0
