"""The decorator of the engine's hot kernels.

Numba counts references to every array held in a variable: each array argument or tuple
field a compiled function touches costs an atomic increment and decrement per call (about
14 000 of them per 50 ms control step of the W1 closed loop before this decorator existed).
Kernels that only index arrays they are given (no allocation, no typed lists) are compiled
without reference counting; they may call each other freely. Code that allocates or grows
event buffers stays in ordinary ``@njit`` functions.
"""

from __future__ import annotations

import os
import sys

import numba
from numba import njit

#: ``@nrt_free`` compiles a kernel without reference counting (cached on disk)
nrt_free = njit(cache=True, _nrt=False)
#: ``@nrt_free_inline``: the same, inlined into its callers (no argument copying per call);
#: for kernels called once per slice with many arrays
nrt_free_inline = njit(cache=True, _nrt=False, inline="always")


def choose_threading_layer() -> None:
    """Before a run on several threads: Numba's default threading layer (OpenMP here: the
    least overhead per parallel loop), except when NEST is loaded in this process: NEST
    brings its own OpenMP runtime, which a second one beside it crashes (seen in
    ``nest.ResetKernel``), so then Numba's own thread pool ("workqueue", slower to start each
    parallel loop). The layer is fixed by the first parallel run of the process;
    ``NUMBA_THREADING_LAYER``, if set, decides instead."""
    if "NUMBA_THREADING_LAYER" not in os.environ and "nest" in sys.modules:
        numba.config.THREADING_LAYER = "workqueue"
