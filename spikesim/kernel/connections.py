"""Connection storage: one table per synapse implementation, sorted by source for delivery.

Rows live in source-sorted order (stable, so connections of one source keep their creation
order); every connection also has a permanent id so a ``SynapseCollection`` stays valid when
later ``Connect`` calls re-sort the table. Ids are never reused: after ``Disconnect`` the
removed ids map to no row. ``ptr[g]:ptr[g+1]`` are the rows whose source is node ``g``.
Ids and rows are int32 below 2**31 connections; the id → row map is made only when asked
for (``GetConnections`` results, ``Disconnect``), not for simulating. Merged rows keep no
source column: ``ptr`` says it (:meth:`ConnectionTable.sources`, :meth:`sources_of`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

#: column name -> dtype of the columns every table has: delays (steps), receptors and
#: synapse model ids (at most 511, NEST's limit) in 16 bits, fewer bytes per connection for
#: the loop to read; delays and receptors are checked against the limit where they come in
BASE_COLUMNS: dict[str, Any] = {
    "source": np.int32,
    "target": np.int32,
    "weight": np.float64,
    "delay": np.int16,
    "receptor": np.int16,
    "synapse_id": np.int16,
}
#: the largest delay (steps), receptor type and synapse model id the columns hold
MAX_INT16 = int(np.iinfo(np.int16).max)


def index_dtype(n: int) -> Any:
    """The integer type of ids or rows below ``n``: int32 while they fit, else int64."""
    return np.int32 if n < 2**31 else np.int64


class ConnectionTable:
    """Growable, source-sorted columns of one synapse implementation.

    Parameters
    ----------
    extra
        Additional per-connection columns (name -> dtype), e.g. plastic state.
    """

    def __init__(self, extra: dict[str, Any] | None = None) -> None:
        self.dtypes = {**BASE_COLUMNS, **(extra or {})}
        #: the merged rows' columns (all but ``source``)
        self.cols: dict[str, np.ndarray] = {k: np.zeros(0, d) for k, d in self.dtypes.items()
                                            if k != "source"}
        self.conn_id = np.zeros(0, np.int32)
        self._row_of: np.ndarray | None = None  # conn id -> row (-1: disconnected), on demand
        self.next_id = 0  # queued rows hold the ids next_id - n_pending .. next_id - 1
        self.pending: list[dict[str, np.ndarray]] = []
        self.n_pending = 0
        self.ptr = np.zeros(1, np.int64)
        self.sorted_for = -1  # n_nodes the ptr array was built for

    def __len__(self) -> int:
        """Number of connections (queued ones included)."""
        return len(self.conn_id) + self.n_pending

    def append(self, columns: dict[str, np.ndarray]) -> range:
        """Queue new connections; return their permanent ids."""
        n = len(columns["source"])
        # a broadcast constant stays one value until the merge; other columns are made
        # contiguous in the table's dtype (copied only where needed)
        block = {k: as_dtype(columns[k], d) if is_constant(np.asarray(columns[k]))
                 else np.ascontiguousarray(columns[k], dtype=d) for k, d in self.dtypes.items()}
        first = self.next_id
        self.next_id += n
        self.pending.append(block)
        self.n_pending += n
        self.sorted_for = -1
        return range(first, first + n)

    def finalize(self, n_nodes: int) -> None:
        """Merge queued rows, sort by source (stable) and rebuild ``ptr`` for gids 0..n_nodes."""
        if self.sorted_for == n_nodes and not self.pending:
            return
        if not self.pending:  # only more nodes: the new ones have no rows
            counts = np.zeros(n_nodes + 1, np.int64)
            old = np.diff(self.ptr)
            counts[: len(old)] = old
            self._set_ptr(counts, n_nodes)
            return
        parts = [self.cols, *self.pending]
        stored = list(self.cols)
        id_type = index_dtype(self.next_id)
        ids = [self.conn_id.astype(id_type, copy=False),
               np.arange(self.next_id - self.n_pending, self.next_id, dtype=id_type)]
        sizes = [len(self.conn_id), *(len(part["source"]) for part in self.pending)]
        keys = np.concatenate([self.sources(), *(part.pop("source") for part in self.pending)])
        self.pending = []
        self.n_pending = 0
        counts = np.bincount(keys, minlength=n_nodes + 1)[: n_nodes + 1]
        if len(keys) > 1 and np.any(keys[1:] < keys[:-1]):
            # the merged rows go straight to their sorted places, part by part; each part's
            # column is let go once merged, so the next column can reuse its memory
            ranks = stable_ranks(keys, n_nodes + 1)
            del keys
            bounds = np.cumsum([0, *sizes])
            self.cols = {k: _scatter([part.pop(k) for part in parts], ranks, bounds)
                         for k in stored}
            self.conn_id = _scatter(ids, ranks, bounds[[0, 1, -1]])
        else:
            self.cols = {k: np.concatenate([part.pop(k) for part in parts]) for k in stored}
            self.conn_id = np.concatenate(ids)
        self._row_of = None
        self._set_ptr(counts, n_nodes)

    def _set_ptr(self, counts: np.ndarray, n_nodes: int) -> None:
        """``ptr`` from the number of rows of each source 0..n_nodes."""
        self.ptr = np.zeros(n_nodes + 2, np.int64)
        np.cumsum(counts, out=self.ptr[1:])
        self.sorted_for = n_nodes

    def sources(self) -> np.ndarray:
        """Source node id of every merged row (int32; made from ``ptr``)."""
        return np.repeat(np.arange(len(self.ptr) - 1, dtype=np.int32), np.diff(self.ptr))

    def sources_of(self, rows: np.ndarray) -> np.ndarray:
        """Source node ids of merged ``rows`` (int64)."""
        return np.searchsorted(self.ptr, rows, side="right") - 1

    @property
    def row_of(self) -> np.ndarray:
        """Row of every connection id (-1: disconnected), made at the first use after the
        rows changed (the table must be finalized)."""
        if self._row_of is None:
            n = len(self.conn_id)
            self._row_of = np.full(self.next_id, -1, index_dtype(n))
            self._row_of[self.conn_id] = np.arange(n, dtype=self._row_of.dtype)
        return self._row_of

    def rows(self, ids: np.ndarray) -> np.ndarray:
        """Rows of connection ids (the table must be finalized).

        Raises :class:`~spikesim.errors.KernelException` for a disconnected one.
        """
        rows = self.row_of[ids]
        if len(rows) and rows.min() < 0:
            from spikesim.errors import KernelException

            raise KernelException("the SynapseCollection holds connections that were "
                                  "disconnected; call GetConnections() again.")
        return rows

    def remove(self, ids: np.ndarray, n_nodes: int) -> None:
        """Delete the connections with these permanent ids (each at most once)."""
        self.finalize(n_nodes)
        keep = np.ones(len(self.conn_id), bool)
        keep[self.rows(ids)] = False
        counts = np.bincount(self.sources()[keep], minlength=n_nodes + 1)[: n_nodes + 1]
        self.cols = {k: v[keep] for k, v in self.cols.items()}
        self.conn_id = self.conn_id[keep]
        self._row_of = None
        self._set_ptr(counts, n_nodes)


def is_constant(values: np.ndarray) -> bool:
    """Whether ``values`` is one value broadcast over a 1-D array (stride 0): Connect passes
    scalar weights, delays and receptors so, which lets checks look at one element."""
    return values.ndim == 1 and values.size > 0 and values.strides[0] == 0


def values_to_check(values: np.ndarray) -> np.ndarray:
    """The distinct elements a check must see: one for a broadcast constant, else all."""
    return values[:1] if is_constant(values) else values


def as_dtype(values: np.ndarray, dtype: Any) -> np.ndarray:
    """``values.astype(dtype)`` that keeps a broadcast constant broadcast."""
    if is_constant(values):
        return np.broadcast_to(values[:1].astype(dtype), values.shape)
    return values.astype(dtype)


def stable_ranks(keys: np.ndarray, n_keys: int) -> np.ndarray:
    """Position of every row in the stable sort of ``keys`` (integers in 0..n_keys-1), by
    counting sort in O(n): ``ranks[np.argsort(keys, kind="stable")] == arange(n)``. The
    positions are int32 below 2**31 rows (half the memory of int64)."""
    ranks = np.empty(len(keys), np.int32 if len(keys) < 2**31 else np.int64)
    _stable_ranks_into(keys, n_keys, ranks)
    return ranks


@njit(cache=True)
def _stable_ranks_into(keys: np.ndarray, n_keys: int, ranks: np.ndarray) -> None:
    start = np.zeros(n_keys + 1, np.int64)
    for i in range(keys.shape[0]):
        start[keys[i] + 1] += 1
    for k in range(n_keys):
        start[k + 1] += start[k]
    for i in range(keys.shape[0]):
        k = keys[i]
        ranks[i] = start[k]
        start[k] += 1


@njit(cache=True)
def _scatter_into(values: np.ndarray, positions: np.ndarray, out: np.ndarray) -> None:
    """``out[positions[i]] = values[i]`` for every i."""
    for i in range(values.shape[0]):
        out[positions[i]] = values[i]


def _scatter(parts: list[np.ndarray], ranks: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """The rows of ``parts`` (rows ``bounds[i]:bounds[i+1]`` of the merge) moved to their
    ``ranks``: reads in row order and writes to one moving front per key, far kinder to the
    caches than gathering by a sort order (compiled: numpy's fancy assignment would first copy
    the int32 ranks to int64). A column that is one value in every part is filled at once."""
    constant = [is_constant(part) for part in parts]
    values = {part[0].item() for part, c in zip(parts, constant, strict=True)
              if c and len(part)}
    if all(c or not len(part) for part, c in zip(parts, constant, strict=True)) \
            and len(values) <= 1:
        return np.full(bounds[-1], values.pop() if values else 0, parts[0].dtype)
    out = np.empty(bounds[-1], parts[0].dtype)
    for i, part in enumerate(parts):  # a broadcast constant is read through its zero stride
        _scatter_into(part, ranks[bounds[i]:bounds[i + 1]], out)
    return out

