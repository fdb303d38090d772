"""Numba's CPU target starts without importing scipy.linalg (a fifth of a warm start)."""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import sys
import numpy as np
import spikesim
import numba
import numba.np.arraymath as arraymath

@numba.njit
def add(x):
    return x + 1

add(1)  # sets up the CPU target: imports numba.np.arraymath and its registries
print("scipy.linalg" in sys.modules, arraymath._HAVE_BLAS)

@numba.njit
def dot(a, b):
    return np.dot(a, b), np.correlate(a, b)

print(dot(np.arange(3.0), np.ones(3)), "scipy.linalg" in sys.modules)
"""


def test_target_starts_without_scipy_linalg_and_blas_still_works() -> None:
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out[0] == "False True"  # not imported at start-up; the probe's answer kept
    assert out[1] == "(3.0, array([3.])) True"  # Numba's BLAS still loads it when used
