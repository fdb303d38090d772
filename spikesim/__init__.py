"""spikesim: a NEST-compatible spiking neural network simulator with Numba kernels.

``import spikesim as nest`` runs small PyNEST scripts of the supported models unchanged.
Kernel properties are module attributes (``spikesim.resolution = 0.1``,
``spikesim.biological_time``), as in PyNEST 3.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from spikesim import _compile_notice, _numba_cache

_numba_cache.configure()
_compile_notice.install()
_compile_notice.announce_if_cold(__import__("numba").config.CACHE_DIR)
compilations = _compile_notice.compilations

from spikesim import math, random, raster_plot, voltage_trace  # noqa: E402
from spikesim.api.connections import (  # noqa: E402
    CONNECTION_RULES,
    CollocatedSynapses,
    Connect,
    Disconnect,
    GetConnections,
    SynapseCollection,
    weight_matrix,
)
from spikesim.api.models import CopyModel, GetDefaults, SetDefaults  # noqa: E402
from spikesim.api.models import node_models as _node_models  # noqa: E402
from spikesim.api.models import synapse_models as _synapse_models  # noqa: E402
from spikesim.api.nodes import Create, NodeCollection  # noqa: E402
from spikesim.api.random import CreateParameter  # noqa: E402
from spikesim.api.simulation import (  # noqa: E402
    Cleanup,
    GetKernelStatus,
    NumProcesses,
    Prepare,
    Rank,
    ResetKernel,
    Run,
    RunManager,
    SetKernelStatus,
    Simulate,
    get,
    set,
)
from spikesim.api.simulation import build_info as _build_info  # noqa: E402
from spikesim.api.status import GetStatus, SetStatus  # noqa: E402
from spikesim.api.verbosity import VerbosityLevel, get_verbosity, set_verbosity  # noqa: E402
from spikesim.errors import NESTError, NESTErrors  # noqa: E402
from spikesim.io.snapshot import load, save  # noqa: E402

__version__ = "0.1.0"

_KERNEL_ATTRIBUTES = (
    "resolution", "rng_seed", "biological_time", "min_delay", "max_delay", "print_time",
    "local_num_threads", "total_num_virtual_procs", "overwrite_files", "data_path",
    "data_prefix", "network_size", "num_connections", "tics_per_ms", "tics_per_step",
    "ms_per_tic", "connection_rules", "T_max", "T_min", "prepared", "rng_type", "rng_types",
)


class _SpikesimModule(types.ModuleType):
    """Module type that exposes kernel properties as attributes (PyNEST 3 style)."""

    def __getattr__(self, name: str) -> Any:
        if name in _KERNEL_ATTRIBUTES:
            return GetKernelStatus(name)
        if name == "node_models":
            return _node_models()
        if name == "synapse_models":
            return _synapse_models()
        if name == "verbosity":
            return get_verbosity()
        if name == "build_info":
            return _build_info()
        if name == "kernel_status":
            return GetKernelStatus()
        raise AttributeError(f"module 'spikesim' has no attribute '{name}'")

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _KERNEL_ATTRIBUTES:
            SetKernelStatus({name: value})
        elif name == "verbosity":
            set_verbosity(value)
        else:
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _SpikesimModule

__all__ = [
    "CONNECTION_RULES",
    "Cleanup",
    "CollocatedSynapses",
    "Connect",
    "CopyModel",
    "Create",
    "CreateParameter",
    "Disconnect",
    "GetConnections",
    "GetDefaults",
    "GetKernelStatus",
    "GetStatus",
    "NESTError",
    "NESTErrors",
    "NodeCollection",
    "NumProcesses",
    "Prepare",
    "Rank",
    "ResetKernel",
    "Run",
    "RunManager",
    "SetDefaults",
    "SetKernelStatus",
    "SetStatus",
    "Simulate",
    "SynapseCollection",
    "VerbosityLevel",
    "compilations",
    "get",
    "get_verbosity",
    "load",
    "math",
    "random",
    "raster_plot",
    "save",
    "set",
    "set_verbosity",
    "voltage_trace",
    "weight_matrix",
]
