"""Start Numba's CPU target without importing ``scipy.linalg``.

When Numba sets up its CPU target (at the first compilation or cache load of a process), it
imports ``numba.np.arraymath``, whose module body probes for BLAS by importing
``scipy.linalg.cython_blas``: that imports all of ``scipy.linalg`` (0.15-0.25 s here, a fifth
of a warm start), although spikesim never uses it. :func:`defer_blas_probe` imports
``numba.np.arraymath`` with that import blocked and then sets the probe's answer to what it
would have been (BLAS is there when SciPy is installed). Numba's linear algebra still imports
``scipy.linalg.cython_blas`` itself when a kernel that uses it is compiled, so nothing
changes for user kernels but the moment SciPy is loaded.
"""

from __future__ import annotations

import importlib.util
import sys

_BLAS_MODULE = "scipy.linalg.cython_blas"


def defer_blas_probe() -> None:
    """Import ``numba.np.arraymath`` without its import of ``scipy.linalg`` (idempotent)."""
    if "numba.np.arraymath" in sys.modules or _BLAS_MODULE in sys.modules:
        return  # imported already: nothing left to save
    sys.modules[_BLAS_MODULE] = None  # type: ignore[assignment]  # import raises ImportError
    try:
        import numba.np.arraymath as arraymath
    finally:
        del sys.modules[_BLAS_MODULE]
    arraymath._HAVE_BLAS = importlib.util.find_spec("scipy") is not None
