"""Shared machinery of node models: per-node column storage and transactional get/set.

Each node kind (``iaf_psc_alpha``, ``poisson_generator``, ...) has one implementation class
deriving from :class:`NodeKind`. It keeps every parameter and state variable of all nodes of
that kind in one array per name (struct of arrays) that the compiled kernel reads directly.
Model variants made by ``CopyModel`` share the implementation and differ only in defaults.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from spikesim.errors import (
    BadProperty,
    DimensionMismatch,
    UnaccessedDictionaryEntry,
    did_you_mean,
)
from spikesim.params import Param, param

_DTYPES = {"float": np.float64, "int": np.int64, "bool": np.bool_}


class NodeKind:
    """Storage and semantics of one node implementation (all nodes of that kind).

    Subclasses declare ``nest_name``, ``kind``, ``element_type``, ``params`` (user-visible
    parameters and state, NEST names) and may override :meth:`_store_values`,
    :meth:`_read` and :meth:`check` for translated storage (e.g. potentials relative to E_L).
    """

    nest_name: ClassVar[str]
    kind: ClassVar[int]
    element_type: ClassVar[str]
    params: ClassVar[dict[str, Param]]
    recordables: ClassVar[tuple[str, ...]] = ()
    #: columns the kernel needs besides the user parameters (name -> (dtype, initial value))
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {}
    #: user keys stored in translated form by the subclass (no column of their own)
    translated: ClassVar[frozenset[str]] = frozenset()
    #: per-node int64 arrays the subclass derives from its parameters (e.g. spike times as
    #: stamps), kept in ``self.lists`` beside them; a new node's starts empty
    stamp_lists: ClassVar[tuple[str, ...]] = ()
    #: float64 columns kept side by side in one (n, k) matrix ``self.packed`` (row = node),
    #: so the kernel touches one array; ``cols[name]`` are strided views into it
    packed_columns: ClassVar[tuple[str, ...]] = ()
    #: keys whose change needs no new derived constants (e.g. ``n_events``)
    runtime_keys: ClassVar[frozenset[str]] = frozenset()
    #: keys whose change needs only an update of the derived constants in place
    #: (:meth:`refresh`, called by ``Kernel.run``; e.g. poisson_generator's rate); a change of
    #: any other key makes the kind ``dirty``
    refresh_keys: ClassVar[frozenset[str]] = frozenset()
    #: derived constants NEST makes at Prepare (``pre_run_hook``, device ``calibrate``): a
    #: parameter change between Run calls reaches them only at the next Prepare
    prepare_derived: ClassVar[tuple[str, ...]] = ()
    #: built-in defaults not checked at Create (NEST copies its prototype unchecked)
    unchecked_defaults: ClassVar[tuple[str, ...]] = ()

    #: the owning kernel and its time grid (set by the kernel)
    kernel: Any = None
    grid: Any = None
    #: only ``refresh_keys`` changed since the derived constants were made or refreshed
    stale: bool = False
    #: ``prepare_derived`` constants wait for the next Prepare (changed between Run calls)
    deferred: bool = False

    def __init__(self) -> None:
        self.n = 0
        #: ranges of nodes the loop updates at once (its thread count; set before
        #: kernel_arrays, which makes per-thread scratch space for that many)
        self.parts = 1
        #: the kernel's time (steps) while nodes are created or set (the engine sets it)
        self.now_step = 0
        self.gids = np.zeros(0, dtype=np.int64)
        self.model_names: list[str] = []
        self.cols: dict[str, np.ndarray] = {}
        self.lists: dict[str, list[Any]] = {}
        for name, p in self.params.items():
            if name in self.translated:
                continue
            if p.kind in _DTYPES:
                self.cols[name] = np.zeros(0, dtype=_DTYPES[p.kind])
            else:
                self.lists[name] = []
        for name in self.stamp_lists:
            self.lists[name] = []
        for name, (dtype, _) in self.internal.items():
            self.cols[name] = np.zeros(0, dtype=dtype)
        self.packed = np.zeros((0, len(self.packed_columns)))
        self._repack()
        #: the derived constants must be made anew (:meth:`derive`)
        self.dirty = True

    def _repack(self) -> None:
        """Copy the packed columns into a fresh matrix and point ``cols`` at its columns."""
        if not self.packed_columns:
            return
        n = len(self.cols[self.packed_columns[0]])
        packed = np.empty((n, len(self.packed_columns)))
        for j, name in enumerate(self.packed_columns):
            packed[:, j] = self.cols[name]
            self.cols[name] = packed[:, j]
        self.packed = packed

    # ------------------------------------------------------------------ validation
    def unknown_key_error(self, key: str, model: str) -> UnaccessedDictionaryEntry:
        """Return the error for a key that names no parameter of this model (NEST's
        ``UnaccessedDictionaryEntry``)."""
        choices = [k for k, p in self.params.items() if not p.readonly]
        return UnaccessedDictionaryEntry(
            f"Unaccessed elements in params: {model} has no parameter '{key}'."
            f"{did_you_mean(key, choices)} Settable parameters: {', '.join(sorted(choices))}."
        )

    def convert_updates(
        self, updates: Mapping[str, Any], n: int, model: str
    ) -> dict[str, Any]:
        """Validate keys and convert values to per-node arrays/lists of length ``n``.

        Raises before anything changes: unknown or read-only keys, wrong types, bounds.
        """
        out: dict[str, Any] = {}
        for key, value in updates.items():
            p = self.params.get(key)
            if p is None and key == "frozen":
                self._refuse_freezing(value, model)
                continue
            if p is None:
                raise self.unknown_key_error(key, model)
            if p.readonly:
                raise BadProperty(f"{model}: {key} is read-only and cannot be set.")
            out[key] = self._per_node(p, key, value, n, model)
        return out

    def _per_node(self, p: Param, key: str, value: Any, n: int, model: str) -> Any:
        list_kind = p.kind not in _DTYPES
        per_node = False
        if p.kind == "str":
            per_node = isinstance(value, (list, tuple)) and len(value) == n
        elif list_kind:
            per_node = (
                isinstance(value, (list, tuple))
                and len(value) == n
                and n > 0
                and all(isinstance(v, (list, tuple, np.ndarray)) for v in value)
            )
        elif isinstance(value, (list, tuple, np.ndarray)):
            if len(value) != n:
                raise DimensionMismatch(
                    f"{model}: {key} was given {len(value)} values for {n} nodes; "
                    "give one value or one per node."
                )
            per_node = True
        if list_kind:
            vals = value if per_node else [value] * n
            return [p.convert(model, key, v) for v in vals]
        if per_node:
            arr = np.asarray(value)
            if arr.dtype.kind in "fiub" and p.kind == "float":
                arr = arr.astype(np.float64)
                if not _numbers_in_bounds(arr, p):
                    if np.isnan(arr).any():
                        p.convert(model, key, float("nan"))  # raises the scalar's message
                    if p.gt is not None and not np.all(arr > p.gt):
                        bad = arr[~(arr > p.gt)][0]
                        p.convert(model, key, float(bad))
                    if p.ge is not None and not np.all(arr >= p.ge):
                        bad = arr[~(arr >= p.ge)][0]
                        p.convert(model, key, float(bad))
                return arr
            return np.array([p.convert(model, key, v) for v in value], dtype=_DTYPES[p.kind])
        return np.full(n, p.convert(model, key, value), dtype=_DTYPES[p.kind])

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Cross-parameter rules on the values a set would produce (override per model)."""

    def _refuse_freezing(self, value: Any, model: str) -> None:
        """``frozen`` of a kind that cannot be frozen (the devices): only False is accepted.
        NEST refuses it for multimeters; spikesim freezes neurons only."""
        values = value if isinstance(value, (list, tuple, np.ndarray)) else [value]
        for v in values:
            Param(False, kind="bool").convert(model, "frozen", v)
            if v:
                raise BadProperty(f"{model} cannot be frozen (frozen = True); spikesim "
                                  "freezes neurons only (allowed here: False).")

    # ------------------------------------------------------------------ storage
    def create(self, gids: np.ndarray, model: str, values: dict[str, Any]) -> np.ndarray:
        """Append ``len(gids)`` nodes with converted ``values`` (defaults filled in)."""
        n = len(gids)
        start = self.n
        idx = np.arange(start, start + n)
        for name, col in self.cols.items():
            fill = self.internal[name][1] if name in self.internal else self.params[name].default
            self.cols[name] = np.concatenate([col, np.full(n, fill, dtype=col.dtype)])
        for name, lst in self.lists.items():
            if name in self.stamp_lists:
                lst.extend(np.zeros(0, np.int64) for _ in range(n))
            elif name in self.params:
                lst.extend(self.params[name].convert(model, name, self.params[name].default)
                           for _ in range(n))
        self._repack()
        self.gids = np.concatenate([self.gids, np.asarray(gids, dtype=np.int64)])
        self.model_names.extend([model] * n)
        self.n += n
        try:
            self.set(idx, values, model, creating=True)
        except Exception:
            self.truncate(start)
            raise
        return idx

    def truncate(self, n: int) -> None:
        """Drop nodes from local index ``n`` on (undo of a failed create)."""
        for name in self.cols:
            self.cols[name] = self.cols[name][:n]
        self._repack()
        for name in self.lists:
            del self.lists[name][n:]
        self.gids = self.gids[:n]
        del self.model_names[n:]
        self.n = n

    def set(
        self, idx: np.ndarray, updates: dict[str, Any], model: str, creating: bool = False
    ) -> None:
        """Transactional set: all values are checked before any is stored."""
        self.commit(idx, self.validate(idx, updates, model), creating)

    def validate(self, idx: np.ndarray, updates: dict[str, Any], model: str) -> dict[str, Any]:
        """Convert and check ``updates`` for nodes ``idx``; nothing is stored."""
        new = self.convert_updates(updates, len(idx), model)
        self.check(idx, new, model)
        return new

    def commit(self, idx: np.ndarray, new: dict[str, Any], creating: bool = False) -> None:
        """Store values returned by :meth:`validate`."""
        self._store_values(idx, new, creating)
        changed = set(new) - self.runtime_keys
        if creating or changed - self.refresh_keys:
            self.dirty = True
        elif changed:
            self.stale = True

    def refresh(self, h: float, derived: dict[str, np.ndarray]) -> None:
        """Update ``derived`` (made by ``derive``) in place after a change of only
        ``refresh_keys``; kinds with such keys override it."""
        raise NotImplementedError(f"{self.nest_name} has no refresh_keys")

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        for key, value in new.items():
            if key in self.cols:
                self.cols[key][idx] = value
            else:
                lst = self.lists[key]
                for i, v in zip(idx, value, strict=True):
                    lst[i] = v

    def current(self, idx: np.ndarray, key: str, new: dict[str, Any]) -> np.ndarray:
        """Value of ``key`` after a pending update ``new`` (for cross-field checks)."""
        if key in new:
            return np.asarray(new[key])
        return self.read(idx, key)

    def read(self, idx: np.ndarray, key: str) -> Any:
        """Return the user-visible values of ``key`` for local indices ``idx``."""
        if key in self.cols:
            return self.cols[key][idx].copy()
        lst = self.lists[key]
        return [lst[i] for i in idx]

    def keys(self, idx: np.ndarray | None = None) -> list[str]:
        """All keys ``get()`` reports for nodes ``idx`` of this kind (default: any node)."""
        return list(self.params)


