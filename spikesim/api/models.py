"""``GetDefaults``, ``SetDefaults``, ``CopyModel`` and the model lists (PyNEST hl_api_models)."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from spikesim.api import random as sprandom
from spikesim.api.output import check_output, to_json
from spikesim.api.state import kernel
from spikesim.errors import (
    BadProperty,
    KernelException,
    NESTError,
    UnaccessedDictionaryEntry,
    UnknownParameter,
    did_you_mean,
)
from spikesim.kernel.engine import KIND_CLASSES, NodeModel, SynapseModel
from spikesim.models.registry import SYNAPSE_PLUGINS

#: NEST's largest number of synapse models (its connection ids hold 9 bits for the model)
MAX_SYNAPSE_MODELS = 511


def _model_dict(model: NodeModel | SynapseModel) -> dict[str, Any]:
    if isinstance(model, NodeModel):
        cls = KIND_CLASSES[model.kind]
        d = copy.deepcopy(model.defaults)
        for k, p in cls.params.items():
            if p.readonly:
                d[k] = p.default
        d.update(model=model.name, element_type=cls.element_type,
                 model_id=node_model_id(model.name))
        if cls.recordables:
            d["recordables"] = list(cls.recordables)
        return d
    d = {**copy.deepcopy(model.defaults), **copy.deepcopy(model.common)}
    grid = kernel.grid
    d["delay"] = grid.delay_steps_to_ms(grid.delay_steps(d["delay"]))  # as stored: steps
    d.update(synapse_model=model.name, receptor_type=d.get("receptor_type", 0),
             synapse_modelid=model.synapse_id, num_connections=_count_connections(model))
    return d


def node_model_id(name: str) -> int:
    """NEST's ``model_id``: the node model's place in creation order (copies come after)."""
    return list(kernel.node_models).index(name)


def _count_connections(model: SynapseModel) -> int:
    """Number of connections of one synapse model."""
    table = kernel.tables[model.implementation]
    table.finalize(kernel.n_nodes)
    return int(np.count_nonzero(table.equal("synapse_id", model.synapse_id)))


def GetDefaults(model: str, keys: str | list[str] | None = None, output: str = "") -> Any:
    """Defaults of a node or synapse model: all (dict), one key (value) or several (a list
    of values, as PyNEST); ``output="json"`` gives the result as a JSON string."""
    check_output(output, ("", "json"))
    d = _model_dict(kernel.model_of_name(model))
    if keys is None:
        result: Any = d
    else:
        names = [keys] if isinstance(keys, str) or not hasattr(keys, "__iter__") else list(keys)
        for key in names:
            if not isinstance(key, str) or key not in d:
                raise UnknownParameter(f"{model} has no parameter '{key}'."
                                       f"{did_you_mean(str(key), d)}")
        result = d[keys] if isinstance(keys, str) else [d[k] for k in names]
    return to_json(result) if output == "json" else result


def SetDefaults(model: str, params: dict[str, Any] | str, val: Any = None) -> None:
    """Change defaults of a model (transactional: invalid input changes nothing)."""
    if isinstance(params, str):
        params = {params: val}
    entry = kernel.model_of_name(model)
    if isinstance(entry, NodeModel):
        _set_node_defaults(entry, params)
    else:
        _set_synapse_defaults(entry, params)
    kernel.model_defaults_modified = True  # as NEST: the thread count is now fixed


def _set_node_defaults(entry: NodeModel, params: dict[str, Any]) -> None:
    for key, value in params.items():
        if isinstance(value, (sprandom.Parameter, list, tuple, np.ndarray)) and not isinstance(
                entry.defaults.get(key), (list, tuple, np.ndarray)):
            raise BadProperty(f"SetDefaults: {entry.name} {key} takes one value, not "
                              f"{value!r} (random parameters and lists are for nodes).")
    impl = kernel.kinds[entry.kind]
    converted = impl.convert_updates(params, 1, entry.name)
    trial = type(impl)()
    trial.grid, trial.kernel = impl.grid, impl.kernel
    trial.create(np.array([1]), entry.name, {**copy.deepcopy(entry.defaults), **params})
    for k, v in converted.items():
        entry.defaults[k] = v[0] if isinstance(v, list) else v[0].item()


def _set_synapse_defaults(entry: SynapseModel, params: dict[str, Any]) -> None:
    new_defaults = dict(entry.defaults)
    new_common = dict(entry.common)
    for key, value in params.items():
        if key in entry.common:
            new_common[key] = value
        elif key in entry.params:
            p = entry.params[key]
            new_defaults[key] = p.convert(entry.name, key, value)
            if key == "delay":
                kernel.grid.check_delays(np.array([new_defaults[key]]))
        else:
            allowed = [*entry.params, *entry.common]
            raise UnaccessedDictionaryEntry(
                f"Unaccessed elements in params: {entry.name} has no parameter '{key}'."
                f"{did_you_mean(key, allowed)} "
                f"Allowed: {', '.join(sorted(allowed))}."
            )
    kernel.validate_synapse_common(entry, new_common)
    plugin = SYNAPSE_PLUGINS.get(entry.implementation)
    if plugin is not None and hasattr(plugin, "check_defaults"):
        plugin.check_defaults(entry.name, new_defaults)  # NEST checks its default connection
    entry.defaults, entry.common = new_defaults, new_common


def CopyModel(existing: str, new: str, params: dict[str, Any] | None = None) -> None:
    """Make model ``new`` as a copy of ``existing`` with changed defaults."""
    if not isinstance(new, str) or not new:
        raise BadProperty(f"CopyModel: the new name must be a non-empty string, got {new!r}.")
    if new in kernel.node_models or new in kernel.synapse_models:
        raise NESTError(f"CopyModel: a model called '{new}' already exists; choose another name.")
    entry = kernel.model_of_name(existing)
    if not isinstance(entry, NodeModel) and len(kernel.synapse_models) >= MAX_SYNAPSE_MODELS:
        raise KernelException(f"CopyModel: Synapse model count exceeded: at most "
                              f"{MAX_SYNAPSE_MODELS} synapse models (NEST's limit).")
    if isinstance(entry, NodeModel):
        clone = NodeModel(new, entry.kind, copy.deepcopy(entry.defaults), builtin=False)
        kernel.node_models[new] = clone
        try:
            if params:
                _set_node_defaults(clone, params)
        except Exception:
            del kernel.node_models[new]
            raise
    else:
        clone_s = SynapseModel(new, entry.implementation, entry.params,
                               copy.deepcopy(entry.defaults), copy.deepcopy(entry.common),
                               synapse_id=len(kernel.synapse_models), builtin=False)
        kernel.synapse_models[new] = clone_s
        try:
            if params:
                _set_synapse_defaults(clone_s, params)
        except Exception:
            del kernel.synapse_models[new]
            raise
    kernel.model_defaults_modified = True  # NEST sets a copy's defaults, even with no params


def node_models() -> tuple[str, ...]:
    """Names of all node models."""
    return tuple(sorted(kernel.node_models))


def synapse_models() -> tuple[str, ...]:
    """Names of all synapse models."""
    return tuple(sorted(kernel.synapse_models))


def register_model(cls: Any) -> Any:
    """Make a neuron model, spike generator or current generator defined outside spikesim
    usable (``Create(cls.nest_name)``): ``cls`` is a :class:`spikesim.models.base.NeuronKind`,
    :class:`spikesim.models.base.SpikeGeneratorKind` or
    :class:`spikesim.models.base.CurrentGeneratorKind` subclass whose module defines its
    Numba kernels (``spikesim/kernel/README.md``, "Neuron models as plug-ins", "Device
    models as plug-ins"). Usable as a class decorator; registering the same class again
    does nothing."""
    from spikesim.models.registry import register_model as register

    register(cls)
    kernel.add_model(cls)
    return cls


def register_synapse_model(module: Any) -> Any:
    """Make a synapse model defined outside spikesim usable (``syn_spec={"synapse_model":
    module.NAME}``): ``module`` defines its table columns, parameters and Numba ``send``
    kernel (``spikesim/kernel/README.md``, "Synapse models as plug-ins"). Registering the
    same module again does nothing."""
    from spikesim.models.registry import register_synapse_model as register

    register(module)
    kernel.add_synapse_plugin(module)
    return module
