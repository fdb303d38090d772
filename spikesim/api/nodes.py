"""``Create`` and ``NodeCollection`` (PyNEST ``hl_api_nodes`` / ``hl_api_types``)."""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import numpy as np

from spikesim.api import random as sprandom
from spikesim.api.models import node_model_id
from spikesim.api.output import check_output, pandas_frame, to_json
from spikesim.api.state import kernel
from spikesim.errors import (
    BadParameter,
    BadProperty,
    KernelException,
    UnknownNode,
    UnknownParameter,
    did_you_mean,
)
from spikesim.kernel import kinds
from spikesim.kernel.engine import NodeGroup, values_equal

_COMMON_KEYS = ("global_id", "model", "model_id", "element_type", "local", "thread", "vp",
                "frozen", "node_uses_wfr", "thread_local_id")


def Create(
    model: str, n: int = 1, params: dict[str, Any] | Sequence[dict[str, Any]] | None = None,
    positions: Any = None,
) -> NodeCollection:
    """Create ``n`` nodes of ``model``; ``params`` is a dict (scalars, per-node lists or
    ``spikesim.random`` parameters) or a list of ``n`` dicts.

    Raises
    ------
    UnknownModelName
        For an unknown model (with a spelling hint).
    UnknownParameter, BadProperty
        For unknown keys or values out of range; nothing is created then.
    """
    if isinstance(n, dict):  # Create(model, params), as PyNEST takes it
        if params is not None or positions is not None:
            raise ValueError("A parameter dictionary can be passed as second argument only "
                             "if Create() is called with two arguments.")
        n, params = 1, n
    if positions is not None:
        raise BadParameter("Create: spatial positions are not supported by spikesim.")
    if isinstance(params, (list, tuple)):
        if len(params) != n:
            raise BadParameter(f"Create: got {len(params)} parameter dicts for n = {n} nodes.")
        keys = sorted({k for d in params for k in d})
        model_entry = kernel.node_model(model)
        merged = {k: [d.get(k, model_entry.defaults.get(k)) for d in params] for k in keys}
        params = merged
    values = {k: sprandom.evaluate(v, kernel.construction_generator, n)
              for k, v in (params or {}).items()}
    gids = kernel.create(model, n, values)
    return NodeCollection(gids)


def GetNodes(properties: dict[str, Any] | None = None, local_only: bool = False
             ) -> NodeCollection:
    """All nodes whose status has every value in ``properties`` (PyNEST's ``GetNodes``);
    a node without one of the keys does not match. ``local_only`` changes nothing: spikesim
    runs in one process."""
    everything = NodeCollection._of_ids(np.arange(1, kernel.n_nodes + 1))
    if not properties or not len(everything):
        return everything
    keep = np.ones(len(everything), bool)
    for group in everything._groups():
        impl = kernel.kinds[group.kind]
        known = {*impl.keys(group.idx), *_COMMON_KEYS}
        for key, wanted in properties.items():
            if key not in known:
                keep[group.sel] = False
                continue
            values = _kind_values(group, key)
            keep[group.sel] &= np.array([values_equal(v, wanted) for v in values], bool)
    return NodeCollection._of_ids(everything._gids[keep])


def PrintNodes() -> None:
    """Print the id ranges of consecutive nodes of one model (PyNEST's ``PrintNodes``)."""
    rows: list[tuple[str, str]] = []
    first = 1
    for gid in range(1, kernel.n_nodes + 1):
        model = kernel.model_name_of(gid)
        if gid == kernel.n_nodes or kernel.model_name_of(gid + 1) != model:
            rows.append((f"{first} .. {gid}" if gid > first else f"{first}", model))
            first = gid + 1
    width = max((len(r) for r, _ in rows), default=0)
    print("\n".join(f"{r:<{width}} {model}" for r, model in rows))


