"""The node models a kernel knows: spikesim's devices, its neuron models and user models.

A neuron model is one class (a :class:`~spikesim.models.base.NeuronKind` subclass) with its
Numba kernels in the same module, and so is a spike generator
(:class:`~spikesim.models.base.SpikeGeneratorKind`), a train generator
(:class:`~spikesim.models.base.TrainGeneratorKind`) and a current generator
(:class:`~spikesim.models.base.CurrentGeneratorKind`). :func:`register_model` gives it the
next kind code of its range; the compiled loop is assembled from the models a network
contains (:mod:`spikesim.kernel.assemble`), so nothing in ``spikesim/kernel`` names one.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

from spikesim.errors import BadProperty
from spikesim.kernel import kinds
from spikesim.models.base import (
    CurrentGeneratorKind,
    NeuronKind,
    NodeKind,
    SpikeGeneratorKind,
    TrainGeneratorKind,
)

#: the built-in spike generators, train generators, current generators and neuron models,
#: registered in this order (it fixes their kind codes)
BUILTIN_SPIKE_GENERATOR_MODULES = ("spikesim.models.spike_generator",)
BUILTIN_TRAIN_GENERATOR_MODULES = ("spikesim.models.poisson_generator",)
BUILTIN_CURRENT_GENERATOR_MODULES = ("spikesim.models.dc_generator",
                                     "spikesim.models.step_current_generator")
BUILTIN_NEURON_MODULES = (
    "spikesim.models.iaf_psc_alpha",
    "spikesim.models.parrot_neuron",
    "spikesim.models.iaf_psc_exp",
    "spikesim.models.iaf_psc_delta",
    "spikesim.models.iaf_cond_alpha",
    "spikesim.models.aeif_cond_alpha",
)

#: the built-in synapse models that are plug-ins, registered in this order
BUILTIN_SYNAPSE_MODULES = (
    "spikesim.synapses.stdp_synapse",
    "spikesim.synapses.stdp_pl_synapse_hom",
    "spikesim.synapses.tsodyks2_synapse",
)

#: kind code -> implementation class, devices and neuron models (the kernel reads it)
KIND_CLASSES: dict[int, type[NodeKind]] = {}
#: table key (``KIND``) -> module of every synapse plug-in, in registration order
SYNAPSE_PLUGINS: dict[str, ModuleType] = {}
#: what a synapse plug-in module defines (``spikesim/kernel/README.md``)
SYNAPSE_ATTRIBUTES = ("NAME", "KIND", "PARAMS", "COLUMNS", "COMMON", "ARCHIVES_POST",
                      "conn_arrays", "new_columns", "send")

#: each plug-in contract: the kernels its module must define, the optional ones with the
#: class flag that asks for them, its range of kind codes (end None: unbounded) and its name
CONTRACTS = {
    NeuronKind: (("update", "receive_spike"),
                 {"receive_current": "receives_current", "sample": "recordables"},
                 kinds.FIRST_NEURON_KIND, None, "neuron model"),
    SpikeGeneratorKind: (("next_spike",), {}, kinds.FIRST_SPIKE_GENERATOR_KIND,
                         kinds.FIRST_TRAIN_GENERATOR_KIND, "spike generator"),
    TrainGeneratorKind: (("draw",), {"prepare": "prepares"}, kinds.FIRST_TRAIN_GENERATOR_KIND,
                         kinds.FIRST_CURRENT_GENERATOR_KIND, "train generator"),
    CurrentGeneratorKind: (("current",), {"sample": "recordables"},
                           kinds.FIRST_CURRENT_GENERATOR_KIND, kinds.FIRST_NEURON_KIND,
                           "current generator"),
}


def _register_devices() -> None:
    from spikesim.models.multimeter import Multimeter
    from spikesim.models.spike_recorder import SpikeRecorder
    from spikesim.models.volume_transmitter import VolumeTransmitter
    from spikesim.models.weight_recorder import WeightRecorder

    for cls in (SpikeRecorder, Multimeter, VolumeTransmitter, WeightRecorder):
        KIND_CLASSES[cls.kind] = cls


def check_neuron_model(cls: Any) -> None:
    """Raise BadProperty unless ``cls`` fulfils the neuron, spike-generator, train-generator
    or current-generator plug-in contract."""
    if not (isinstance(cls, type) and issubclass(cls, tuple(CONTRACTS))):
        raise BadProperty(f"register_model: {cls!r} is not a NeuronKind, SpikeGeneratorKind, "
                          "TrainGeneratorKind or CurrentGeneratorKind subclass.")
    required, optional = _contract(cls)[:2]
    name = getattr(cls, "nest_name", None)
    if not isinstance(name, str) or not name:
        raise BadProperty(f"register_model: {cls.__name__} has no nest_name (the model name).")
    module = importlib.import_module(cls.__module__)
    needed = list(required)
    needed += [fn for fn, flag in optional.items() if getattr(cls, flag)]
    missing = [fn for fn in needed if not hasattr(getattr(module, fn, None), "py_func")]
    if missing:
        raise BadProperty(
            f"register_model: module {cls.__module__} of {name} must define the Numba "
            f"kernel(s) {', '.join(missing)} (see spikesim/kernel/README.md)."
        )
    if issubclass(cls, NeuronKind) and 0 not in cls.receptor_types:
        raise BadProperty(f"register_model: {name}.receptor_types must contain 0, got "
                          f"{cls.receptor_types!r}.")


def _contract(cls: type[NodeKind]) -> tuple[Any, ...]:
    """The entry of :data:`CONTRACTS` of the plug-in class ``cls``."""
    return next(entry for base, entry in CONTRACTS.items() if issubclass(cls, base))


def register_model(cls: type[NodeKind]) -> type[NodeKind]:
    """Make the neuron model, spike, train or current generator ``cls`` known to spikesim
    (usable as a class decorator).

    ``cls.nest_name`` becomes a node model of every kernel made from now on
    (``spikesim.register_model`` also adds it to the current one). Registering the same
    class again does nothing; another class of a taken name is refused.
    """
    check_neuron_model(cls)
    for kind, known in KIND_CLASSES.items():
        if known is cls:
            return cls
        if known.nest_name == cls.nest_name:
            raise BadProperty(f"register_model: a node model named '{cls.nest_name}' exists "
                              f"already ({known.__module__}.{known.__name__}, kind {kind}).")
    first, end, what = _contract(cls)[2:]
    taken = [k for k in KIND_CLASSES if k >= first and (end is None or k < end)]
    code = max([first - 1, *taken]) + 1
    if end is not None and code >= end:
        raise BadProperty(f"register_model: no kind code left for the {what} "
                          f"'{cls.nest_name}' (at most {end - first}).")
    cls.kind = code
    KIND_CLASSES[cls.kind] = cls
    return cls


def register_synapse_model(module: ModuleType) -> ModuleType:
    """Make the synapse model of ``module`` (a plug-in: its table columns, parameters and
    Numba ``send`` kernel) known to spikesim; registering it again does nothing."""
    missing = [a for a in SYNAPSE_ATTRIBUTES if not hasattr(module, a)]
    if module.__dict__.get("ARCHIVES_POST") and not hasattr(module, "history_needed"):
        missing.append("history_needed")
    if missing:
        raise BadProperty(f"register_synapse_model: module {module.__name__} must define "
                          f"{', '.join(missing)} (see spikesim/kernel/README.md).")
    known = SYNAPSE_PLUGINS.get(module.KIND)
    if known is module:
        return module
    if known is not None or module.KIND in ("static", "dopa") or any(
            m.NAME == module.NAME for m in SYNAPSE_PLUGINS.values()):
        raise BadProperty(f"register_synapse_model: the synapse model '{module.NAME}' or "
                          f"its table '{module.KIND}' exists already.")
    SYNAPSE_PLUGINS[module.KIND] = module
    return module


def neuron_classes() -> list[type[NeuronKind]]:
    """The registered neuron models in kind order."""
    return [cls for kind, cls in sorted(KIND_CLASSES.items()) if kinds.is_neuron(kind)]


def _register_builtins() -> None:
    _register_devices()
    for module_name in (*BUILTIN_SPIKE_GENERATOR_MODULES, *BUILTIN_TRAIN_GENERATOR_MODULES,
                        *BUILTIN_CURRENT_GENERATOR_MODULES, *BUILTIN_NEURON_MODULES):
        module = importlib.import_module(module_name)
        register_model(module.MODEL)
    for module_name in BUILTIN_SYNAPSE_MODULES:
        register_synapse_model(importlib.import_module(module_name))


_register_builtins()
