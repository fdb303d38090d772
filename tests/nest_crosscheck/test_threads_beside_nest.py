"""spikesim on several threads and NEST in one process: NEST's own OpenMP runtime and Numba's
OpenMP layer beside it crash NEST (seen in ``nest.ResetKernel``), so with NEST loaded the loop
runs on Numba's own thread pool. Run in a fresh interpreter: the threading layer is fixed by
the first parallel run of a process."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("nest")
pytestmark = pytest.mark.nest

SCRIPT = textwrap.dedent("""
    import nest
    import numba
    import spikesim
    spikesim.set(local_num_threads=2)
    n = spikesim.Create("iaf_psc_alpha", 20, params={"I_e": 400.0})
    spikesim.Connect(n, n, syn_spec={"weight": 5.0})
    spikesim.Simulate(20.0)
    print("layer", numba.threading_layer())
    nest.ResetKernel()
    nest.set(local_num_threads=2)
    nest.Create("iaf_psc_alpha", 20)
    nest.Simulate(20.0)
    nest.ResetKernel()
    print("done")
""")


def test_threads_beside_nest_in_one_process() -> None:
    run = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "layer workqueue" in run.stdout
    assert run.stdout.rstrip().endswith("done")