#: what NEST's ``ArchivingNode`` gives every neuron model, and ``frozen``
NEURON_PARAMS: dict[str, Param] = {
    "tau_minus": param(20.0, "ms", "Time constant of the post-synaptic STDP trace", gt=0.0),
    "tau_minus_triplet": param(110.0, "ms", "Time constant of the triplet STDP trace "
                               "(NEST's stdp_triplet_synapse; no spikesim synapse reads it)",
                               gt=0.0),
    "t_spike": param(-1.0, "ms", "Time of the last spike (-1: none yet)", readonly=True),
    "frozen": param(False, "", "A frozen neuron is not updated: its state stays, it neither "
                    "spikes nor is sampled, and input arriving meanwhile waits in its buffer",
                    kind="bool"),
}


#: the membrane parameters and defaults NEST's current-based iaf models share
#: (iaf_psc_alpha, iaf_psc_exp, iaf_psc_delta)
IAF_MEMBRANE_PARAMS: dict[str, Param] = {
    "E_L": param(-70.0, "mV", "Resting membrane potential"),
    "C_m": param(250.0, "pF", "Membrane capacitance", gt=0.0),
    "tau_m": param(10.0, "ms", "Membrane time constant", gt=0.0),
    "t_ref": param(2.0, "ms", "Duration of the refractory period", ge=0.0),
    "V_th": param(-55.0, "mV", "Spike threshold"),
    "V_reset": param(-70.0, "mV", "Reset potential"),
    "I_e": param(0.0, "pA", "Constant input current"),
}


