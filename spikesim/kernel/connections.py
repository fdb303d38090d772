"""Connection storage: one table per synapse implementation, sorted by source for delivery.

Rows live in source-sorted order (stable, so connections of one source keep their creation
order); every connection also has a permanent id so a ``SynapseCollection`` stays valid when
later ``Connect`` calls re-sort the table. Ids are never reused: after ``Disconnect`` the
removed ids map to no row. ``ptr[g]:ptr[g+1]`` are the rows whose source is node ``g``.
Ids and rows are int32 below 2**31 connections; the id → row map is made only when asked
for (``GetConnections`` results, ``Disconnect``), not for simulating. Merged rows keep no
source column: ``ptr`` says it (:meth:`ConnectionTable.sources`, :meth:`sources_of`).

Columns that are the same in every row cost no memory per row: delays, receptors and
synapse model ids are then one value in a read-only broadcast view (stride 0, which compiled
code reads like any array). A table made with ``coded=True`` (the static table) stores the
weight, delay, receptor and synapse model id of its rows as one 16-bit code per row into a
table of the distinct combinations (at most 65 536 of them; exact: the float64 weights
themselves, told apart by their bits), which is what ``Connect`` with scalar values makes;
rows with values drawn from distributions keep their columns, and so does a table whose
values were set (``SynapseCollection.set``: then in place, cheap in a closed loop). Read and
write the columns through :meth:`ConnectionTable.values` and :meth:`ConnectionTable.assign`.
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
#: columns kept as one broadcast value while every row has the same (never written by the
#: compiled loop; a table may name more, see ``ConnectionTable``)
SHARED_WHEN_EQUAL = ("delay", "receptor", "synapse_id")
#: the columns a coded table stores once per distinct combination of their values
CODED_COLUMNS = ("weight", "delay", "receptor", "synapse_id")
#: the most combinations a coded table holds (16-bit codes)
MAX_CODES = 2**16
#: the most rows of a queued block whose coded columns, given per row, are sorted out into
#: combinations (a larger block of values that differ per row, drawn ones say, leaves the
#: table a value per row)
MAX_SORTED_BLOCK = 2**20


def index_dtype(n: int) -> Any:
    """The integer type of ids or rows below ``n``: int32 while they fit, else int64."""
    return np.int32 if n < 2**31 else np.int64


class ConnectionTable:
    """Growable, source-sorted columns of one synapse implementation.

    Parameters
    ----------
    extra
        Additional per-connection columns (name -> dtype), e.g. plastic state.
    coded
        Store the :data:`CODED_COLUMNS` as codes into a table of their combinations where
        they have few (for tables whose values the compiled loop only reads).
    read_only
        Further columns the compiled loop only reads, stored as one value while every row
        has the same (besides :data:`SHARED_WHEN_EQUAL`).
    """

    def __init__(self, extra: dict[str, Any] | None = None, coded: bool = False,
                 read_only: tuple[str, ...] = ()) -> None:
        self.dtypes = {**BASE_COLUMNS, **(extra or {})}
        self.coded = coded
        self.shared = (*SHARED_WHEN_EQUAL, *read_only)
        #: the merged rows' columns (all but ``source``); while ``codes`` is set, the
        #: CODED_COLUMNS hold one value per combination, row i's at ``codes[i]``
        self.cols: dict[str, np.ndarray] = {k: np.zeros(0, d) for k, d in self.dtypes.items()
                                            if k != "source"}
        self.codes: np.ndarray | None = np.zeros(0, np.uint16) if coded else None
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
        combinations = self._combinations() if self.coded else None
        if combinations is None and self.codes is not None:
            self._expand()
        parts = [self.cols, *self.pending]
        stored = [k for k in self.cols if combinations is None or k not in CODED_COLUMNS]
        id_type = index_dtype(self.next_id)
        old_ids = self.conn_id.astype(id_type, copy=False)
        first_new_id = self.next_id - self.n_pending
        sizes = [len(self.conn_id), *(len(part["source"]) for part in self.pending)]
        keys = [self.sources(), *(part.pop("source") for part in self.pending)]
        self.pending = []
        self.n_pending = 0
        counts, in_order = key_counts(keys, n_nodes + 1)
        # the merged rows go straight to their sorted places (ranks; None: in order already),
        # part by part; each part's column is let go once merged, so the next column can
        # reuse its memory
        ranks = None if in_order else stable_ranks(keys, counts)
        del keys
        bounds = np.cumsum([0, *sizes])
        self.cols = {k: _scatter([part.pop(k) for part in parts], ranks, bounds,
                                 share=k in self.shared) for k in stored}
        if combinations is not None:
            self.cols.update(combinations[0])
            self.codes = _scatter(combinations[1], ranks, bounds, share=True)
        if ranks is None:
            self.conn_id = np.concatenate(
                [old_ids, np.arange(first_new_id, self.next_id, dtype=id_type)])
        else:
            self.conn_id = np.empty(bounds[-1], id_type)
            _scatter_into(old_ids, ranks[:bounds[1]], self.conn_id)
            _scatter_range(first_new_id, ranks[bounds[1]:], self.conn_id)
        self._row_of = None
        self._set_ptr(counts, n_nodes)

    def _combinations(self) -> tuple[dict[str, np.ndarray], list[np.ndarray]] | None:
        """The combinations of the coded columns over the merged and the queued rows (one
        value per combination and column) and the codes of each part's rows; None if there
        are more than :data:`MAX_CODES` or a queued block of more than
        :data:`MAX_SORTED_BLOCK` rows has a coded column of several values (values from a
        distribution: not worth sorting out while connecting)."""
        if self.codes is None and len(self.conn_id):
            return None  # rows that were given their own values keep them
        keys = [_keys(self.cols) if self.codes is not None else np.zeros((0, 4), np.int64)]
        local = [self.codes]  # each part's rows' positions in its own keys (None: all 0)
        for block in self.pending:
            if all(len(block[k]) <= 1 or is_constant(block[k]) for k in CODED_COLUMNS):
                keys.append(_keys({k: block[k][:1] for k in CODED_COLUMNS}))  # 0 or 1 rows
                local.append(None)
            elif len(block["source"]) <= MAX_SORTED_BLOCK:
                block_keys, positions = np.unique(_keys(block), axis=0, return_inverse=True)
                keys.append(block_keys)
                local.append(positions.ravel())
            else:
                return None
        table, inverse = np.unique(np.concatenate(keys), axis=0, return_inverse=True)
        if len(table) > MAX_CODES:
            return None
        inverse = inverse.ravel().astype(np.uint16)
        codes = [inverse[:len(keys[0])][self.codes] if self.codes is not None
                 else np.zeros(0, np.uint16)]
        first = len(keys[0])
        for block, key, positions in zip(self.pending, keys[1:], local[1:], strict=True):
            mine = inverse[first:first + len(key)]
            codes.append(np.broadcast_to(mine, (len(block["source"]),)) if positions is None
                         else mine[positions])
            first += len(key)
        return _columns_of(table), codes

    def _expand(self) -> None:
        """Give the coded columns one value per row again (no codes)."""
        assert self.codes is not None
        for k in CODED_COLUMNS:
            column = self.cols[k][self.codes]
            self.cols[k] = _shared_if_equal(column) if k in self.shared else column
        self.codes = None

    def values(self, name: str, rows: np.ndarray | None = None) -> np.ndarray:
        """Values of column ``name`` in merged ``rows`` (None: every row; read only)."""
        column = self.cols[name]
        if self.codes is not None and name in CODED_COLUMNS:
            return column[self.codes if rows is None else self.codes[rows]]
        return column if rows is None else column[rows]

    def equal(self, name: str, value: Any) -> np.ndarray:
        """Whether column ``name`` equals ``value`` in each merged row (a coded column
        compares its combinations, not a copy of every row's value)."""
        column = self.cols[name]
        if self.codes is not None and name in CODED_COLUMNS:
            return (column == value)[self.codes]
        return np.asarray(column == value)

    def assign(self, name: str, rows: np.ndarray, values: np.ndarray) -> None:
        """Write ``values`` to column ``name`` in merged ``rows``. A coded table keeps one
        value per row from then on, and a shared column becomes one value per row: later
        writes go in place, into the arrays the compiled loop already holds (a closed loop
        that sets weights every step rebuilds nothing)."""
        if self.codes is not None and name in CODED_COLUMNS:
            self._expand()
        column = self.cols[name]
        if not column.flags.writeable:
            column = self.cols[name] = column.copy()
        column[rows] = values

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
        if self.codes is not None:
            self.codes = _kept(self.codes, keep)
        self.cols = {k: v if self.codes is not None and k in CODED_COLUMNS else _kept(v, keep)
                     for k, v in self.cols.items()}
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


def _kept(column: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The rows of ``column`` where ``keep`` is True (a shared value stays shared)."""
    if is_constant(column) and not column.flags.writeable:
        return np.broadcast_to(column[:1], (int(np.count_nonzero(keep)),))
    return column[keep]


def _shared_if_equal(column: np.ndarray) -> np.ndarray:
    """``column`` as one broadcast value if every row has the same."""
    if len(column) and (column == column[0]).all():
        return np.broadcast_to(column[:1].copy(), column.shape)
    return column


def _keys(cols: dict[str, np.ndarray], names: tuple[str, ...] = CODED_COLUMNS) -> np.ndarray:
    """The values of columns ``names`` as int64 rows of one key per combination (weights by
    their bits, so that 0.0 and -0.0 stay apart)."""
    return np.stack([np.ascontiguousarray(cols[k], np.float64).view(np.int64) if k == "weight"
                     else np.asarray(cols[k], np.int64) for k in names], axis=1)


def _columns_of(keys: np.ndarray) -> dict[str, np.ndarray]:
    """The coded columns from rows of keys (:func:`_keys`)."""
    return {k: np.ascontiguousarray(keys[:, i]).view(np.float64) if k == "weight"
            else keys[:, i].astype(BASE_COLUMNS[k]) for i, k in enumerate(CODED_COLUMNS)}


def key_counts(parts: list[np.ndarray], n_keys: int) -> tuple[np.ndarray, bool]:
    """How often each key 0..n_keys-1 occurs in the key arrays ``parts``, and whether the
    parts one after the other are in order (compiled: numpy's bincount would first copy
    int32 keys to int64)."""
    counts = np.zeros(n_keys, np.int64)
    in_order = True
    last = -1
    for keys in parts:
        if len(keys):
            in_order = _count_keys(keys, counts) and in_order and int(keys[0]) >= last
            last = int(keys[-1])
    return counts, in_order


def stable_ranks(parts: list[np.ndarray], counts: np.ndarray) -> np.ndarray:
    """Position of every row of the key arrays ``parts`` (one after the other; ``counts``
    from :func:`key_counts`) in their stable sort, by counting sort in O(n):
    ``ranks[np.argsort(keys, kind="stable")] == arange(n)`` for the concatenated keys. The
    positions are int32 below 2**31 rows (half the memory of int64)."""
    n = int(counts.sum())
    ranks = np.empty(n, index_dtype(n))
    start = np.zeros(len(counts), np.int64)
    np.cumsum(counts[:-1], out=start[1:])
    offset = 0
    for keys in parts:
        _ranks_into(keys, start, ranks[offset:offset + len(keys)])
        offset += len(keys)
    return ranks


def incoming_index(parts: list[tuple[int, np.ndarray]], n_keys: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows of several tables by target: ``parts`` holds (label, target column) per
    table. Returns ``ptr`` (n_keys + 1; the entries of target t are ptr[t] … ptr[t+1]-1) and
    per entry its table's label (int8: -128 … 127) and its row (int32 below 2**31 rows), table
    by table and row by row within a target (the stable sort of the concatenated targets:
    :func:`stable_ranks`)."""
    keys = [targets for _, targets in parts]
    counts, _ = key_counts(keys, n_keys)
    ptr = np.zeros(n_keys + 1, np.int64)
    np.cumsum(counts, out=ptr[1:])
    ranks = stable_ranks(keys, counts)
    labels = np.empty(ptr[-1], np.int8)
    rows = np.empty(ptr[-1], index_dtype(max(map(len, keys), default=0)))
    offset = 0
    for label, targets in parts:
        at = ranks[offset:offset + len(targets)]
        _scatter_into(np.broadcast_to(np.int8(label), at.shape), at, labels)
        _scatter_range(0, at, rows)
        offset += len(targets)
    return ptr, labels, rows


@njit(cache=True)
def _count_keys(keys: np.ndarray, counts: np.ndarray) -> bool:
    """Add the occurrences of ``keys`` to ``counts``; whether they are in order."""
    in_order = True
    for i in range(keys.shape[0]):
        counts[keys[i]] += 1
        if i and keys[i] < keys[i - 1]:
            in_order = False
    return in_order


@njit(cache=True)
def _ranks_into(keys: np.ndarray, start: np.ndarray, ranks: np.ndarray) -> None:
    """``ranks[i]``: the next free position of key ``keys[i]`` (``start`` moves on)."""
    for i in range(keys.shape[0]):
        k = keys[i]
        ranks[i] = start[k]
        start[k] += 1


@njit(cache=True)
def _scatter_into(values: np.ndarray, positions: np.ndarray, out: np.ndarray) -> None:
    """``out[positions[i]] = values[i]`` for every i."""
    for i in range(values.shape[0]):
        out[positions[i]] = values[i]


@njit(cache=True)
def _scatter_range(first: int, positions: np.ndarray, out: np.ndarray) -> None:
    """``out[positions[i]] = first + i`` for every i (the ids of new rows, no temporary)."""
    for i in range(positions.shape[0]):
        out[positions[i]] = first + i


def _scatter(parts: list[np.ndarray], ranks: np.ndarray | None, bounds: np.ndarray,
             share: bool = False) -> np.ndarray:
    """The rows of ``parts`` (rows ``bounds[i]:bounds[i+1]`` of the merge) moved to their
    ``ranks`` (None: kept in order): reads in row order and writes to one moving front per
    key, far kinder to the caches than gathering by a sort order (compiled: numpy's fancy
    assignment would first copy the int32 ranks to int64). A column that is one value in
    every part is filled at once, or with ``share`` kept as that one value broadcast (read
    only)."""
    filled = [part for part in parts if len(part)]
    if all(len(part) == 1 or is_constant(part) for part in filled) \
            and len({part[:1].tobytes() for part in filled}) <= 1:
        first = filled[0][:1] if filled else np.zeros(1, parts[0].dtype)
        if share:
            return np.broadcast_to(first.copy(), (int(bounds[-1]),))
        return np.full(int(bounds[-1]), first[0], parts[0].dtype)
    if ranks is None:
        return np.concatenate(parts)
    out = np.empty(bounds[-1], parts[0].dtype)
    for i, part in enumerate(parts):  # a broadcast constant is read through its zero stride
        _scatter_into(part, ranks[bounds[i]:bounds[i + 1]], out)
    return out
