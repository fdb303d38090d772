"""Connection storage: one table per synapse implementation, sorted by source for delivery.

Rows live in source-sorted order (stable, so connections of one source keep their creation
order); every connection also has a permanent id so a ``SynapseCollection`` stays valid when
later ``Connect`` calls re-sort the table. ``ptr[g]:ptr[g+1]`` are the rows whose source is
node ``g``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: column name -> dtype of the columns every table has
BASE_COLUMNS: dict[str, Any] = {
    "source": np.int32,
    "target": np.int32,
    "weight": np.float64,
    "delay": np.int32,
    "receptor": np.int32,
    "synapse_id": np.int32,
}


class ConnectionTable:
    """Growable, source-sorted columns of one synapse implementation.

    Parameters
    ----------
    extra
        Additional per-connection columns (name -> dtype), e.g. plastic state.
    """

    def __init__(self, extra: dict[str, Any] | None = None) -> None:
        self.dtypes = {**BASE_COLUMNS, **(extra or {})}
        self.cols: dict[str, np.ndarray] = {k: np.zeros(0, d) for k, d in self.dtypes.items()}
        self.conn_id = np.zeros(0, np.int64)
        self.row_of = np.zeros(0, np.int64)  # conn id -> row
        self.pending: list[dict[str, np.ndarray]] = []
        self.n_pending = 0
        self.ptr = np.zeros(1, np.int64)
        self.sorted_for = -1  # n_nodes the ptr array was built for

    def __len__(self) -> int:
        return len(self.conn_id) + self.n_pending

    def append(self, columns: dict[str, np.ndarray]) -> np.ndarray:
        """Queue new connections; return their permanent ids."""
        n = len(columns["source"])
        block = {k: np.asarray(columns[k], dtype=d) for k, d in self.dtypes.items()}
        first = len(self)
        self.pending.append(block)
        self.n_pending += n
        self.sorted_for = -1
        return np.arange(first, first + n, dtype=np.int64)

    def finalize(self, n_nodes: int) -> None:
        """Merge queued rows, sort by source (stable) and rebuild ``ptr`` for gids 0..n_nodes."""
        if self.sorted_for == n_nodes and not self.pending:
            return
        if self.pending:
            first = len(self.conn_id)
            ids = np.arange(first, first + self.n_pending, dtype=np.int64)
            for k in self.dtypes:
                self.cols[k] = np.concatenate([self.cols[k], *[b[k] for b in self.pending]])
            self.conn_id = np.concatenate([self.conn_id, ids])
            self.pending = []
            self.n_pending = 0
            order = np.argsort(self.cols["source"], kind="stable")
            if not np.array_equal(order, np.arange(len(order))):
                for k in self.dtypes:
                    self.cols[k] = np.ascontiguousarray(self.cols[k][order])
                self.conn_id = self.conn_id[order]
            self.row_of = np.empty(len(self.conn_id), np.int64)
            self.row_of[self.conn_id] = np.arange(len(self.conn_id))
        counts = np.bincount(self.cols["source"], minlength=n_nodes + 1)[: n_nodes + 1]
        self.ptr = np.zeros(n_nodes + 2, np.int64)
        np.cumsum(counts, out=self.ptr[1:])
        self.sorted_for = n_nodes

    def rows(self, ids: np.ndarray) -> np.ndarray:
        """Rows of connection ids (the table must be finalized)."""
        return self.row_of[ids]