class SpikeGeneratorKind(NodeKind):
    """A spike generator (NEST's ``spike_generator`` and its kin): the plug-in contract of
    the devices that send one spike train to all their targets.

    One file: a subclass with ``nest_name``, ``params`` (with the activity window
    ``origin``/``start``/``stop``) and :meth:`kernel_arrays`, and, in the same module, the
    Numba kernel the loop calls (``spikesim/kernel/README.md``):

    * ``next_spike(a, g, cursor, first, last) -> (cursor, stamp, mult, factor)``: the next
      spike of generator ``g`` after ``cursor`` with a stamp in ``first+1 … last`` (spikes
      due at or before ``first`` are dropped): its stamp, multiplicity (≥ 1) and weight
      factor, with the cursor to continue from; stamp 0 when there is none up to ``last``
      (the cursor then says where to go on from). The cursor is the model's own int64
      (``a.cursor[g]``, which the model resets when its spikes change); the loop walks each
      stretch of steps once to the neurons and once more, from the same cursor, to spike
      recorders, and keeps the cursor of the walk to the neurons. The train must not depend
      on how a run is split into stretches. The loop sends only spikes within the window
      ``t_min < stamp ≤ t_max``; each target gets weight × factor × mult at stamp + delay.
    """

    element_type = "stimulator"

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> Any:
        """The named tuple the kernel reads: at least ``gid`` (node ids), ``t_min`` and
        ``t_max`` (the activity window in steps, ``derived``) and ``cursor`` (int64, one per
        generator, written by the loop), of a class name no other model's kernel arrays
        use."""
        raise NotImplementedError


