"""``spikesim.save(path)`` / ``spikesim.load(path)``: the whole simulation in one file.

The file is a numpy ``.npz`` archive (no pickled code): every array of the kernel is one
entry, and a JSON entry ``meta`` holds the format version, the object tree that refers to the
arrays, and a SHA-256 digest of every array.

What is saved and restored exactly:

* the kernel: resolution and tics, time (step counter), min/max delay and whether they were
  set explicitly, ``rng_seed`` and the construction-stream counter, print_time,
  overwrite_files, data_path/data_prefix;
* every node: model name, parameters and state (membrane potentials, synaptic currents,
  refractory counters, spike-generator read positions, ...), node models made by
  ``CopyModel`` and defaults changed by ``SetDefaults``;
* every connection with its permanent id, weight, delay, receptor and plastic state
  (stdp_synapse K+ and last spike time; stdp_dopamine_synapse c, n, K+, last update and
  dopamine index), synapse models with their common properties (volume transmitter,
  weight recorder);
* spikes in transit: the ring buffers of all neurons and volume transmitters, the slice
  register of spikes still to be delivered to synapses, and the stimulator generation mark;
* every random stream: the per-connection stream keys, draw counters and states of the
  train generators (poisson_generator: the next non-empty step);
* the spike histories of archiving neurons (K−, last spike) and the volume transmitters'
  dopamine lists;
* recorder contents (spike recorder, multimeter including the samples not yet visible,
  weight recorder).

Not saved: the verbosity level (process-wide) and compiled-code caches. A simulation saved at
t and loaded in a fresh process continues bit-identically to one that was never interrupted.
Loading replaces the current kernel only after the whole file has been read and checked; a
truncated, corrupted or foreign file raises :class:`~spikesim.errors.KernelException` and
changes nothing. Load only files you trust to be spikesim snapshots.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from spikesim._hugepages import with_small_pages
from spikesim.errors import KernelException, KernelStateError

FORMAT = "spikesim-snapshot"
VERSION = 11  # 2: the iaf_psc_alpha ring buffer is (ring, 3, n); 3: frozen, spike counter;
# 4: neuron models as plug-ins (kind codes with model names, ring buffers by kind);
# 5: more kernel scalars (threads), 16-bit delay/receptor/synapse-id columns;
# 6: recorder events in one named tuple of arrays (no typed lists), fewer kernel scalars,
# int32 connection ids; 7: static rows coded by their (weight, delay, receptor, synapse id),
# columns of one value stored once; 8: current generators as plug-ins (kind codes renumbered);
# 9: spike generators as plug-ins (kind codes renumbered again); 10: poisson_generator a train
# generator plug-in (its kind code, streams per train generator kind); 11: spike histories keep
# the time of the spike before the latest (before_last)
_SKIPPED = {"args"}  # rebuilt from the rest at the next run


class _Writer:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}

    def array(self, value: np.ndarray) -> dict[str, Any]:
        key = f"a{len(self.arrays)}"
        self.arrays[key] = np.ascontiguousarray(value)
        return {"__array__": key}

    def encode(self, value: Any) -> Any:
        from spikesim.api.nodes import NodeCollection
        from spikesim.kernel.connections import ConnectionTable
        from spikesim.kernel.engine import NodeModel, SynapseModel
        from spikesim.kernel.timeconv import TimeGrid
        from spikesim.models.base import NodeKind

        if isinstance(value, np.ndarray):
            if value.ndim == 1 and value.size > 1 and value.strides[0] == 0:
                return {"__shared__": self.array(value[:1]), "n": len(value)}
            return self.array(value)
        if isinstance(value, np.generic):
            return value.item()
        if value is None or isinstance(value, (bool, int, float, str)):
            return value
        if isinstance(value, NodeCollection):
            return {"__nodes__": value.tolist()}
        if isinstance(value, type) and issubclass(value, np.generic):
            return {"__dtype__": np.dtype(value).str}
        if isinstance(value, TimeGrid):
            return {"__grid__": [value.resolution, value.tics_per_ms]}
        if isinstance(value, NodeKind):
            state = {k: v for k, v in vars(value).items()
                     if not k.startswith("_") and k not in ("kernel", "grid", "packed")}
            return {"__node_kind__": value.kind, "model": value.nest_name,
                    "state": self.encode(state)}
        if isinstance(value, ConnectionTable):
            return {"__table__": self.encode(dict(vars(value)))}
        if isinstance(value, NodeModel):
            return {"__node_model__": self.encode(dict(vars(value)))}
        if isinstance(value, SynapseModel):
            state = {k: v for k, v in vars(value).items() if k != "params"}
            return {"__synapse_model__": self.encode(state)}
        if isinstance(value, tuple) and hasattr(value, "_fields"):
            cls = type(value)
            return {"__namedtuple__": f"{cls.__module__}:{cls.__name__}",
                    "values": [self.encode(v) for v in value]}
        if isinstance(value, (list, tuple)):
            return {"__list__": [self.encode(v) for v in value],
                    "tuple": isinstance(value, tuple)}
        if isinstance(value, dict):
            return {"__dict__": [[self.encode(k), self.encode(v)] for k, v in value.items()]}
        raise KernelException(f"save: cannot store a value of type {type(value).__name__}.")


class _Reader:
    def __init__(self, arrays: dict[str, np.ndarray], kernel: Any) -> None:
        self.arrays = arrays
        self.kernel = kernel

    def decode(self, value: Any) -> Any:
        if not isinstance(value, dict):
            return value
        if "__array__" in value:
            return self.arrays[value["__array__"]].copy()
        if "__shared__" in value:  # one value broadcast over n rows (read only)
            return np.broadcast_to(self.decode(value["__shared__"]), (value["n"],))
        if "__nodes__" in value:
            from spikesim.api.nodes import NodeCollection

            return NodeCollection._of_ids(value["__nodes__"])
        if "__dtype__" in value:
            return np.dtype(value["__dtype__"]).type
        if "__grid__" in value:
            from spikesim.kernel.timeconv import TimeGrid

            return TimeGrid(*value["__grid__"])
        if "__node_kind__" in value:
            from spikesim.kernel.engine import KIND_CLASSES

            kind, name = int(value["__node_kind__"]), value["model"]
            cls = KIND_CLASSES.get(kind)
            if cls is None or cls.nest_name != name:
                raise KernelException(
                    f"load: the file holds nodes of model '{name}' (kind {kind}), which this "
                    "process does not know under that kind; register the same models "
                    "(spikesim.register_model) in the same order before loading."
                )
            obj = cls.__new__(cls)
            vars(obj).update(self.decode(value["state"]))
            return obj
        if "__table__" in value:
            from spikesim.kernel.connections import ConnectionTable

            obj = ConnectionTable.__new__(ConnectionTable)
            vars(obj).update(self.decode(value["__table__"]))
            return obj
        if "__node_model__" in value:
            from spikesim.kernel.engine import NodeModel

            return NodeModel(**self.decode(value["__node_model__"]))
        if "__synapse_model__" in value:
            from spikesim.kernel.engine import SynapseModel, implementation_params

            state = self.decode(value["__synapse_model__"])
            return SynapseModel(params=implementation_params(state["implementation"]), **state)
        if "__namedtuple__" in value:
            module, name = value["__namedtuple__"].split(":")
            if not module.startswith("spikesim."):
                raise KernelException(f"load: unexpected type {module}:{name} in the file.")
            cls = getattr(importlib.import_module(module), name)
            return cls(*[self.decode(v) for v in value["values"]])
        if "__list__" in value:
            items = [self.decode(v) for v in value["__list__"]]
            return tuple(items) if value["tuple"] else items
        if "__dict__" in value:
            return {_key(self.decode(k)): self.decode(v) for k, v in value["__dict__"]}
        raise KernelException("load: the file contains an unknown entry.")


def _key(k: Any) -> Any:
    return tuple(k) if isinstance(k, list) else k


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = arrays[key]
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def save(path: str | Path) -> Path:
    """Write the whole simulation to ``path`` (``.npz`` is appended if missing)."""
    from spikesim.api.state import kernel

    if kernel.prepared:
        raise KernelStateError("save() cannot be called between Prepare() and Cleanup().")
    for table in kernel.tables.values():
        table.finalize(kernel.n_nodes)
    writer = _Writer()
    state = {k: v for k, v in vars(kernel).items() if not k.startswith("_") and k not in _SKIPPED}
    tree = writer.encode(state)
    meta = {"format": FORMAT, "version": VERSION, "tree": tree,
            "digest": _digest(writer.arrays)}
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
             **writer.arrays)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buffer.getvalue())
    tmp.replace(path)
    return path


def _read(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise KernelException(
            f"load: {path} is not a readable spikesim snapshot (truncated or corrupted: {exc})."
        ) from exc
    if "meta" not in arrays:
        raise KernelException(f"load: {path} is not a spikesim snapshot (no 'meta' entry).")
    try:
        meta = json.loads(arrays.pop("meta").tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise KernelException(f"load: the metadata of {path} is corrupted ({exc}).") from exc
    if meta.get("format") != FORMAT:
        raise KernelException(f"load: {path} is not a spikesim snapshot.")
    if meta.get("version") != VERSION:
        raise KernelException(
            f"load: {path} has snapshot format version {meta.get('version')}; this spikesim "
            f"reads version {VERSION}."
        )
    if _digest(arrays) != meta.get("digest"):
        raise KernelException(f"load: {path} is corrupted (checksum mismatch).")
    return meta, arrays


@with_small_pages
def load(path: str | Path) -> None:
    """Replace the current simulation by the one saved in ``path``.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    KernelException
        If the file is truncated, corrupted, of another format or version; the current
        simulation is then left unchanged.
    """
    from spikesim.api.state import kernel
    from spikesim.kernel.engine import Kernel

    if kernel.prepared:
        raise KernelStateError("load() cannot be called between Prepare() and Cleanup().")
    meta, arrays = _read(Path(path))
    fresh = Kernel()
    try:
        state = _Reader(arrays, fresh).decode(meta["tree"])
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise KernelException(f"load: {path} has an invalid structure ({exc}).") from exc
    vars(fresh).update(state)
    vars(kernel).clear()
    vars(kernel).update(vars(fresh))
    for impl in kernel.kinds.values():
        impl.kernel = kernel
        impl.grid = kernel.grid
        impl._repack()
        impl.dirty = True
    kernel.refresh_neuron_list()
    kernel.args = None
