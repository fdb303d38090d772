"""Source-sorted connection tables: the counting sort keeps NEST's (stable) order."""

from __future__ import annotations

import numpy as np

from spikesim.kernel.connections import ConnectionTable, stable_ranks


def test_stable_ranks_invert_the_stable_argsort() -> None:
    keys = np.random.default_rng(1).integers(0, 50, 10_000).astype(np.int32)
    ranks = stable_ranks(keys, 50)
    np.testing.assert_array_equal(ranks[np.argsort(keys, kind="stable")], np.arange(len(keys)))


def _block(rng: np.random.Generator, n: int, n_nodes: int) -> dict[str, np.ndarray]:
    return {
        "source": rng.integers(1, n_nodes + 1, n), "target": rng.integers(1, n_nodes + 1, n),
        "weight": rng.normal(size=n), "delay": rng.integers(1, 20, n),
        "receptor": np.zeros(n, np.int32), "synapse_id": rng.integers(0, 3, n),
        "Kplus": rng.random(n),
    }


def test_merging_blocks_into_a_sorted_table_matches_a_stable_sort() -> None:
    """Rows already in the table and several queued blocks, merged in two finalizes."""
    rng = np.random.default_rng(2)
    n_nodes = 40
    table = ConnectionTable({"Kplus": np.float64})
    blocks = [_block(rng, n, n_nodes) for n in (300, 1, 0, 250, 77)]
    ids = [table.append(b) for b in blocks[:2]]
    table.finalize(n_nodes)
    ids += [table.append(b) for b in blocks[2:]]
    table.finalize(n_nodes)
    merged = {k: np.concatenate([b[k] for b in blocks]) for k in blocks[0]}
    order = np.argsort(merged["source"], kind="stable")
    for k, col in merged.items():  # the sources are not stored: ptr says them
        stored = table.sources() if k == "source" else table.cols[k]
        np.testing.assert_array_equal(stored, col[order].astype(table.dtypes[k]), k)
        assert stored.dtype == table.dtypes[k]
    rows = np.array([0, 5, 299, len(order) - 1])
    np.testing.assert_array_equal(table.sources_of(rows), merged["source"][order][rows])
    all_ids = np.concatenate([np.arange(r.start, r.stop) for r in ids])
    np.testing.assert_array_equal(table.conn_id, all_ids[order])
    np.testing.assert_array_equal(table.rows(all_ids), np.argsort(order))
    counts = np.bincount(merged["source"], minlength=n_nodes + 1)
    np.testing.assert_array_equal(np.diff(table.ptr), counts)


def test_blocks_in_source_order_are_concatenated() -> None:
    table = ConnectionTable()
    src = np.repeat(np.arange(1, 6), 3)
    block = {"source": src, "target": src[::-1], "weight": np.arange(15.0),
             "delay": np.ones(15), "receptor": np.zeros(15), "synapse_id": np.zeros(15)}
    ids = table.append(block)
    table.finalize(5)
    np.testing.assert_array_equal(table.cols["weight"], np.arange(15.0))
    np.testing.assert_array_equal(table.rows(np.arange(ids.start, ids.stop)), np.arange(15))