class TrainGeneratorKind(NodeKind):
    """A generator that sends each target a train of its own (NEST's ``poisson_generator``
    and its kin): the plug-in contract of the devices whose targets' trains are drawn
    independently, each connection from its own random stream.

    One file: a subclass with ``nest_name``, ``params`` (with the activity window
    ``origin``/``start``/``stop``), :meth:`kernel_arrays` and :meth:`restarted`, and, in the
    same module, the Numba kernels the loop calls (``spikesim/kernel/README.md``):

    * ``draw(a, g, streams, q, lo, hi, steps, mults) -> n``: the events of connection ``q``
      of generator ``g`` in update steps ``lo … hi-1`` (within the window, at most one
      slice): their steps and multiplicities (≥ 1) into ``steps[:n]``, ``mults[:n]`` in
      step order. ``streams`` holds every connection's stream: ``keys`` and ``counters``
      (uint64, for :func:`spikesim.kernel.rng.uniform` and the draws built on it) and
      ``state`` (int64, the model's own, -1 for a new connection or after
      :meth:`restarted`). A connection's train must not depend on how a run is split into
      stretches, on the order of the connections or on the thread that draws it. Each
      event reaches the target as weight × mult at step + 1 + delay;
    * ``prepare(a)``, optional (``prepares = True``): called at the start of every run
      before the first draw (e.g. tables made from the parameters).
    """

    element_type = "stimulator"
    #: the module defines the kernel ``prepare(a)``
    prepares: ClassVar[bool] = False

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> Any:
        """The named tuple the kernels read: at least ``gid`` (node ids), ``t_min`` and
        ``t_max`` (the activity window in steps, ``derived``), of a class name no other
        model's kernel arrays use."""
        raise NotImplementedError

    def restarted(self, derived: dict[str, np.ndarray]) -> np.ndarray | None:
        """Called with the derived constants before each run they are used for: a bool per
        generator whose targets' stream ``state`` must be reset to -1 (e.g. a gap drawn
        for a rate that changed), or None for none."""
        return None


