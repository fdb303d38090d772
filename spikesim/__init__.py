"""spikesim: a NEST-compatible spiking neural network simulator with Numba kernels.

``import spikesim as nest`` runs small PyNEST scripts of the supported models unchanged.
Kernel properties are module attributes (``spikesim.resolution = 0.1``,
``spikesim.biological_time``), as in PyNEST 3.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from spikesim import _compile_notice, _numba_cache, _numba_start

_numba_cache.configure()
_numba_start.defer_blas_probe()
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
from spikesim.api.models import (  # noqa: E402
    CopyModel,
    GetDefaults,
    SetDefaults,
    register_model,
    register_synapse_model,
)
from spikesim.api.models import node_models as _node_models  # noqa: E402
from spikesim.api.models import synapse_models as _synapse_models  # noqa: E402
from spikesim.api.nodes import Create, GetNodes, NodeCollection, PrintNodes  # noqa: E402
from spikesim.api.output import to_json  # noqa: E402
from spikesim.api.random import CreateParameter  # noqa: E402
from spikesim.api.simulation import (  # noqa: E402
    _SETTABLE,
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
from spikesim.api.tripartite import TripartiteConnect  # noqa: E402
from spikesim.api.verbosity import VerbosityLevel, get_verbosity, set_verbosity  # noqa: E402
from spikesim.errors import NESTError, NESTErrors  # noqa: E402
from spikesim.io.snapshot import load, save  # noqa: E402

__version__ = "0.1.0"

class KernelAttribute:
    """A kernel property as a module attribute (PyNEST's ``KernelAttribute``): reading it
    reads the kernel status; setting it sets the kernel status; ``_default`` is its value in
    a fresh kernel."""

    def __init__(self, name: str, readonly: bool, default: Any) -> None:
        self._name = name
        self._readonly = readonly
        self._default = default
        self.__doc__ = f"Kernel property ``{name}``" + (" (read only)." if readonly else ".")

    def __get__(self, instance: Any, cls: Any = None) -> Any:
        if instance is None:
            return self
        return GetKernelStatus(self._name)

    def __set__(self, instance: Any, value: Any) -> None:
        if self._readonly:
            raise AttributeError(f"`{self._name}` is a read only kernel attribute.")
        SetKernelStatus({self._name: value})


class _SpikesimModule(types.ModuleType):
    """Module type that exposes kernel properties as attributes (PyNEST 3 style)."""

    def __getattr__(self, name: str) -> Any:
        if name == "node_models":
            return _node_models()
        if name == "synapse_models":
            return _synapse_models()
        if name == "build_info":
            return _build_info()
        if name == "kernel_status":
            return GetKernelStatus()
        raise AttributeError(f"module 'spikesim' has no attribute '{name}'")

    def __setattr__(self, name: str, value: Any) -> None:
        """Kernel attributes set the kernel; as in PyNEST, other public names of the module
        cannot be replaced (``nest.get = 5``, a misspelt property) except by submodules."""
        if (not name.startswith("_") and not isinstance(value, types.ModuleType)
                and not isinstance(getattr(type(self), name, None), KernelAttribute)):
            raise AttributeError(f"module 'spikesim' has no kernel attribute '{name}' to set.")
        super().__setattr__(name, value)


for _name, _default in GetKernelStatus().items():
    setattr(_SpikesimModule, _name, KernelAttribute(_name, _name not in _SETTABLE, _default))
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
    "GetNodes",
    "GetStatus",
    "NESTError",
    "NESTErrors",
    "NodeCollection",
    "NumProcesses",
    "Prepare",
    "PrintNodes",
    "Rank",
    "ResetKernel",
    "Run",
    "RunManager",
    "SetDefaults",
    "SetKernelStatus",
    "SetStatus",
    "Simulate",
    "SynapseCollection",
    "TripartiteConnect",
    "VerbosityLevel",
    "compilations",
    "get",
    "get_verbosity",
    "load",
    "math",
    "random",
    "raster_plot",
    "register_model",
    "register_synapse_model",
    "save",
    "set",
    "set_verbosity",
    "to_json",
    "voltage_trace",
    "weight_matrix",
]