class NodeCollection:
    """An ordered set of node ids with PyNEST's indexing, ``get`` and ``set``."""

    __slots__ = ("_gids", "_layout")

    def __init__(self, gids: Iterable[int] | np.ndarray | None = None) -> None:
        if gids is not None and not isinstance(gids, (np.ndarray, Sequence)):
            gids = list(gids)  # a generator, as PyNEST takes it
        arr = np.asarray([] if gids is None else gids, dtype=np.int64).ravel()
        if arr.size:  # NEST's checks, in its order
            missing = (arr < 1) | (arr > kernel.n_nodes)
            if missing.any():
                raise UnknownNode(f"Node with id {arr[missing][0]} does not exist.")
        if arr.size > 1:
            step = np.diff(arr)
            if (step == 0).any():
                raise BadProperty("All node IDs in a NodeCollection have to be unique")
            if (step < 0).any():
                raise BadProperty("Indices must be sorted in ascending order")
        object.__setattr__(self, "_gids", arr)
        object.__setattr__(self, "_layout", None)

    @classmethod
    def _of_ids(cls, gids: Sequence[int] | np.ndarray) -> NodeCollection:
        """A collection of ids known to be valid, unchecked: parts and joins of existing
        collections, and collections of a snapshot being restored (before its nodes exist
        in the current kernel)."""
        nodes = object.__new__(cls)
        object.__setattr__(nodes, "_gids", np.asarray(gids, dtype=np.int64).ravel())
        object.__setattr__(nodes, "_layout", None)
        return nodes

    def __copy__(self) -> NodeCollection:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> NodeCollection:
        return self  # immutable

    def __reduce__(self) -> tuple[Any, ...]:
        return (NodeCollection, (self._gids.tolist(),))

    # ---------------------------------------------------------------- sequence protocol
    @property
    def global_id(self) -> int | tuple[int, ...]:
        """Node id (single node) or tuple of ids."""
        return self._scalar_or_tuple(self._gids.tolist())

    @property
    def spatial(self) -> None:
        """Spatial metadata: None, spikesim has no spatial networks (PyNEST's attribute)."""
        return None

    def tolist(self) -> list[int]:
        """Node ids as a list."""
        return self._gids.tolist()

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self._gids.astype(dtype) if dtype else self._gids.copy()

    def __len__(self) -> int:
        return len(self._gids)

    def _to_array(self, selection: str = "all") -> dict[Any, list[int]]:
        """PyNEST's debugging helper: the node ids, all (``"all"``), of this process
        (``"rank"``) or per thread (``"thread"``, NEST's ``vp = id % threads``)."""
        ids = self.tolist()
        if selection == "all":
            return {"All": ids}
        if selection == "rank":
            return {"Rank 0": ids}
        if selection == "thread":
            return {t: [g for g in ids if kernel.vp_of(g) == t]
                    for t in range(kernel.local_num_threads)}
        raise BadParameter(f"_to_array: selection must be 'all', 'rank' or 'thread', got "
                           f"{selection!r}.")

    def __iter__(self) -> Iterator[NodeCollection]:
        for g in self._gids:
            yield NodeCollection._of_ids([g])

    def __getitem__(self, key: Any) -> NodeCollection:
        if isinstance(key, (int, np.integer)):
            if not -len(self) <= key < len(self):
                raise IndexError(f"index {key} out of range for a NodeCollection of {len(self)}")
            return NodeCollection._of_ids([self._gids[key]])
        if isinstance(key, slice):
            if key.step is not None and key.step < 1:
                raise IndexError("NodeCollection slices need a positive step")
            n = len(self)
            if key.start is not None and not -n <= key.start < n:
                raise IndexError(
                    f"slice start value outside of the NodeCollection (start {key.start}, "
                    f"size {n})"
                )
            if key.stop is not None and not -n <= key.stop <= n:
                raise IndexError(
                    f"slice stop value outside of the NodeCollection (stop {key.stop}, "
                    f"size {n})"
                )
            return NodeCollection._of_ids(self._gids[key])
        return NodeCollection(self._gids[self._positions(key)])  # NEST: sorted, else BadProperty

    def _positions(self, key: Any) -> np.ndarray:
        """Positions selected by a list or array of indices or of bools, with PyNEST's
        errors: TypeError for mixed, nested or non-integer indices, IndexError for indices
        out of range or a bool mask of the wrong length, ValueError for repeated indices."""
        if isinstance(key, (list, tuple)):
            kinds_ = {bool if isinstance(k, (bool, np.bool_)) else int
                      if isinstance(k, (int, np.integer)) else None for k in key}
            if None in kinds_ or len(kinds_) > 1:
                raise TypeError("NodeCollection index lists must hold only ints or only "
                                f"bools, got {key!r}")
        arr = np.asarray(key)
        if arr.size == 0:
            return np.zeros(0, np.int64)
        if arr.dtype.kind not in "iub":
            raise TypeError(f"NodeCollection indices must be int, slice or list of int, got "
                            f"{key!r}")
        if arr.ndim != 1:
            raise TypeError(f"NodeCollection indices must be one-dimensional, got {arr.ndim} "
                            "dimensions")
        if arr.dtype == bool:
            if len(arr) != len(self):
                raise IndexError(f"a bool index must have one entry per node ({len(self)}), "
                                 f"got {len(arr)}")
            return np.flatnonzero(arr)
        if ((arr < -len(self)) | (arr >= len(self))).any():
            raise IndexError(f"index out of range for a NodeCollection of {len(self)}: {key!r}")
        if len(np.unique(arr % len(self))) != len(arr):
            raise ValueError("NodeCollection index list must not contain duplicates")
        return arr

    def __contains__(self, item: Any) -> bool:
        if isinstance(item, NodeCollection):
            return bool(np.all(np.isin(item._gids, self._gids)))
        return bool(np.isin(int(item), self._gids))

    def __add__(self, other: NodeCollection | int) -> NodeCollection:
        """Join two collections; ``+ 0`` (and so ``sum`` of collections) gives the same one."""
        if not isinstance(other, NodeCollection):
            if isinstance(other, numbers.Number) and not isinstance(other, bool) and other == 0:
                return self
            raise TypeError(
                f"Cannot add object of type '{type(other).__name__}' to 'NodeCollection'"
            )
        if np.intersect1d(self._gids, other._gids).size:
            raise BadProperty("NodeCollections to join must not overlap.")
        return NodeCollection._of_ids(np.sort(np.concatenate([self._gids, other._gids])))

    def __radd__(self, other: int) -> NodeCollection:
        return self + other

    def __eq__(self, other: object) -> bool:
        return isinstance(other, NodeCollection) and np.array_equal(self._gids, other._gids)

    def __hash__(self) -> int:
        return hash(self._gids.tobytes())

    def index(self, gid: int) -> int:
        """Position of node id ``gid``."""
        hits = np.flatnonzero(self._gids == gid)
        if not hits.size:
            raise ValueError(f"node {gid} is not in this NodeCollection")
        return int(hits[0])

    def __repr__(self) -> str:
        if not len(self):
            return "NodeCollection(<empty>)"
        models = sorted({kernel.model_name_of(int(g)) for g in self._gids[:1000]})
        return (f"NodeCollection(metadata=None, model={','.join(models)}, size={len(self)}, "
                f"first={self._gids[0]}, last={self._gids[-1]})")

    # ---------------------------------------------------------------- get / set
    def _scalar_or_tuple(self, values: list[Any]) -> Any:
        return values[0] if len(values) == 1 else tuple(values)

    def _groups(self) -> list[NodeGroup]:
        """The nodes split by kind (``kernel.node_groups``), cached until the kernel's node
        ids change meaning (reset, load)."""
        layout = self._layout
        token = kernel.layout_token
        if layout is None or layout[0] is not token:
            layout = (token, kernel.node_groups(self._gids))
            object.__setattr__(self, "_layout", layout)
        return layout[1]

    def _values(self, key: str) -> list[Any]:
        """Per-node values of ``key``."""
        groups = self._groups()
        if len(groups) == 1:
            return _kind_values(groups[0], key)
        out: list[Any] = [None] * len(self)
        unknown: list[UnknownParameter] = []
        for group in groups:
            try:
                values = _kind_values(group, key)
            except UnknownParameter as exc:  # None for these nodes, as in NEST
                unknown.append(exc)
                continue
            for j, v in zip(group.sel.tolist(), values, strict=True):
                out[j] = v
        if len(unknown) == len(groups):
            raise unknown[0]
        return out

    @staticmethod
    def _common(impl: Any, i: int, key: str) -> Any:
        gid = int(impl.gids[i])
        if key == "global_id":
            return gid
        if key == "model":
            return impl.model_names[i]
        if key == "model_id":
            return node_model_id(impl.model_names[i])
        return {"element_type": impl.element_type, "local": True, "frozen": False,
                "node_uses_wfr": False}[key]

    def get(self, *keys: Any, output: str = "") -> Any:
        """PyNEST ``get``: no key → dict of everything; one key → value (tuple for several
        nodes); a list of keys → dict; ``get("events", "times")`` → nested value.
        ``output="json"`` gives it as a JSON string, ``output="pandas"`` as a DataFrame
        indexed by node id."""
        check_output(output)
        result = self._get(*keys)
        if output == "json":
            return to_json(result)
        if output == "pandas":
            single = keys[-1] if keys and isinstance(keys[-1], str) else None
            return pandas_frame(result, self.get("global_id"), single, len(self))
        return result

    def _get(self, *keys: Any) -> Any:
        if not len(self):
            raise KernelException("get() on an empty NodeCollection")
        if not keys:
            names: list[str] = []
            for group in self._groups():
                impl = kernel.kinds[group.kind]
                names += [k for k in [*impl.keys(group.idx), *_COMMON_KEYS, "recordables"]
                          if k not in names and (k != "recordables" or impl.recordables)]
            return {k: self._scalar_or_tuple(self._values(k)) for k in sorted(names)}
        if len(keys) >= 2 and isinstance(keys[0], str) and isinstance(keys[-1], (str, list)):
            # PyNEST's hierarchical addressing: the first key is the path, the last the
            # name(s) inside it (keys in between are ignored, as there)
            outer = self._values(keys[0])
            if isinstance(keys[-1], str):
                return self._scalar_or_tuple([v[keys[-1]] for v in outer])
            return {k: self._scalar_or_tuple([v[k] for v in outer]) for k in keys[-1]}
        if len(keys) == 1 and isinstance(keys[0], str):
            return self._scalar_or_tuple(self._values(keys[0]))
        flat = list(keys[0]) if len(keys) == 1 else list(keys)
        return {k: self._scalar_or_tuple(self._values(k)) for k in flat}

    def set(self, params: dict[str, Any] | Sequence[dict[str, Any]] | None = None,
            **kwargs: Any) -> None:
        """PyNEST ``set``: a dict or keyword arguments (scalars or one value per node), or a
        list with one dict per node. All values are checked before any is stored."""
        if isinstance(params, (list, tuple)):
            if len(params) != len(self):
                raise BadParameter(
                    f"set: got {len(params)} dicts for {len(self)} nodes."
                )
            keys = sorted({k for d in params for k in d})
            for d in params:
                missing = set(keys) - set(d)
                if missing:
                    raise BadParameter(
                        f"set: every dict in the list must have the same keys; missing {missing}."
                    )
            updates = {k: [d[k] for d in params] for k in keys}
        else:
            updates = {**(params or {}), **kwargs}
        updates = {k: sprandom.evaluate(v, kernel.construction_generator, len(self))
                   for k, v in updates.items()}
        kernel.set_nodes(self._gids, updates, self._groups())

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return self.get(name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name.startswith("_"):
            raise AttributeError(f"cannot set private attribute {name}")
        self.set({name: value})


def _kind_values(group: NodeGroup, key: str) -> list[Any]:
    """Values of ``key`` of the nodes of one group, as plain Python objects."""
    impl = kernel.kinds[group.kind]
    idx = group.idx
    if key in impl.params:
        if key == "n_events":
            return kernel.n_events(group.kind, idx)
        vals = impl.read(idx, key)
        if isinstance(vals, np.ndarray) and vals.ndim == 1 and vals.dtype != object:
            return vals.tolist()  # the same as _plain on every element
    elif key in ("thread", "vp"):
        vals = kernel.thread_of(impl.gids[idx]).tolist()
    elif key == "thread_local_id":
        vals = kernel.thread_local_ids(impl.gids[idx]).tolist()
    elif key in _COMMON_KEYS:
        vals = [NodeCollection._common(impl, int(i), key) for i in idx]
    elif key == "events" and hasattr(impl, "kernel"):
        vals = [kernel.recorder_events(group.kind, int(i)) for i in idx]
    elif key == "filenames" and group.kind in (kinds.SPIKE_RECORDER, kinds.MULTIMETER):
        vals = [[kernel.ascii_filename(group.kind, int(i))]
                if impl.lists["record_to"][int(i)] == "ascii" else [] for i in idx]
    elif key == "recordables":
        vals = [list(impl.recordables)] * len(idx)
    else:
        choices = [*impl.keys(), *_COMMON_KEYS, "recordables"]
        raise UnknownParameter(
            f"{impl.nest_name} has no property '{key}'.{did_you_mean(key, choices)}"
        )
    return [_plain(v) for v in vals]


def _plain(v: Any) -> Any:
    """numpy scalars become Python numbers (as PyNEST returns)."""
    if isinstance(v, np.generic):
        return v.item()
    return v