class CurrentGeneratorKind(NodeKind):
    """A current generator (NEST's ``dc_generator`` and its kin): the plug-in contract of
    the devices that send a current to their targets in every active step.

    One file: a subclass with ``nest_name``, ``params`` (with the activity window
    ``origin``/``start``/``stop``), ``recordables`` and :meth:`kernel_arrays`, and, in the
    same module, the Numba kernels the loop calls (``spikesim/kernel/README.md``):

    * ``current(a, g, step) -> float``: the current (pA) generator ``g`` sends during update
      step ``step`` (called for the active steps only, t_min < step+2 ≤ t_max; a function of
      the parameters and the step, so that any split of a run gives the same currents); each
      target gets it times its connection's weight, read at step + delay;
    * ``sample(a, g, stamp, out) -> bool`` if the model has ``recordables``: their values at
      ``stamp`` into ``out`` (False: nothing logged).
    """

    element_type = "stimulator"

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> Any:
        """The named tuple the kernels read: at least ``gid`` (node ids), ``t_min`` and
        ``t_max`` (the activity window in steps, ``derived``), of a class name no other
        model's kernel arrays use."""
        raise NotImplementedError


class NeuronKind(NodeKind):
    """A neuron model: NEST's neuron keys (``NEURON_PARAMS``; ``t_spike`` read from the
    kernel's spike history) and the plug-in contract of the compiled loop.

    A neuron model is one file: a subclass that declares the class attributes below and
    :meth:`kernel_arrays`, and, in the same module, the Numba kernels the loop calls
    (``spikesim/kernel/README.md``, "Neuron models as plug-ins"):

    * ``update(a, slot, lo, hi, part, out_gid, out_mult, n_out) -> int``: advance the
      neurons ``lo … hi-1`` of the model by one step reading ring-buffer ``slot`` (with
      threads, thread ``part`` of ``parts`` takes one such range; scratch space must be one
      per part), append node id and multiplicity of each spike from ``n_out`` on (one entry
      per neuron and step; several spikes of one neuron in a step are one entry with that
      multiplicity), return the new count (``a``: :meth:`kernel_arrays`);
    * ``receive_spike(a, slot, li, weight, mult, receptor)``: add a spike event of total
      weight ``weight`` (weight × multiplicity) and multiplicity ``mult`` to neuron ``li``;
    * ``receive_current(a, slot, li, current, receptor)`` if :attr:`receives_current`;
    * ``sample(a, li, out) -> bool`` if the model has ``recordables``: write them in that
      order into ``out``, return False when the neuron logs nothing (frozen).
    """

    element_type = "neuron"
    #: receptor types a spike may target (NEST's ``receptor_type``)
    receptor_types: ClassVar[tuple[int, ...]] = (0,)
    #: whether current generators may target the model, and on which receptors
    receives_current: ClassVar[bool] = False
    current_receptor_types: ClassVar[tuple[int, ...]] = (0,)
    #: rows of the input ring buffer per neuron; the buffer is (ring, channels, n)
    buffer_channels: ClassVar[int] = 1
    buffer_dtype: ClassVar[Any] = np.float64
    #: state columns that must stay finite; checked after every run
    finite_columns: ClassVar[tuple[str, ...]] = ()
    #: columns every neuron kind has besides its own ``internal`` ones
    neuron_internal: ClassVar[dict[str, tuple[Any, Any]]] = {
        "frozen_at": (np.int64, -1),  # step at which it was frozen (-1: not since Prepare)
    }

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.internal = {**cls.neuron_internal, **cls.internal}

    def kernel_arrays(self, derived: dict[str, np.ndarray], buf: np.ndarray) -> tuple[Any, ...]:
        """The arrays the model's kernels read: a named tuple whose fields include ``gid``,
        ``frozen`` and ``buf`` (the ring buffer, (ring, :attr:`buffer_channels`, n))."""
        raise NotImplementedError(f"{self.nest_name} does not define kernel_arrays")

    def non_finite(self) -> np.ndarray:
        """Local indices of neurons whose :attr:`finite_columns` hold a nan or an inf."""
        if not self.finite_columns or all(np.isfinite(self.cols[name]).all()
                                          for name in self.finite_columns):
            return _NONE
        bad = np.zeros(self.n, bool)
        for name in self.finite_columns:
            bad |= ~np.isfinite(self.cols[name])
        return np.flatnonzero(bad)

    def read(self, idx: np.ndarray, key: str) -> Any:
        """``t_spike`` from the kernel, everything else stored."""
        if key == "t_spike":
            return self.kernel.last_spike_times(self.gids[idx])
        return super().read(idx, key)

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        """Note the step at which a neuron is frozen (``frozen_at``: the kernel's
        multimeters need it, see ``Kernel._restart_stale_loggers``)."""
        if "frozen" in new and not creating:
            newly = np.asarray(new["frozen"], bool) & ~self.cols["frozen"][idx]
            self.cols["frozen_at"][idx[newly]] = self.kernel.current_step
        super()._store_values(idx, new, creating)


