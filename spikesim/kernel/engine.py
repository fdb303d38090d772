"""The Python side of the kernel: nodes, connections, Prepare/Run/Cleanup and recorder data.

One :class:`Kernel` instance holds the whole simulation. The PyNEST-shaped functions in
``spikesim.api`` translate user arguments into calls on it; the compiled loop in
:mod:`spikesim.kernel.scheduler` does the numerics.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numba
import numpy as np

from spikesim._hugepages import with_small_pages
from spikesim.errors import (
    BadDelay,
    BadParameter,
    BadProperty,
    IllegalConnection,
    KernelException,
    KernelStateError,
    NumericalInstability,
    UnaccessedDictionaryEntry,
    UnknownModelName,
    UnknownReceptorType,
    did_you_mean,
)
from spikesim.kernel import archiving, assemble, connections, kinds, scheduler
from spikesim.kernel.connections import ConnectionTable, incoming_index, values_to_check
from spikesim.kernel.jit import choose_threading_layer
from spikesim.kernel.rng import (
    BIT_GENERATORS,
    DEFAULT_RNG_TYPE,
    TrainStreams,
    connection_keys,
    construction_rng,
)
from spikesim.kernel.timeconv import STEPS_INF, TimeGrid
from spikesim.models.base import NeuronKind, NodeKind
from spikesim.models.registry import KIND_CLASSES, SYNAPSE_PLUGINS
from spikesim.params import Param
from spikesim.synapses import static_synapse, stdp_dopamine_synapse

DEFAULT_RNG_SEED = 143202461

#: entries per node the spike histories start with (doubled when a row cannot be pruned).
#: Small on purpose: a row is pruned only when full, so the capacity sets how many entries a
#: query searches and how much memory the histories take (Brunel N = 12 500 with E→E
#: stdp_synapse settles at 8 with about 4 entries in use; starting at 16 kept about 8 in use
#: and ran about 5 % slower over 420 ms, 15-18 % over its first 100 ms).
HISTORY_START_CAPACITY = 4


def implementation_params(kind: str) -> dict[str, Param]:
    """The per-connection parameters of a synapse implementation (table key)."""
    if kind == static_synapse.KIND:
        return static_synapse.PARAMS
    if kind == stdp_dopamine_synapse.KIND:
        return stdp_dopamine_synapse.PARAMS
    return SYNAPSE_PLUGINS[kind].PARAMS


@dataclass
class NodeModel:
    """A node model name with its implementation kind and its current defaults."""

    name: str
    kind: int
    defaults: dict[str, Any]
    builtin: bool = True


@dataclass
class SynapseModel:
    """A synapse model name: implementation (``"static"``, ...), defaults, common properties."""

    name: str
    implementation: str
    params: dict[str, Param]
    defaults: dict[str, Any]
    common: dict[str, Any] = field(default_factory=dict)
    synapse_id: int = 0
    builtin: bool = True


class NodeGroup(NamedTuple):
    """The nodes of one kind within a list of node ids."""

    kind: int
    sel: np.ndarray  #: their positions in the list
    idx: np.ndarray  #: their local indices within the kind


def _node_model_of(cls: type[NodeKind]) -> NodeModel:
    defaults = {k: copy.deepcopy(p.default) for k, p in cls.params.items() if not p.readonly}
    return NodeModel(cls.nest_name, cls.kind, defaults)


def _builtin_node_models() -> dict[str, NodeModel]:
    models = {cls.nest_name: _node_model_of(cls) for cls in KIND_CLASSES.values()}
    vm_defaults = dict(models["multimeter"].defaults, record_from=["V_m"], interval=1.0)
    models["voltmeter"] = NodeModel("voltmeter", kinds.MULTIMETER, vm_defaults)
    return dict(sorted(models.items()))


class Kernel:
    """All state of one simulation (PyNEST's kernel)."""

    def __init__(self) -> None:
        self.reset()

    # ================================================================ set-up
    def reset(self) -> None:
        """Forget every node, connection and setting (``ResetKernel``)."""
        self.grid = TimeGrid(0.1)
        self.rng_seed = DEFAULT_RNG_SEED
        self.rng_type = DEFAULT_RNG_TYPE
        self.construction_calls = 0
        self.kinds: dict[int, NodeKind] = {}
        for cls in KIND_CLASSES.values():
            self._add_kind(cls)
        self.node_models = _builtin_node_models()
        self.synapse_models: dict[str, SynapseModel] = {}
        self._register_synapse("static_synapse", static_synapse.KIND, static_synapse.PARAMS,
                               {"weight_recorder": None})
        for plugin in SYNAPSE_PLUGINS.values():
            self._add_synapse_plugin(plugin)
        self._register_synapse(
            "stdp_dopamine_synapse", stdp_dopamine_synapse.KIND, stdp_dopamine_synapse.PARAMS,
            {"volume_transmitter": None,
             **{k: p.default for k, p in stdp_dopamine_synapse.COMMON.items()},
             "weight_recorder": None},
        )
        self.node_kind = np.full(1, -1, np.int64)
        self.node_local = np.full(1, -1, np.int64)
        self.n_nodes = 0
        #: nodes that have a thread-local id (NEST assigns them at Connect and Prepare)
        self.n_nodes_placed = 0
        self.tables: dict[str, ConnectionTable] = {
            "static": ConnectionTable(coded=True),
            "dopa": ConnectionTable(stdp_dopamine_synapse.COLUMNS),
            **{kind: _plugin_table(plugin) for kind, plugin in SYNAPSE_PLUGINS.items()},
        }
        self.history = archiving.empty_history(0, HISTORY_START_CAPACITY)
        self.dopa_lists: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.min_delay_steps: int | None = None
        self.max_delay_steps: int | None = None
        self.delay_extrema_set = False
        self.simulated = False
        self.prepared = False
        #: why the network state is undefined (a run ended with an error), or ""; NEST's
        #: inconsistent state: Prepare and Run refuse until ResetKernel
        self.inconsistent = ""
        self.local_num_threads = 1  # accepted, results do not depend on it (set_threads)
        self.model_defaults_modified = False
        self.in_run_manager = False
        self._ascii_opened: set[str] = set()  # files of ascii recorders this kernel writes
        self.ks = np.zeros(scheduler.K_SIZE, np.int64)
        self.ks[scheduler.K_MM_WIDTH] = _sample_width()
        self.buffers: dict[Any, np.ndarray] = {}
        self.ring_len = 0
        #: the recorders' event rows (``ks`` counts them; ``run`` returns grown copies)
        self.events = scheduler.new_event_columns(int(self.ks[scheduler.K_MM_WIDTH]))
        self._run_entry: tuple[Any, Any] | None = None
        self.register: Any = None
        #: per train-generator kind: the streams of its connections to neurons and to spike
        #: recorders
        self.train_streams: dict[int, tuple[TrainStreams, TrainStreams]] = {}
        self.args: tuple[Any, ...] | None = None
        self.structure_dirty = True
        self.print_time = False
        self.overwrite_files = False
        #: NEST's waveform-relaxation settings; no spikesim model iterates (no gap junctions,
        #: no rate neurons), so they are only stored, with NEST's rules (api.simulation)
        self.waveform_relaxation: dict[str, Any] = {
            "use_wfr": True, "wfr_comm_interval": 1.0, "wfr_tol": 1e-4,
            "wfr_max_iterations": 15, "wfr_interpolation_order": 3,
        }
        self.data_path = ""
        self.data_prefix = ""
        self.local_spike_counter = 0
        # a new token whenever node ids may name other nodes (reset, load): callers that
        # cache ``node_groups`` results compare it
        self._layout_token = object()

    def _add_kind(self, cls: type[NodeKind]) -> None:
        impl = cls()
        impl.kernel = self
        impl.grid = self.grid
        self.kinds[cls.kind] = impl
        self.refresh_neuron_list()

    def refresh_neuron_list(self) -> None:
        """Note the neuron kinds in kind order (after ``kinds`` changed: a new model, load)."""
        self._neurons: list[NeuronKind] = [
            k for kind, k in sorted(self.kinds.items()) if kinds.is_neuron(kind)]

    def add_model(self, cls: type[NodeKind]) -> None:
        """Make a model registered after this kernel was made known to it (its kinds and
        node models); the multimeter rows widen if it has more recordables than any other."""
        if cls.kind in self.kinds:
            return
        self._add_kind(cls)
        self.node_models[cls.nest_name] = _node_model_of(cls)
        self.node_models = dict(sorted(self.node_models.items()))
        width = _sample_width()
        old = int(self.ks[scheduler.K_MM_WIDTH])
        if width > old:
            n = int(self.ks[scheduler.K_N_MM])
            vals = self._sample_rows()[3]
            wide = np.zeros((len(self.events.mm_rec), width))
            wide[:n, :old] = vals
            self.events = self.events._replace(mm_vals=wide.ravel())
            self.ks[scheduler.K_MM_WIDTH] = width
            self.args = None

    def _add_synapse_plugin(self, plugin: Any) -> None:
        """The synapse model of a plug-in module (its table is made with the others)."""
        self._register_synapse(plugin.NAME, plugin.KIND, plugin.PARAMS,
                               {**{k: p.default for k, p in plugin.COMMON.items()},
                                "weight_recorder": None})

    def add_synapse_plugin(self, plugin: Any) -> None:
        """Make a synapse plug-in registered after this kernel was made known to it."""
        if plugin.KIND in self.tables:
            return
        self.tables[plugin.KIND] = _plugin_table(plugin)
        self._add_synapse_plugin(plugin)

    def _register_synapse(self, name: str, implementation: str, params: dict[str, Param],
                          common: dict[str, Any] | None = None, builtin: bool = True) -> None:
        defaults = {k: copy.deepcopy(p.default) for k, p in params.items()}
        self.synapse_models[name] = SynapseModel(
            name, implementation, params, defaults, dict(common or {}),
            synapse_id=len(self.synapse_models), builtin=builtin,
        )

    def validate_synapse_common(self, model: SynapseModel, common: dict[str, Any]) -> None:
        """Check the common properties of a synapse model (raises before anything changes)."""
        for key, kind in (("weight_recorder", kinds.WEIGHT_RECORDER),
                          ("volume_transmitter", kinds.VOLUME_TRANSMITTER)):
            if key not in common or common[key] is None:
                continue
            ids = np.atleast_1d(np.asarray(common[key], dtype=np.int64))
            if len(ids) != 1 or not 1 <= ids[0] <= self.n_nodes or (
                    self.node_kind[ids[0]] != kind):
                raise BadProperty(
                    f"{model.name}: {key} must be a single {KIND_CLASSES[kind].nest_name} "
                    f"node, got {common[key]!r}."
                )
        plugin = SYNAPSE_PLUGINS.get(model.implementation)
        common_params = plugin.COMMON if plugin is not None else (
            stdp_dopamine_synapse.COMMON if model.implementation == "dopa" else {})
        for key, p in common_params.items():
            common[key] = p.convert(model.name, key, common[key])
        if model.implementation == "dopa" and not common["Wmin"] <= common["Wmax"]:
            raise BadProperty(
                f"{model.name}: Wmin ({common['Wmin']}) must not exceed Wmax "
                f"({common['Wmax']})."
            )
        self.args = None

    def node_model(self, name: str) -> NodeModel:
        """Return the node model ``name`` or raise ``UnknownModelName`` with a hint."""
        try:
            return self.node_models[name]
        except (KeyError, TypeError):
            raise UnknownModelName(
                f"'{name}' is not a known node model.{did_you_mean(str(name), self.node_models)}"
                " See spikesim.node_models."
            ) from None

    def synapse_model(self, name: str) -> SynapseModel:
        """Return the synapse model ``name`` or raise ``UnknownModelName`` with a hint."""
        try:
            return self.synapse_models[name]
        except (KeyError, TypeError):
            raise UnknownModelName(
                f"'{name}' is not a known synapse model."
                f"{did_you_mean(str(name), self.synapse_models)} See spikesim.synapse_models."
            ) from None

    def model_of_name(self, name: str) -> NodeModel | SynapseModel:
        """Node or synapse model of that name."""
        if name in self.node_models:
            return self.node_models[name]
        if name in self.synapse_models:
            return self.synapse_models[name]
        raise UnknownModelName(
            f"'{name}' is not a known model."
            f"{did_you_mean(str(name), [*self.node_models, *self.synapse_models])} "
            "See spikesim.node_models and spikesim.synapse_models."
        )

    def check_not_in_run(self, what: str) -> None:
        """Refuse structural changes between Prepare and Cleanup."""
        if self.prepared:
            raise KernelStateError(
                f"{what}() cannot be called between Prepare() and Cleanup(); "
                "leave the RunManager block (or call Cleanup()) first."
            )

    # ================================================================ kernel status
    def set_resolution(self, resolution: float) -> None:
        """Change the resolution (NEST's rule: only before any node exists, any simulation ran
        and any model default changed, ``CopyModel`` included)."""
        errors = [text for condition, text in (
            (self.n_nodes > 0, "Nodes have already been created"),
            (self.simulated, "Network has been simulated"),
            (self.model_defaults_modified, "Model defaults were modified"),
        ) if condition]
        if len(errors) == 1:
            raise KernelException(f"{errors[0]}: time representation cannot be changed.")
        if errors:
            raise KernelException("Time representation unchanged. Error conditions: "
                                  + " ".join(f"{e}." for e in errors))
        old = self.grid
        new = TimeGrid(float(resolution), old.tics_per_ms)
        if self.delay_extrema_set and self.min_delay_steps is not None:
            md_ms = old.steps_to_ms(self.min_delay_steps)
            mx_ms = old.steps_to_ms(self.max_delay_steps)
            self.min_delay_steps = max(1, math.floor(md_ms / new.resolution + 1e-9))
            self.max_delay_steps = math.ceil(mx_ms / new.resolution - 1e-9)
        for model in self.synapse_models.values():
            # NEST's calibration of the default delay: steps at the old resolution, as time,
            # rounded up to the new grid (1.0 ms at h = 0.3 becomes 1.2 ms)
            steps = max(1, new.duration_steps(old.steps_to_ms(old.delay_steps(
                model.defaults["delay"]))))
            model.defaults["delay"] = new.delay_steps_to_ms(steps)
        self.grid = new
        for impl in self.kinds.values():
            impl.grid = new
        self.structure_dirty = True

    def set_delay_extrema(self, min_delay: float | None, max_delay: float | None) -> None:
        """``nest.set(min_delay=..., max_delay=...)``: fix the delay range explicitly."""
        if self.simulated:
            raise KernelException(
                "min_delay and max_delay cannot be changed after the network has been simulated."
            )
        if (min_delay is None) != (max_delay is None):
            raise BadProperty("Both min_delay and max_delay have to be specified.")
        if self.num_connections():
            raise BadProperty("Connections already exist. Please call ResetKernel first "
                              "(min_delay and max_delay are set before any Connect).")
        lo, hi = float(min_delay), float(max_delay)
        # NEST's rule: max_delay rounds up to a step (ms_stamp); min_delay rounds down (the
        # ms_stamp step, less one when that step lies above the value): 0.7 at h = 0.2 -> 0.6
        lo_steps = self.grid.stamp_steps(lo)
        if self.grid.steps_to_ms(lo_steps) > lo:
            lo_steps -= 1
        hi_steps = self.grid.stamp_steps(hi)
        if lo_steps < 1:
            raise BadDelay(
                f"min_delay {lo} ms is invalid: it must be at least the resolution "
                f"({self.grid.resolution} ms)."
            )
        if hi_steps < lo_steps:
            raise BadDelay(f"max_delay ({hi} ms) must be >= min_delay ({lo} ms).")
        self.min_delay_steps, self.max_delay_steps = lo_steps, hi_steps
        self.delay_extrema_set = True
        self.structure_dirty = True

    @property
    def min_delay_ms(self) -> float:
        """Smallest delay in ms (resolution before any connection)."""
        s = self.min_delay_steps or 1
        return self.grid.steps_to_ms(s)

    @property
    def max_delay_ms(self) -> float:
        """Largest delay in ms (resolution before any connection)."""
        s = self.max_delay_steps or 1
        return self.grid.steps_to_ms(s)

    def set_seed(self, seed: int) -> None:
        """Reseed every random stream (``rng_seed``)."""
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not (
            0 < int(seed) < 2**32
        ):
            raise BadProperty(f"rng_seed must be an integer in [1, 2**32 - 1], got {seed!r}.")
        self.rng_seed = int(seed)
        self.construction_calls = 0
        self.structure_dirty = True

    def set_rng_type(self, rng_type: str) -> None:
        """Choose the bit generator of connection rules and random parameters (``rng_type``,
        one of ``BIT_GENERATORS``) and restart its streams from ``rng_seed``."""
        if rng_type not in BIT_GENERATORS:
            raise BadProperty(f"'{rng_type}' is not a known RNG type. See rng_types for "
                              f"available types: {', '.join(BIT_GENERATORS)}.")
        self.rng_type = rng_type
        self.construction_calls = 0

    def construction_generator(self) -> np.random.Generator:
        """A fresh numpy Generator for one randomised Create/Connect call."""
        self.construction_calls += 1
        return construction_rng(self.rng_seed, self.construction_calls, self.rng_type)

    @property
    def current_step(self) -> int:
        """The kernel's time in steps."""
        return int(self.ks[scheduler.K_STEP])

    @property
    def biological_time(self) -> float:
        """Current time in ms."""
        return self.grid.steps_to_ms(int(self.ks[scheduler.K_STEP]))

    # ================================================================ nodes
    def create(self, model_name: str, n: int, params: dict[str, Any]) -> np.ndarray:
        """Create ``n`` nodes of a model with per-node ``params``; return their gids."""
        self.check_not_in_run("Create")
        model = self.node_model(model_name)
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise BadParameter(f"Create: n must be a positive integer, got {n!r}.")
        impl = self.kinds[model.kind]
        gids = np.arange(self.n_nodes + 1, self.n_nodes + 1 + int(n), dtype=np.int64)
        impl.now_step = int(self.ks[scheduler.K_STEP])
        # NEST copies its prototype unchecked: a built-in default that is only valid there
        # (the multimeter's 1 ms interval at any resolution) is not checked either
        values = {k: copy.deepcopy(v) for k, v in model.defaults.items()
                  if k not in impl.unchecked_defaults
                  or not values_equal(v, impl.params[k].default)}
        values.update(params)
        local = impl.create(gids, model.name, values)
        self.node_kind = np.concatenate([self.node_kind, np.full(n, model.kind, np.int64)])
        self.node_local = np.concatenate([self.node_local, local.astype(np.int64)])
        self.n_nodes += int(n)
        self.structure_dirty = True
        return gids

    def locate(self, gids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kinds and local indices of node ids."""
        gids = np.asarray(gids, dtype=np.int64)
        if gids.size and (gids.min() < 1 or gids.max() > self.n_nodes):
            raise BadParameter(
                f"node id {int(gids.min() if gids.min() < 1 else gids.max())} does not exist "
                f"(the network has {self.n_nodes} nodes)."
            )
        return self.node_kind[gids], self.node_local[gids]

    @property
    def layout_token(self) -> object:
        """Unchanged as long as every existing node id keeps its kind and local index."""
        return self._layout_token

    def node_groups(self, gids: np.ndarray) -> list[NodeGroup]:
        """Split node ids by kind, in ascending kind order; the index arrays are read-only.

        Raises ``BadParameter`` for an id that does not exist.
        """
        kind_arr, local = self.locate(gids)
        if len(kind_arr) and kind_arr.min() == kind_arr.max():
            groups = [NodeGroup(int(kind_arr[0]), np.arange(len(kind_arr)), local)]
        else:
            groups = []
            for kind in np.unique(kind_arr).tolist():
                sel = np.flatnonzero(kind_arr == kind)
                groups.append(NodeGroup(kind, sel, local[sel]))
        for g in groups:
            g.sel.setflags(write=False)
            g.idx.setflags(write=False)
        return groups

    def kinds_of(self, gids: np.ndarray) -> np.ndarray:
        """Kinds of node ids (checked to exist), as int8."""
        gids = np.asarray(gids)
        if not np.issubdtype(gids.dtype, np.integer):
            gids = gids.astype(np.int64)
        if gids.size:
            lo, hi = int(gids.min()), int(gids.max())
            if lo < 1 or hi > self.n_nodes:
                raise BadParameter(
                    f"node id {lo if lo < 1 else hi} does not exist (the network has "
                    f"{self.n_nodes} nodes)."
                )
        kind = self.node_kind.astype(np.int8)
        out = np.empty(gids.shape, np.int8)
        block = 2**20  # indexing with int32 ids copies them to int64 first: in blocks
        for start in range(0, gids.size, block):
            out.flat[start:start + block] = kind[gids.flat[start:start + block]]
        return out

    def model_name_of(self, gid: int) -> str:
        """Name of the model node ``gid`` was created from."""
        kind, local = self.node_kind[gid], self.node_local[gid]
        return self.kinds[int(kind)].model_names[int(local)]

    def set_nodes(self, gids: np.ndarray, updates: dict[str, Any],
                  groups: list[NodeGroup] | None = None) -> None:
        """Transactional set of node parameters: every kind's values are checked first.

        ``groups`` is ``node_groups(gids)`` where the caller has it already.
        """
        if groups is None:
            groups = self.node_groups(gids)
        n = len(gids)
        plans = []
        for kind, sel, idx in groups:
            impl = self.kinds[kind]
            model = impl.model_names[int(idx[0])]
            sub = {k: _select(v, sel, n) for k, v in updates.items()}
            plans.append((impl, idx, sub, model))
        for impl, _, _, _ in plans:
            impl.now_step = int(self.ks[scheduler.K_STEP])
        checked = [(impl, idx, impl.validate(idx, sub, model)) for impl, idx, sub, model in plans]
        for impl, idx, new in checked:
            impl.commit(idx, new)

    # ================================================================ connections
    def add_connections(
        self, syn: SynapseModel, sources: np.ndarray, targets: np.ndarray,
        weights: np.ndarray, delays_ms: np.ndarray, receptors: np.ndarray,
        extra: dict[str, np.ndarray] | None = None, params_given: bool = True,
    ) -> range:
        """Validate and store connections; return their ids.

        ``params_given``: the synapse specification set parameters besides weight, delay and
        receptor; as in NEST only then is the plastic weight checked against them (NEST sets
        the weight alone without its checks).
        """
        self.check_not_in_run("Connect")
        self.n_nodes_placed = self.n_nodes
        if len(sources) == 0:
            return range(0)
        src_kind = self.kinds_of(sources)
        tgt_kind = self.kinds_of(targets)
        self._check_kinds(syn, src_kind, tgt_kind, receptors)
        receptors = self._multimeter_connections(np.asarray(sources), np.asarray(targets),
                                                 src_kind, receptors)
        probe = values_to_check(weights)
        if not np.all(np.isfinite(probe)):
            bad = probe[~np.isfinite(probe)][0]
            raise BadProperty(f"{syn.name}: weight must be finite, got {bad}.")
        if int(values_to_check(receptors).max()) > connections.MAX_INT16:
            raise BadProperty(f"{syn.name}: receptor_type {int(np.max(receptors))} is beyond "
                              f"the largest one spikesim stores ({connections.MAX_INT16}).")
        extra = self._plastic_columns(syn, weights, len(sources), dict(extra or {}),
                                      params_given)
        delay_steps = self.grid.check_delays(delays_ms)
        self._update_delay_extrema(delay_steps, delays_ms)
        table = self.tables[syn.implementation]
        cols = {
            "source": sources, "target": targets, "weight": weights, "delay": delay_steps,
            "receptor": receptors,
            "synapse_id": np.broadcast_to(np.int16(syn.synapse_id), (len(sources),)),
            **extra,
        }
        ids = table.append(cols)
        self.structure_dirty = True
        return ids

    def _multimeter_connections(self, sources: np.ndarray, targets: np.ndarray,
                                src_kind: np.ndarray, receptors: np.ndarray) -> np.ndarray:
        """Check the connections from multimeters (NEST refuses a second connection of a
        multimeter to the same node, and recordables the target lacks) and return the
        receptors with NEST's for them: the k-th multimeter connected to a node is its
        receptor k (its data logger)."""
        mm = src_kind == kinds.MULTIMETER
        if not np.any(mm):
            return receptors
        table = self.tables["static"]
        old = [np.stack([table.sources(), table.cols["target"]], axis=1)]
        old += [np.stack([b["source"], b["target"]], axis=1) for b in table.pending]
        old_pairs = np.concatenate(old).astype(np.int64)
        new_pairs = np.stack([sources[mm], targets[mm]], axis=1).astype(np.int64)
        old_mm = old_pairs[self.node_kind[old_pairs[:, 0]] == kinds.MULTIMETER] \
            if len(old_pairs) else old_pairs.reshape(0, 2)
        pairs = np.concatenate([old_mm, new_pairs])
        uniq, counts = np.unique(pairs, axis=0, return_counts=True)
        if np.any(counts > 1):
            src, tgt = uniq[np.argmax(counts > 1)]
            raise IllegalConnection(
                f"multimeter {src} is already connected to node {tgt}; a multimeter can be "
                "connected to a given node only once."
            )
        record_from = self.kinds[kinds.MULTIMETER].lists["record_from"]
        pairs = np.unique(np.stack([self.node_local[sources[mm]],
                                    self.node_kind[targets[mm]]], axis=1), axis=0)
        for local, target_kind in pairs:
            have = KIND_CLASSES[int(target_kind)].recordables
            for name in record_from[int(local)]:
                if name not in have:
                    raise IllegalConnection(
                        "Creation of connection is not possible because: Cannot connect with "
                        f"unknown recordable {name} (the target records "
                        f"{', '.join(have) or 'nothing'})."
                    )
        loggers = np.bincount(old_mm[:, 1], minlength=self.n_nodes + 1)
        receptors = np.array(np.broadcast_to(receptors, np.shape(sources)), dtype=np.int64)
        for j in np.flatnonzero(mm):
            loggers[targets[j]] += 1
            receptors[j] = loggers[targets[j]]
        return receptors

    def _plastic_columns(self, syn: SynapseModel, weights: np.ndarray, n: int,
                         extra: dict[str, np.ndarray], params_given: bool,
                         ) -> dict[str, np.ndarray]:
        """Per-connection state columns of a plastic synapse, checked."""
        plugin = SYNAPSE_PLUGINS.get(syn.implementation)
        if plugin is not None:
            extra = plugin.new_columns(syn.name, weights, n, extra, params_given)
        elif syn.implementation == "dopa":
            if syn.common.get("volume_transmitter") is None:
                raise BadProperty(
                    f"{syn.name}: No volume transmitter has been assigned to the dopamine "
                    f"synapse model; set it first with SetDefaults('{syn.name}', "
                    "{'volume_transmitter': vt}) or CopyModel."
                )
            extra["t_last_update"] = np.zeros(n)
            extra["dopa_index"] = np.zeros(n, np.int64)
        return extra

    def _check_kinds(self, syn: SynapseModel, src_kind: np.ndarray, tgt_kind: np.ndarray,
                     receptors: np.ndarray) -> None:
        name = {k: cls.nest_name for k, cls in KIND_CLASSES.items()}
        n_kinds = max(KIND_CLASSES) + 1
        if src_kind.min() == src_kind.max() and tgt_kind.min() == tgt_kind.max():
            pair_codes = np.array([int(src_kind[0]) * n_kinds + int(tgt_kind[0])])
        else:
            pair_codes = np.unique(src_kind.astype(np.int32) * n_kinds + tgt_kind)
        for sk, tk in zip((pair_codes // n_kinds).tolist(),
                          (pair_codes % n_kinds).tolist(), strict=True):
            s_name, t_name = name[sk], name[tk]
            if sk in (kinds.SPIKE_RECORDER, kinds.WEIGHT_RECORDER):
                raise IllegalConnection(
                    f"{_NOT_POSSIBLE}{s_name} cannot be the source of a connection (it only "
                    "records)."
                )
            if tk == kinds.MULTIMETER:
                raise IllegalConnection(
                    f"{_NOT_POSSIBLE}a multimeter must be the "
                    "source of its connection: use Connect(multimeter, neurons), not "
                    "Connect(neurons, multimeter)."
                )
            if sk == kinds.MULTIMETER and not KIND_CLASSES[tk].recordables:
                raise IllegalConnection(
                    f"{_NOT_POSSIBLE}multimeter cannot record from {t_name}: it has no "
                    "recordables."
                )
            if kinds.is_stimulator(tk) and sk != kinds.MULTIMETER:
                raise IllegalConnection(f"{_NOT_POSSIBLE}{t_name} cannot receive spikes or "
                                        "currents.")
            if tk == kinds.VOLUME_TRANSMITTER and (not kinds.is_neuron(sk)
                                                   or syn.implementation != "static"):
                raise IllegalConnection(
                    f"{s_name} cannot be connected to a volume_transmitter through {syn.name}: "
                    "dopamine must come from neurons (e.g. a parrot_neuron) through a static "
                    "synapse."
                )
            if tk in (kinds.SPIKE_RECORDER, kinds.WEIGHT_RECORDER) and \
                    syn.implementation != "static":
                raise IllegalConnection(f"{t_name} can only be connected with a static synapse.")
            if tk == kinds.WEIGHT_RECORDER:
                raise IllegalConnection(
                    "a weight_recorder is not connected: assign it to a synapse model with "
                    "CopyModel(..., {'weight_recorder': wr}) or SetDefaults."
                )
            if kinds.is_current_generator(sk) and not getattr(KIND_CLASSES[tk],
                                                              "receives_current", False):
                raise IllegalConnection(f"{_NOT_POSSIBLE}{s_name} cannot send current to "
                                        f"{t_name}.")
            if kinds.is_stimulator(sk) and syn.implementation != "static":
                raise IllegalConnection(
                    f"{s_name} cannot be the source of a {syn.name} connection: devices cannot "
                    "drive plastic synapses. Put a parrot_neuron in between."
                )
        if not np.any(values_to_check(receptors)):
            return  # receptor 0 exists on every target
        receptors = np.broadcast_to(receptors, tgt_kind.shape)
        current = kinds.is_current_generator(src_kind)
        for tk in np.unique(tgt_kind).tolist():
            cls = KIND_CLASSES[tk]
            if not kinds.is_neuron(tk):
                continue  # devices: the receptor is the multimeter's logger or unused
            mine = tgt_kind == tk
            bad = mine & ~current & ~np.isin(receptors, cls.receptor_types)
            bad |= mine & current & ~np.isin(receptors, cls.current_receptor_types)
            if np.any(bad):
                i = int(np.argmax(bad))
                allowed = cls.current_receptor_types if current[i] else cls.receptor_types
                what = "for currents " if current[i] else ""
                raise UnknownReceptorType(
                    f"receptor_type {int(receptors[i])} does not exist {what}on {name[tk]} "
                    f"(allowed: {' or '.join(str(r) for r in allowed)})."
                )

    def _update_delay_extrema(self, steps: np.ndarray, ms: np.ndarray) -> None:
        lo, hi = int(steps.min()), int(steps.max())
        if self.delay_extrema_set or self.simulated:
            md, mx = self.min_delay_steps or 1, self.max_delay_steps or 1
            if lo < md or hi > mx:
                bad = ms[np.argmin(steps)] if lo < md else ms[np.argmax(steps)]
                why = "fixed after the first simulation" if self.simulated else "set explicitly"
                raise BadDelay(
                    f"Delay {bad} ms lies outside the delay range [{self.min_delay_ms}, "
                    f"{self.max_delay_ms}] ms ({why})."
                )
            return
        self.min_delay_steps = lo if self.min_delay_steps is None else min(lo, self.min_delay_steps)
        self.max_delay_steps = hi if self.max_delay_steps is None else max(hi, self.max_delay_steps)

    def check_delay_in_range(self, steps: np.ndarray, ms: np.ndarray) -> None:
        """For ``conn.set(delay=...)``: refuse delays outside fixed extrema."""
        if self.delay_extrema_set or self.simulated:
            self._update_delay_extrema(steps, ms)

    def validate_connection_updates(
        self, implementation: str, rows: np.ndarray, updates: dict[str, np.ndarray]
    ) -> dict[str, np.ndarray]:
        """Check per-connection updates (arrays of len(rows)); return values ready to store."""
        table = self.tables[implementation]
        model = None
        if len(rows):
            synapse_id = int(table.values("synapse_id", rows[:1])[0])
            model = next(m for m in self.synapse_models.values() if m.synapse_id == synapse_id)
        name = model.name if model else implementation
        out: dict[str, np.ndarray] = {}
        for key, arr in updates.items():
            if model is not None and key in model.common:
                raise UnaccessedDictionaryEntry(
                    f"{name}: '{key}' is a common property of the synapse model; set it with "
                    "SetDefaults or CopyModel, not on a connection."
                )
            if model is None or key not in model.params or key == "receptor_type":
                settable = [k for k in (model.params if model else {}) if k != "receptor_type"]
                hint = did_you_mean(key, settable)
                if key in ("source", "target", "receptor", "receptor_type", "synapse_model"):
                    raise BadProperty(f"{name}: '{key}' of an existing connection cannot be "
                                      "changed.")
                raise UnaccessedDictionaryEntry(
                    f"Unaccessed elements in params: {name} connections have no settable "
                    f"property '{key}'.{hint} "
                    f"Settable: {', '.join(settable)}."
                )
            if not np.isfinite(arr).all():
                raise BadProperty(f"{name}: {key} must be finite, got {arr[~np.isfinite(arr)][0]}.")
            if key == "delay":
                steps = self.grid.check_delays(arr)
                self.check_delay_in_range(steps, arr)
                out[key] = steps
            else:
                p = model.params[key]
                if p.ge is not None and arr.min(initial=np.inf) < p.ge:
                    raise BadProperty(f"{name}: {key} must be >= {p.ge:g}, got {arr.min()}.")
                out[key] = arr
        plugin = SYNAPSE_PLUGINS.get(implementation)
        if plugin is not None and hasattr(plugin, "check_updates"):
            plugin.check_updates(name, out, table, rows)
        return out

    def store_connection_updates(
        self, implementation: str, rows: np.ndarray, checked: dict[str, np.ndarray]
    ) -> None:
        """Write validated per-connection values."""
        table = self.tables[implementation]
        codes = table.codes
        for key, arr in checked.items():
            column = table.cols[key]
            table.assign(key, rows, arr)
            if table.cols[key] is not column:
                self.args = None  # a new array (a shared column made per row): rebuild
        if table.codes is not codes:
            self.args = None  # the coded columns were given one value per row: rebuild
        if "delay" in checked:
            if len(rows):  # as NEST, the extrema only widen (a high-water mark)
                steps = np.asarray(checked["delay"], np.int64)
                self._update_delay_extrema(steps, self.grid.steps_to_ms(steps))
            self.structure_dirty = True

    def has_outgoing(self, gid: int) -> bool:
        """True if any connection has ``gid`` as source."""
        for table in self.tables.values():
            merged = gid + 1 < len(table.ptr) and table.ptr[gid + 1] > table.ptr[gid]
            if merged or any(np.any(b["source"] == gid) for b in table.pending):
                return True
        return False

    def num_connections(self) -> int:
        """Number of connections of every synapse type."""
        return sum(len(t) for t in self.tables.values())

    # ================================================================ prepare / run
    def prepare(self) -> None:
        """Build connection indices, buffers and derived constants (NEST ``Prepare``)."""
        self._refuse_if_inconsistent()
        if self.prepared:
            raise KernelStateError("Prepare() called twice; call Cleanup() first.")
        if self.structure_dirty:
            self._build_structure()
            self.args = None
        self.n_nodes_placed = self.n_nodes
        self._restart_stale_loggers()
        self._preparing = True  # the derived constants of this Prepare (NEST's pre_run_hook)
        self.prepared = True
        try:
            if self.args is None or any(impl.dirty or impl.deferred
                                        for impl in self.kinds.values()):
                self._build_args()
        except BaseException:
            self.prepared = False  # as NEST: a failing pre_run_hook leaves it unprepared
            raise
        finally:
            self._preparing = False
        # as NEST, a recording backend that fails to open its files leaves the kernel
        # prepared (Cleanup() ends it)
        self._open_ascii_files()

    def _ascii_recorders(self) -> Iterator[tuple[int, int]]:
        """(kind, local index) of every spike recorder and multimeter that records to ascii."""
        for kind in (kinds.SPIKE_RECORDER, kinds.MULTIMETER):
            impl = self.kinds[kind]
            for i in range(impl.n):
                if impl.lists["record_to"][i] == "ascii":
                    yield kind, i

    def _open_ascii_files(self) -> None:
        """As NEST when an ascii recorder's file is opened (its first Prepare): refuse a file
        that exists unless ``overwrite_files``."""
        for kind, i in self._ascii_recorders():
            path = self.ascii_filename(kind, i)
            if path in self._ascii_opened:
                continue
            if os.path.exists(path) and not self.overwrite_files:
                raise KernelException(
                    f"The file '{path}' already exists and overwriting files is disabled. "
                    "To overwrite files, set the kernel property overwrite_files to true. "
                    "To change the name or location of the file, change the kernel "
                    "properties data_path or data_prefix, or the device property label.")
            self._ascii_opened.add(path)

    @with_small_pages
    def _build_structure(self) -> None:
        for table in self.tables.values():
            table.finalize(self.n_nodes)
        md = self.min_delay_steps or 1
        mx = self.max_delay_steps or 1
        ring = md + mx
        self.ks[scheduler.K_MIN_DELAY] = md
        if ring != self.ring_len:
            if self.simulated and self.ring_len:
                raise KernelException("internal: ring length changed after simulation start")
            self.ring_len = ring
            self.buffers = {}
        self.ks[scheduler.K_RING] = ring
        shapes = [("vt", (ring, self.kinds[kinds.VOLUME_TRANSMITTER].n), np.int64)]
        n_neurons = 0
        for impl in self._neuron_kinds():
            shapes.append((impl.kind, (ring, impl.buffer_channels, impl.n), impl.buffer_dtype))
            n_neurons += impl.n
        for name, shape, dtype in shapes:
            old = self.buffers.get(name)
            new = np.zeros(shape, dtype)
            if old is not None:
                new[..., : old.shape[-1]] = old  # nodes are the last axis
            self.buffers[name] = new
        reg_cap = max(1, n_neurons * md)
        if self.register is None or len(self.register.gid) < reg_cap:
            old = self.register
            self.register = scheduler.Register(
                np.zeros(reg_cap, np.int64), np.zeros(reg_cap, np.int64),
                np.zeros(reg_cap, np.int64),
            )
            if old is not None:
                n_reg = int(self.ks[scheduler.K_N_REG])
                for a, b in zip(self.register, old, strict=True):
                    a[:n_reg] = b[:n_reg]
        static = self.tables["static"]
        tgt = static.cols["target"]
        # the loop reads a target's kind and local index from these per node (int16/int32:
        # fewer bytes in the caches than the int64 columns)
        self.kind_of = self.node_kind.astype(np.int16)
        self.local_of = self.node_local.astype(np.int32)
        rec = np.flatnonzero(self.kind_of[tgt] == kinds.SPIKE_RECORDER)
        rec_src = static.sources_of(rec)
        from_neuron = self.node_kind[rec_src] >= kinds.FIRST_NEURON_KIND
        rec, rec_src = rec[from_neuron], rec_src[from_neuron]
        self.rec_links = self._recorder_links(rec_src, self.local_of[tgt[rec]])
        mm_rows = self._rows_from(static, (kinds.MULTIMETER,))
        if len(mm_rows):  # a multimeter recording nothing takes no samples (as in NEST)
            record_from = self.kinds[kinds.MULTIMETER].lists["record_from"]
            records = np.array([len(names) > 0 for names in record_from], dtype=bool)
            mm_rows = mm_rows[records[self.node_local[static.sources_of(mm_rows)]]]
        self.mm_targets = _csr_local(self.node_local[static.sources_of(mm_rows)],
                                     tgt[mm_rows].astype(np.int64),
                                     self.kinds[kinds.MULTIMETER].n)
        self._build_train_streams(static)
        self._build_plastic_structure(ring, md)
        self.ks[scheduler.K_TICS_PER_STEP] = self.grid.tics_per_step
        self.structure_dirty = False
        for impl in self.kinds.values():
            impl.dirty = True

    def _features(self) -> dict[str, bool]:
        """What the network uses, for the assembled loop (``assemble.FEATURES``)."""
        device_rows = self._rows_from(self.tables["static"],
                                      tuple(k for k in self.kinds if kinds.sends_spikes(k)))
        targets = self.tables["static"].cols["target"][device_rows]
        to_recorders = self.kind_of[targets] == kinds.SPIKE_RECORDER
        archives = any(plugin.ARCHIVES_POST for plugin in self._synapse_plugins_in_use())
        dopamine = len(self.tables["dopa"].conn_id) > 0 or self.kinds[
            kinds.VOLUME_TRANSMITTER].n > 0
        return {"DOPAMINE": dopamine, "PLASTIC": archives or dopamine,
                "WEIGHT_RECORDERS": self.kinds[kinds.WEIGHT_RECORDER].n > 0,
                "MULTIMETERS": self.kinds[kinds.MULTIMETER].n > 0,
                "DEVICES_TO_RECORDERS": bool(to_recorders.any()),
                "THREADS": self.local_num_threads > 1,
                "STATIC_CODES": self.tables["static"].codes is not None}

    def _rows_from(self, table: ConnectionTable, source_kinds: tuple[int, ...]) -> np.ndarray:
        """The rows (ascending) of ``table`` whose source is a node of one of these kinds."""
        gids = np.flatnonzero(np.isin(self.node_kind[:len(table.ptr) - 1], source_kinds))
        return _ranges(table.ptr, gids)

    def _synapse_plugins_in_use(self) -> list[Any]:
        """The synapse plug-ins that have connections, in registration order (their place
        in the loop's ``plastic`` tuple)."""
        return [plugin for kind, plugin in SYNAPSE_PLUGINS.items()
                if kind in self.tables and len(self.tables[kind].conn_id)]

    def _neuron_kinds(self) -> list[NeuronKind]:
        """The neuron kinds of this kernel in kind order (empty ones included)."""
        return self._neurons

    def _recorder_links(self, src: np.ndarray, rec: np.ndarray) -> scheduler.RecorderLinks:
        """The spike recorders of every neuron (see ``scheduler.RecorderLinks``)."""
        return scheduler.RecorderLinks(*_csr(src, rec, self.n_nodes))

    def _build_plastic_structure(self, ring: int, md: int) -> None:
        """Spike histories of plastic targets, incoming-plastic index, dopamine lists.

        ``plastic_in.table`` is the place of the connection's plug-in in the loop's
        ``plastic`` tuple, or -1 for stdp_dopamine_synapse."""
        dopa = self.tables["dopa"]
        n = self.n_nodes
        old = self.history
        cap = old.t.shape[1]
        hist = archiving.empty_history(n, cap)
        m = len(old.count)
        for new_arr, old_arr in zip(hist, old, strict=True):
            new_arr[:m] = old_arr[:m]
        archived = [(code, self.tables[plugin.KIND]) for code, plugin in
                    enumerate(self._synapse_plugins_in_use()) if plugin.ARCHIVES_POST]
        archived.append((-1, dopa))
        ptr, table, rows = incoming_index([(code, t.cols["target"]) for code, t in archived],
                                          n + 1)
        np.logical_or(hist.archiving, ptr[1:] > ptr[:-1], out=hist.archiving)
        self.history = hist
        self.plastic_in = scheduler.PlasticIn(ptr, table, rows)
        vtk = self.kinds[kinds.VOLUME_TRANSMITTER]
        cap_dopa = int(vtk.cols["deliver_interval"].max(initial=1)) * md + 2
        dopa_t = np.zeros((vtk.n, cap_dopa))
        dopa_m = np.zeros((vtk.n, cap_dopa))
        dopa_count = np.ones(vtk.n, np.int64)
        if self.dopa_lists is not None:
            ot, om, oc = self.dopa_lists
            k = min(ot.shape[1], cap_dopa)
            dopa_t[: len(oc), :k] = ot[:, :k]
            dopa_m[: len(oc), :k] = om[:, :k]
            dopa_count[: len(oc)] = oc
        self.dopa_lists = (dopa_t, dopa_m, dopa_count)

    def _plugin_common(self, plugin: Any) -> np.ndarray:
        """Per synapse model id, the numbers a plug-in reads from its common properties
        (``common_row``; zero rows for other models)."""
        if not plugin.COMMON:
            return np.zeros((len(self.synapse_models), 0))
        rows = {m.synapse_id: plugin.common_row(m.common) for m in self.synapse_models.values()
                if m.implementation == plugin.KIND}
        width = len(next(iter(rows.values())))
        out = np.zeros((len(self.synapse_models), width))
        for sid, row in rows.items():
            out[sid] = row
        return out

    def _synapse_model_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per synapse model id: dopamine common properties, transmitter and recorder index."""
        n = len(self.synapse_models)
        common = np.zeros((n, 8))
        vt_of = np.full(n, -1, np.int64)
        wr_of = np.full(n, -1, np.int64)
        keys = list(stdp_dopamine_synapse.COMMON)
        for m in self.synapse_models.values():
            wr = m.common.get("weight_recorder")
            if wr is not None:
                wr_of[m.synapse_id] = self.node_local[int(np.atleast_1d(np.asarray(wr))[0])]
            if m.implementation == "dopa":
                common[m.synapse_id] = [m.common[k] for k in keys]
                vt = m.common.get("volume_transmitter")
                if vt is not None:
                    vt_of[m.synapse_id] = self.node_local[int(np.atleast_1d(np.asarray(vt))[0])]
        return common, vt_of, wr_of

    def _build_train_streams(self, static: ConnectionTable) -> None:
        """List each train generator kind's connections to neurons and to spike recorders
        (by generator, in table order) with their streams; keep the stream state (draw
        counter, the model's state) of connections that existed before."""
        old = [streams for pair in self.train_streams.values() for streams in pair]
        old_ids = np.concatenate([o.ids for o in old] or [np.zeros(0, np.int64)])
        old_counters = np.concatenate([o.counters for o in old] or [np.zeros(0, np.uint64)])
        old_state = np.concatenate([o.state for o in old] or [np.zeros(0, np.int64)])
        sorter = np.argsort(old_ids)
        self.train_streams = {}
        for kind in self.kinds:
            if not kinds.is_train_generator(kind):
                continue
            rows = self._rows_from(static, (kind,))
            owner = self.node_local[static.sources_of(rows)]
            order = np.argsort(owner, kind="stable")
            rows, owner = rows[order], owner[order]
            target_kind = self.node_kind[static.cols["target"][rows]]
            pair = []
            for take in (kinds.is_neuron(target_kind), target_kind == kinds.SPIKE_RECORDER):
                ids = static.conn_id[rows[take]].astype(np.int64)
                counters = np.zeros(len(ids), np.uint64)
                state = np.full(len(ids), -1, np.int64)
                if len(old_ids):
                    pos = sorter[np.clip(np.searchsorted(old_ids, ids, sorter=sorter), 0,
                                         len(old_ids) - 1)]
                    known = old_ids[pos] == ids
                    counters[known] = old_counters[pos[known]]
                    state[known] = old_state[pos[known]]
                pair.append(TrainStreams(rows[take], owner[take], ids,
                                         connection_keys(self.rng_seed, ids), counters, state))
            self.train_streams[kind] = (pair[0], pair[1])

    def _derived(self, kind: int) -> dict[str, np.ndarray]:
        """Derived constants of a kind: made anew if dirty, refreshed in place if stale."""
        impl = self.kinds[kind]
        cache = self._derived_cache
        if impl.dirty or kind not in cache or (self._preparing and impl.deferred):
            fresh = impl.derive(self.grid.resolution, self.grid)
            impl.deferred = False
            if self.prepared and not self._preparing and kind in cache and impl.prepare_derived:
                # NEST makes these in pre_run_hook: a change between Run calls of one
                # Prepare takes effect at the next Prepare
                fresh.update({key: cache[kind][key] for key in impl.prepare_derived})
                impl.deferred = True
            cache[kind] = fresh
            impl.dirty = False
        elif impl.stale:
            impl.refresh(self.grid.resolution, cache[kind])
        impl.stale = False
        return cache[kind]

    _derived_cache: dict[int, dict[str, np.ndarray]]
    _preparing = False
    _arg_parts: dict[Any, Any]

    def _build_args(self) -> None:
        """Assemble the compiled loop's arguments; after Prepare only the parts of node kinds
        whose parameters changed are rebuilt (this keeps closed-loop runs cheap)."""
        full = self.args is None
        if full:
            self._derived_cache = {}
            self._arg_parts = {}
        dirty = {kind for kind, impl in self.kinds.items()
                 if impl.dirty or impl.stale or full or (self._preparing and impl.deferred)}
        parts = self._arg_parts
        used = []
        for impl in self._neuron_kinds():
            if not impl.n:  # not in the loop; Create makes it dirty again
                impl.dirty = impl.stale = impl.deferred = False
                continue
            used.append(impl)
            if impl.kind in dirty:
                impl.parts = self.local_num_threads
                parts[impl.kind] = impl.kernel_arrays(self._derived(impl.kind),
                                                      self.buffers[impl.kind])
        generators = []  # the spike generators in use
        trains = []  # the train generators in use
        currents = []  # the current generators in use
        for kind, impl in sorted(self.kinds.items()):
            if kinds.is_spike_generator(kind):
                in_use = generators
            elif kinds.is_train_generator(kind):
                in_use = trains
            elif kinds.is_current_generator(kind):
                in_use = currents
            else:
                continue
            if not impl.n:  # not in the loop (as the neuron kinds above)
                impl.dirty = impl.stale = impl.deferred = False
                continue
            in_use.append(impl)
            if kind in dirty:
                derived = self._derived(kind)
                parts[kind] = impl.kernel_arrays(derived)
                if in_use is trains:
                    self._restart_streams(kind, derived)
        for kind, build in ((kinds.SPIKE_RECORDER, self._spike_recorder_args),
                            (kinds.MULTIMETER, self._multimeter_args)):
            if kind in dirty:
                parts[kind] = build()
        if dirty & {kinds.VOLUME_TRANSMITTER, kinds.WEIGHT_RECORDER} or any(
                kinds.is_neuron(kind) for kind in dirty):
            parts["synapses"] = self._synapse_args()
        vt, conns, plastic, dopa, wr, hist = parts["synapses"]
        if self.local_num_threads > 1:
            _check_distinct_array_types([parts[impl.kind] for impl in used], plastic)
        self._loop = assemble.loop_module([type(impl) for impl in used],
                                          [type(impl) for impl in generators],
                                          [type(impl) for impl in trains],
                                          [type(impl) for impl in currents],
                                          self._synapse_plugins_in_use(), self._features())
        self.args = (tuple(parts[impl.kind] for impl in used),
                     tuple(parts[impl.kind] for impl in trains),
                     tuple(self.train_streams[impl.kind][0] for impl in trains),
                     tuple(self.train_streams[impl.kind][1] for impl in trains),
                     tuple(parts[impl.kind] for impl in generators),
                     tuple(parts[impl.kind] for impl in currents), parts[kinds.SPIKE_RECORDER],
                     parts[kinds.MULTIMETER], vt, conns, plastic, dopa, wr, hist, self.plastic_in,
                     self.rec_links, self.register)

    def _restart_streams(self, kind: int, derived: dict[str, np.ndarray]) -> None:
        """Reset the stream state of the connections of the generators the model names
        (``TrainGeneratorKind.restarted``: e.g. gaps drawn for a rate that changed)."""
        restarted = self.kinds[kind].restarted(derived)
        if restarted is not None and restarted.any():
            for streams in self.train_streams[kind]:
                streams.state[restarted[streams.owner]] = -1

    def _spike_recorder_args(self) -> scheduler.RecorderArrays:
        d = self._derived(kinds.SPIKE_RECORDER)
        return scheduler.RecorderArrays(d["t_min"], d["t_max"],
                                        self.kinds[kinds.SPIKE_RECORDER].cols["n_events"])

    def _multimeter_args(self) -> scheduler.MultimeterArrays:
        d = self._derived(kinds.MULTIMETER)
        return scheduler.MultimeterArrays(d["interval"], d["offset"], d["skip"], d["t_min"],
                                          d["t_max"], self.mm_targets[0], self.mm_targets[1])

    def _synapse_args(self) -> tuple[Any, ...]:
        """Connection tables, volume transmitters, weight recorders and spike histories."""
        k = self.kinds
        self._derived(kinds.VOLUME_TRANSMITTER)
        common, vt_of, wr_of = self._synapse_model_arrays()
        vtk = k[kinds.VOLUME_TRANSMITTER]
        dopa_t, dopa_m, dopa_count = self.dopa_lists
        dt = self.tables["dopa"]
        # rows of each transmitter, sorted by target so that rows sharing their decay
        # factors follow each other (see stdp_dopamine_synapse.trigger_all)
        vt_rows = np.flatnonzero(vt_of[dt.cols["synapse_id"]] >= 0)
        vt_rows = vt_rows[np.argsort(dt.cols["target"][vt_rows], kind="stable")]
        vt_ptr, vt_rows = _csr_local(vt_of[dt.cols["synapse_id"][vt_rows]], vt_rows, vtk.n)
        vt = scheduler.VtArrays(vtk.gids, vtk.cols["deliver_interval"], self.buffers["vt"],
                                dopa_t, dopa_m, dopa_count, vt_ptr, vt_rows)
        d = self._derived(kinds.WEIGHT_RECORDER)
        wr = scheduler.WrArrays(wr_of, d["t_min"], d["t_max"], d["sender_ok"], d["target_ok"])
        st = self.tables["static"]
        codes = st.codes if st.codes is not None else np.zeros(0, np.uint16)
        conns = scheduler.StaticConns(st.ptr, st.cols["target"], codes, st.cols["weight"],
                                      st.cols["delay"], st.cols["receptor"],
                                      st.cols["synapse_id"], self.kind_of, self.local_of)
        plastic = tuple(plugin.conn_arrays(self.tables[plugin.KIND],
                                           self._plugin_common(plugin))
                        for plugin in self._synapse_plugins_in_use())
        c = dt.cols
        dopa = scheduler.DopaConns(dt.ptr, c["target"], c["weight"], c["delay"], c["receptor"],
                                   c["synapse_id"], c["c"], c["n"], c["Kplus"],
                                   c["t_last_update"], c["dopa_index"], common, vt_of,
                                   *stdp_dopamine_synapse.new_memo(len(common)))
        hist = self.history
        tau_minus = hist.tau_minus
        for impl in self._neuron_kinds():
            tau_minus[impl.gids] = impl.cols["tau_minus"]
        return vt, conns, plastic, dopa, wr, hist

    def run(self, t_ms: float, progress: Callable[[int, int], None] | None = None) -> None:
        """Advance by ``t_ms`` (NEST ``Run``); Prepare must have been called.

        ``progress(done, total)`` (steps), if given, is called after each hundredth of the
        run; the run is then advanced in those slices, which gives the same result.
        """
        self._refuse_if_inconsistent()
        if not self.prepared:
            raise KernelStateError("Run() called without Prepare(); use Simulate() or RunManager.")
        n_steps = self.steps_of_run(t_ms)
        if n_steps == 0:
            return
        # parameters may have changed since prepare (e.g. rates in a closed loop)
        self._start_multimeters()
        if self.args is None or any(impl.dirty for impl in self.kinds.values()):
            self._build_args()
        else:
            for kind, impl in self.kinds.items():
                if impl.stale:  # only refresh_keys changed (e.g. rates): the model updates
                    derived = self._derived(kind)  # the arrays the arguments already hold
                    if kinds.is_train_generator(kind):
                        self._restart_streams(kind, derived)
        self.simulated = True
        self.ks[scheduler.K_SPIKES] = 0
        self.ks[scheduler.K_THREADS] = self.local_num_threads
        if self.local_num_threads > 1:  # Numba's workers for the loop's parallel parts
            choose_threading_layer()
            numba.set_num_threads(min(self.local_num_threads, numba.config.NUMBA_NUM_THREADS))
        start = int(self.ks[scheduler.K_STEP])
        end = start + n_steps
        slice_steps = n_steps if progress is None else max(1, -(-n_steps // 100))
        while (step := int(self.ks[scheduler.K_STEP])) < end:
            self.events = self._compiled_run()(
                self.ks, self.grid.ms_per_tic, self.node_kind, self.node_local, *self.args,
                self.events, min(slice_steps, end - step),
            )
            if self.ks[scheduler.K_HIST_FULL]:
                self._grow_history()
                continue
            if int(self.ks[scheduler.K_STEP]) == step:  # a guard: the loop always advances
                raise KernelException(f"the run loop stopped at step {step} of {end}")
            if progress is not None:
                progress(int(self.ks[scheduler.K_STEP]) - start, n_steps)
        self._check_finite()

    def _compiled_run(self) -> Any:
        """The assembled loop's ``run`` compiled for the current argument types.

        Calling the compiled entry point skips Numba's per-call type dispatch (about 25 us
        for the ~110 arrays of the arguments, more than a whole closed-loop step of the
        network). The entry is looked up again (one ordinary dispatched call) whenever the
        arguments are rebuilt, so it always matches their types; if no exact overload is
        found the dispatcher is used.
        """
        cached = self._run_entry
        if cached is not None and cached[0] is self.args:
            return cached[1]
        args = (self.ks, self.grid.ms_per_tic, self.node_kind, self.node_local, *self.args,
                self.events, 0)
        run = self._loop.run
        self.events = run(*args)  # compiles (or loads) this signature; advances no step
        overloads = run.overloads
        if len(overloads) == 1:  # the one just used: no need to type the ~110 arrays
            compiled = next(iter(overloads.values()))
        else:
            compiled = overloads.get(tuple(numba.typeof(a) for a in args))
        entry = compiled.entry_point if compiled is not None else run
        self._run_entry = (self.args, entry)
        return entry

    def _grow_history(self) -> None:
        """Double the per-node capacity of the spike histories and rebuild the arguments."""
        old = self.history
        cap = old.t.shape[1]
        new = archiving.empty_history(len(old.count) - 1, 2 * cap)
        for name in ("archiving", "tau_minus", "last_spike", "k_minus", "count", "before_last"):
            getattr(new, name)[:] = getattr(old, name)
        for name in ("t", "k", "m"):
            getattr(new, name)[:, :cap] = getattr(old, name)
        self.history = new
        self.ks[scheduler.K_HIST_FULL] = 0
        self.args = None  # every part that refers to the history must see the new arrays
        self._build_args()

    def steps_of_run(self, t_ms: float) -> int:
        """Validate a simulation time and convert it to steps."""
        if isinstance(t_ms, bool) or not isinstance(t_ms, (int, float, np.integer, np.floating)):
            raise BadParameter(f"Simulate: t must be a number of ms, got {t_ms!r}.")
        t_ms = float(t_ms)
        if not math.isfinite(t_ms) or t_ms < 0:
            raise BadParameter(f"Simulate: t must be finite and >= 0 ms, got {t_ms}.")
        tics = self.grid.ms_to_tics(t_ms)
        if tics % self.grid.tics_per_step:
            raise BadParameter(
                f"The simulation time must be a multiple of the simulation resolution "
                f"(got {t_ms} ms, resolution {self.grid.resolution} ms)."
            )
        return tics // self.grid.tics_per_step

    def _restart_stale_loggers(self) -> None:
        """NEST's data logger of a neuron restarts at Prepare when the neuron was frozen over
        the step of its next sample before the current slice began: samples it took but had
        not yet handed to the multimeter (the last, unfinished slice) are lost then."""
        neurons = self._neuron_kinds()
        mm = self.kinds[kinds.MULTIMETER]
        if not mm.n or not any((impl.cols["frozen_at"] >= 0).any() for impl in neurons):
            return
        origin = self.current_step // int(self.ks[scheduler.K_MIN_DELAY]) * int(
            self.ks[scheduler.K_MIN_DELAY])
        drop = []
        ptr, tgt = self.mm_targets
        intervals, offsets = mm.sampling_steps(self.grid)
        for g in range(mm.n):
            interval, offset = int(intervals[g]), int(offsets[g])
            for t in tgt[ptr[g]:ptr[g + 1]]:
                kind = int(self.node_kind[t])
                if not kinds.is_neuron(kind):
                    continue
                since = int(self.kinds[kind].cols["frozen_at"][self.node_local[t]])
                if since < 0:
                    continue
                # the first sample step (stamp - 1) at or after the freeze
                first = since + (-(since + 1 - offset)) % interval
                if first < origin:
                    drop.append((g, int(t)))
        if drop:
            recs, senders, stamps, _ = self._sample_rows()
            pending = stamps > self.ks[scheduler.K_MM_VISIBLE]
            lost = np.zeros(len(recs), bool)
            for g, t in drop:
                lost |= pending & (recs == g) & (senders == t)
            self._keep_sample_rows(~lost)
        for impl in neurons:  # thawed: it takes samples again from now
            impl.cols["frozen_at"][~impl.cols["frozen"]] = -1

    def _start_multimeters(self) -> None:
        """Note the step at which connected multimeters first run (NEST starts a data
        logger at the first update after its connection; see ``Multimeter.derive``)."""
        mm = self.kinds[kinds.MULTIMETER]
        if not mm.n:
            return
        connected = np.diff(self.mm_targets[0]) > 0
        fresh = connected & (mm.cols["first_run_step"] < 0)
        if fresh.any():
            mm.cols["first_run_step"][fresh] = int(self.ks[scheduler.K_STEP])
            mm.dirty = True

    def cleanup(self) -> None:
        """End a run phase (NEST ``Cleanup``): write ascii recorder files."""
        if not self.prepared:
            raise KernelStateError("Cleanup() called without Prepare().")
        self.prepared = False
        self._write_ascii()

    def _refuse_if_inconsistent(self) -> None:
        if self.inconsistent:
            raise KernelException(
                f"the kernel is in an inconsistent state after an earlier error ("
                f"{self.inconsistent}); call ResetKernel() before simulating again.")

    def _check_finite(self) -> None:
        for impl in self._neuron_kinds():
            if not impl.n:
                continue
            bad = impl.non_finite()
            if not len(bad):
                continue
            ids = impl.gids[bad][:10].tolist()
            self.inconsistent = f"{impl.nest_name} node(s) {ids} numerically unstable"
            raise NumericalInstability(
                f"{impl.nest_name}: numerically unstable state (non-finite, or beyond the "
                f"model's stability bounds) after the run at t = "
                f"{self.biological_time} ms in node(s) {ids}; check the parameters and "
                "input of these neurons."
            )

    # ================================================================ recorder data
    def _spike_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = int(self.ks[scheduler.K_N_SR])
        ev = self.events
        return ev.sr_rec[:n], ev.sr_sender[:n], ev.sr_stamp[:n]

    def _sample_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = int(self.ks[scheduler.K_N_MM])
        ev = self.events
        width = int(self.ks[scheduler.K_MM_WIDTH])
        vals = ev.mm_vals[: n * width]
        return ev.mm_rec[:n], ev.mm_sender[:n], ev.mm_stamp[:n], vals.reshape(n, width)

    def _weight_rows(self) -> tuple[list[np.ndarray], np.ndarray]:
        n = int(self.ks[scheduler.K_N_WR])
        ev = self.events
        cols = [c[:n] for c in (ev.wr_rec, ev.wr_sender, ev.wr_target, ev.wr_stamp,
                                ev.wr_receptor, ev.wr_port)]
        return cols, ev.wr_weight[:n]

    def recorder_events(self, kind: int, i: int) -> dict[str, np.ndarray]:
        """``events`` dict of recorder ``i`` (local index) of ``kind``; with
        ``time_in_steps`` also NEST's ``offsets`` (ms before the step's end; 0 on the grid)."""
        events = self._recorder_events(kind, i)
        if self.kinds[kind].cols["time_in_steps"][i]:
            events["offsets"] = np.zeros(len(events["times"]))
        return events

    def _recorder_events(self, kind: int, i: int) -> dict[str, np.ndarray]:
        impl = self.kinds[kind]
        in_steps = bool(impl.cols["time_in_steps"][i])
        if kind == kinds.WEIGHT_RECORDER:
            (recs, senders, targets, stamps, receptors, ports), weights = self._weight_rows()
            mask = recs == i
            return {"senders": senders[mask].copy(), "targets": targets[mask].copy(),
                    "times": self._times(stamps[mask], in_steps),
                    "weights": weights[mask].copy(), "receptors": receptors[mask].copy(),
                    "ports": ports[mask].copy()}
        if kind == kinds.SPIKE_RECORDER:
            recs, senders, stamps = self._spike_rows()
            mask = recs == i
            return {"senders": senders[mask].copy(),
                    "times": self._times(stamps[mask], in_steps)}
        recs, senders, stamps, vals = self._sample_rows()
        mask = (recs == i) & (stamps <= self.ks[scheduler.K_MM_VISIBLE])
        senders, stamps, vals = senders[mask].copy(), stamps[mask], vals[mask]
        out: dict[str, np.ndarray] = {"senders": senders, "times": self._times(stamps, in_steps)}
        sender_kind = self.node_kind[senders] if len(senders) else np.zeros(0, np.int64)
        for name in impl.lists["record_from"][i]:
            col = np.full(len(senders), np.nan)
            for kk in np.unique(sender_kind):
                rec = KIND_CLASSES[int(kk)].recordables
                if name in rec:
                    sel = sender_kind == kk
                    col[sel] = vals[sel, rec.index(name)]
            out[name] = col
        return out

    def n_events(self, kind: int, idx: np.ndarray) -> list[int]:
        """Number of events each recorder of ``idx`` (local indices of ``kind``) holds."""
        if kind == kinds.SPIKE_RECORDER:
            return self.kinds[kind].cols["n_events"][idx].tolist()
        if kind == kinds.WEIGHT_RECORDER:
            recs = self._weight_rows()[0][0]
            return [int(np.count_nonzero(recs == i)) for i in idx]
        recs, _, stamps, _ = self._sample_rows()
        visible = stamps <= self.ks[scheduler.K_MM_VISIBLE]
        return [int(np.count_nonzero((recs == i) & visible)) for i in idx]

    def _times(self, stamps: np.ndarray, in_steps: bool) -> np.ndarray:
        if in_steps:
            return stamps.copy()
        return stamps * self.grid.tics_per_step * self.grid.ms_per_tic

    def clear_events(self, kind: int, idx: np.ndarray) -> None:
        """Drop the recorded events of recorders ``idx`` (``n_events = 0``)."""
        cleared = np.zeros(self.kinds[kind].n, bool)
        cleared[idx] = True
        if kind == kinds.SPIKE_RECORDER:
            if cleared.all():  # every row goes
                self.ks[scheduler.K_N_SR] = 0
            else:
                recs, senders, stamps = self._spike_rows()
                keep = ~cleared[recs]
                m = int(keep.sum())
                for col in (recs, senders, stamps):
                    col[:m] = col[keep]
                self.ks[scheduler.K_N_SR] = m
            self.kinds[kind].cols["n_events"][idx] = 0
        elif kind == kinds.WEIGHT_RECORDER:
            cols, weights = self._weight_rows()
            keep = ~cleared[cols[0]]
            m = int(keep.sum())
            for col in (*cols, weights):
                col[:m] = col[keep]
            self.ks[scheduler.K_N_WR] = m
        else:
            recs, _, stamps, _ = self._sample_rows()
            visible = stamps <= self.ks[scheduler.K_MM_VISIBLE]
            self._keep_sample_rows(~(cleared[recs] & visible))

    def _keep_sample_rows(self, keep: np.ndarray) -> None:
        """Keep only the multimeter rows where ``keep`` is True (in order)."""
        recs, senders, stamps, vals = self._sample_rows()
        m = int(keep.sum())
        for col in (recs, senders, stamps):
            col[:m] = col[keep]
        vals[:m] = vals[keep]
        self.ks[scheduler.K_N_MM] = m

    def vp_of(self, gids: Any) -> Any:
        """NEST's virtual process of node ids (round robin; one process, so also the thread).
        """
        return gids % self.local_num_threads

    def is_device(self, gids: np.ndarray) -> np.ndarray:
        """True for nodes that NEST replicates on every thread (all but the neurons)."""
        return self.node_kind[gids] < kinds.FIRST_NEURON_KIND

    def thread_of(self, gids: np.ndarray) -> np.ndarray:
        """The thread whose copy of a node ``get()`` reports: ``vp_of`` for neurons, 0 for
        devices (NEST keeps one copy of a device per thread and reads the first)."""
        return np.where(self.is_device(gids), 0, self.vp_of(gids))

    def thread_local_ids(self, gids: np.ndarray) -> np.ndarray:
        """NEST's ``thread_local_id``: position of a node among the nodes of its thread
        (``thread_of``; devices are on every thread), in id order; -1 for nodes created
        after the last ``Connect`` or ``Prepare``."""
        gids = np.asarray(gids, np.int64)
        placed = np.arange(1, self.n_nodes_placed + 1)
        device = self.is_device(placed)
        threads = self.thread_of(gids)
        out = np.full(len(gids), -1, np.int64)
        for t in np.unique(threads):
            here = (threads == t) & (gids <= self.n_nodes_placed)
            position = np.cumsum(device | (self.vp_of(placed) == t)) - 1
            out[here] = position[gids[here] - 1]
        return out

    def last_spike_times(self, gids: np.ndarray) -> np.ndarray:
        """Time (ms) of the last spike of neurons ``gids``, -1 if none (NEST's ``t_spike``)."""
        last = self.history.last_spike
        gids = np.asarray(gids, np.int64)
        inside = gids < len(last)
        return np.where(inside, last[np.where(inside, gids, 0)], -1.0)

    def ascii_filename(self, kind: int, i: int) -> str:
        """NEST's file of an ascii recorder: ``data_path/data_prefix`` + label (or model) +
        ``-<id>-<vp>.<file_extension>``, the id and vp zero-padded to the digits of the
        network size and of the number of virtual processes."""
        impl = self.kinds[kind]
        label = impl.lists["label"][i] or impl.model_names[i]
        gid = int(impl.gids[i])
        name = (f"{self.data_prefix}{label}-{gid:0{len(str(max(self.n_nodes, 1)))}d}-"
                f"{self.vp_of(gid):0{len(str(self.local_num_threads))}d}."
                f"{impl.lists['file_extension'][i]}")
        return os.path.join(self.data_path, name) if self.data_path else name

    def _write_ascii(self) -> None:
        """Write every ascii recorder's file in NEST's format (RecordingBackendASCII 2)."""
        for kind, i in self._ascii_recorders():
            from spikesim import __version__

            impl = self.kinds[kind]
            events = self._recorder_events(kind, i)  # the offset column is time_offset
            in_steps = bool(impl.cols["time_in_steps"][i])
            digits = int(impl.cols["precision"][i])
            values = [k for k in events if k not in ("senders", "times")]
            times = (["time_step", "time_offset"] if in_steps else ["time_ms"])
            lines = [f"# NEST version: 3.10.0 (written by spikesim {__version__})",
                     "# RecordingBackendASCII version: 2",
                     "\t".join(["sender", *times, *values])]
            columns = [[str(int(s)) for s in events["senders"]]]
            if in_steps:
                columns += [[str(int(t)) for t in events["times"]],
                            [f"{0.0:.{digits}f}"] * len(events["times"])]
            else:
                columns.append([f"{t:.{digits}f}" for t in events["times"]])
            columns += [[f"{v:.{digits}f}" for v in events[k]] for k in values]
            lines += ["\t".join(row) for row in zip(*columns, strict=True)]
            with open(self.ascii_filename(kind, i), "w") as fh:
                fh.write("\n".join(lines) + "\n")


#: the opening of NEST's message for a connection between models that cannot be connected
_NOT_POSSIBLE = "Creation of connection is not possible because: "


def values_equal(a: Any, b: Any) -> bool:
    """True if two parameter values are equal (numbers, lists, arrays; never raises)."""
    try:
        return bool(np.array_equal(np.asarray(a, dtype=object), np.asarray(b, dtype=object)))
    except (TypeError, ValueError):
        return False


def _select(value: Any, sel: np.ndarray, n: int) -> Any:
    """Per-node values of the nodes ``sel`` (value unchanged if it is not per node)."""
    if len(sel) == n or not isinstance(value, (list, tuple, np.ndarray)) or len(value) != n:
        return value
    return [value[i] for i in sel]


def _plugin_table(plugin: Any) -> ConnectionTable:
    """The empty connection table of a synapse plug-in (its ``READ_ONLY`` columns, if it
    names any, are stored once while every row has the same value)."""
    return ConnectionTable(plugin.COLUMNS, read_only=tuple(getattr(plugin, "READ_ONLY", ())))


def _ranges(ptr: np.ndarray, gids: np.ndarray) -> np.ndarray:
    """The rows ``ptr[g] … ptr[g+1]-1`` of every node ``g`` in ``gids``, one after the other."""
    lengths = ptr[gids + 1] - ptr[gids]
    starts = np.repeat(ptr[gids] - (np.cumsum(lengths) - lengths), lengths)
    return starts + np.arange(int(lengths.sum()), dtype=np.int64)


def _check_distinct_array_types(neurons: list[Any], plastic: tuple[Any, ...]) -> None:
    """Numba's parallel loops tell named tuples apart by class name only (two models whose
    kernel arrays share a name would read each other's fields): refuse that with threads."""
    seen: dict[str, Any] = {}
    for arrays in [*neurons, *plastic]:
        cls = type(arrays)
        other = seen.setdefault(cls.__name__, cls)
        if other is not cls:
            raise BadProperty(
                f"local_num_threads > 1 needs distinct class names for the kernel arrays of "
                f"the models in use: {other.__module__}.{cls.__name__} and "
                f"{cls.__module__}.{cls.__name__}; rename one (allowed: any unique name).")


def _csr(src: np.ndarray, payload: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(src, kind="stable")
    counts = np.bincount(src, minlength=n_nodes + 1)[: n_nodes + 1] if len(src) else np.zeros(
        n_nodes + 1, np.int64)
    ptr = np.zeros(n_nodes + 2, np.int64)
    np.cumsum(counts, out=ptr[1:])
    return ptr, payload[order].astype(np.int64)


def _sample_width() -> int:
    """Values per multimeter row: the most recordables of any registered model."""
    return max(len(cls.recordables) for cls in KIND_CLASSES.values())


def _csr_local(owner: np.ndarray, payload: np.ndarray,
               n_owner: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(owner, kind="stable")
    counts = np.bincount(owner, minlength=n_owner)[:n_owner] if len(owner) else np.zeros(
        n_owner, np.int64)
    ptr = np.zeros(n_owner + 1, np.int64)
    np.cumsum(counts, out=ptr[1:])
    return ptr, payload[order].astype(np.int64)


__all__ = ["STEPS_INF", "Kernel"]