_NONE = np.zeros(0, np.int64)


class RelativePotentials:
    """Mixin of a neuron kind that stores potentials relative to E_L, as NEST's iaf models:
    ``relative`` maps each user key (absolute mV) to its column (relative to E_L). Changing
    E_L keeps the absolute values of the keys not given in the same call."""

    relative: ClassVar[dict[str, str]] = {}
    cols: dict[str, np.ndarray]

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        e_l_old = self.cols["E_L"][idx].copy()
        super()._store_values(  # type: ignore[misc]
            idx, {k: v for k, v in new.items() if k not in self.relative}, creating)
        e_l = self.cols["E_L"][idx]
        for key, name in self.relative.items():
            col = self.cols[name]
            if key in new:
                col[idx] = new[key] - e_l
            elif not creating:
                col[idx] -= e_l - e_l_old

    def read(self, idx: np.ndarray, key: str) -> Any:
        """User values: potentials are reported absolute (relative + E_L)."""
        if key in self.relative:
            return self.cols[self.relative[key]][idx] + self.cols["E_L"][idx]
        return super().read(idx, key)  # type: ignore[misc]


def check_reset_below_threshold(kind: NodeKind, idx: np.ndarray, new: dict[str, Any],
                                model: str) -> None:
    """NEST's rule of the integrate-and-fire models: V_reset < V_th after the update."""
    v_th = np.broadcast_to(kind.current(idx, "V_th", new), idx.shape)
    v_reset = np.broadcast_to(kind.current(idx, "V_reset", new), idx.shape)
    bad = ~(v_reset < v_th)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise BadProperty(f"{model}: V_reset ({float(v_reset[i])} mV) must be smaller than "
                          f"V_th ({float(v_th[i])} mV).")


def _numbers_in_bounds(arr: np.ndarray, p: Param) -> bool:
    """True if no value is nan and all satisfy the bounds of ``p`` (one pass per bound)."""
    if p.gt is None and p.ge is None:
        return not np.isnan(arr).any()
    ok = arr > p.gt if p.gt is not None else arr >= p.ge
    if p.gt is not None and p.ge is not None:
        ok &= arr >= p.ge
    return bool(ok.all())  # a comparison with nan is False


def per_distinct(fn: Callable[..., Any], *columns: np.ndarray) -> np.ndarray:
    """``fn(*row)`` for every node's row of ``columns`` (equal length, per node), computed
    once per distinct row (equal bits): a network's neurons mostly share their parameters,
    and derived constants made in Python per node would cost seconds at 10⁵ nodes. Returns
    an array with one entry (or one row, if ``fn`` returns a tuple) per node."""
    stacked = np.ascontiguousarray(np.stack([np.asarray(c, np.float64) for c in columns],
                                            axis=1))
    keys = stacked.view(np.dtype((np.void, 8 * len(columns)))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    values = np.array([fn(*map(float, stacked[i])) for i in first])
    return values[inverse.reshape(-1)]
