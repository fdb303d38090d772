"""Source-sorted connection tables: the counting sort keeps NEST's (stable) order."""

from __future__ import annotations

import numpy as np
import pytest

from spikesim.kernel import connections
from spikesim.kernel.connections import (
    ConnectionTable,
    incoming_index,
    key_counts,
    stable_ranks,
)


def test_stable_ranks_invert_the_stable_argsort() -> None:
    keys = np.random.default_rng(1).integers(0, 50, 10_000).astype(np.int32)
    parts = [keys[:3000], keys[3000:3000], keys[3000:]]
    counts, in_order = key_counts(parts, 50)
    assert not in_order
    np.testing.assert_array_equal(counts, np.bincount(keys, minlength=50))
    ranks = stable_ranks(parts, counts)
    np.testing.assert_array_equal(ranks[np.argsort(keys, kind="stable")], np.arange(len(keys)))


def test_incoming_index_is_the_stable_sort_by_target_over_all_tables() -> None:
    rng = np.random.default_rng(2)
    parts = [(3, rng.integers(0, 40, 500).astype(np.int32)), (-1, np.zeros(0, np.int64)),
             (0, rng.integers(0, 40, 700))]
    ptr, labels, rows = incoming_index(parts, 41)
    targets = np.concatenate([t for _, t in parts])
    order = np.argsort(targets, kind="stable")
    np.testing.assert_array_equal(labels, np.repeat([3, -1, 0], [500, 0, 700])[order])
    np.testing.assert_array_equal(rows, np.concatenate([np.arange(500), np.arange(700)])[order])
    np.testing.assert_array_equal(np.diff(ptr), np.bincount(targets, minlength=41))


def test_key_counts_see_the_order_across_parts() -> None:
    sorted_keys = np.array([0, 1, 1, 4, 7], np.int32)
    assert key_counts([sorted_keys[:2], sorted_keys[2:]], 8)[1]
    assert not key_counts([sorted_keys[2:], sorted_keys[:2]], 8)[1]
    assert not key_counts([sorted_keys[::-1]], 8)[1]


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


def _scalar_block(rng: np.random.Generator, n: int, n_nodes: int, weight: float, delay: int,
                  synapse_id: int) -> dict[str, np.ndarray]:
    """What Connect with scalar values queues: broadcast weight, delay, receptor, model id."""
    def one(value: float | int, dtype: type) -> np.ndarray:
        return np.broadcast_to(np.array(value, dtype), (n,))

    return {"source": rng.integers(1, n_nodes + 1, n).astype(np.int32),
            "target": rng.integers(1, n_nodes + 1, n).astype(np.int32),
            "weight": one(weight, np.float64), "delay": one(delay, np.int16),
            "receptor": one(0, np.int16), "synapse_id": one(synapse_id, np.int16)}


def _per_row(table: ConnectionTable) -> dict[str, np.ndarray]:
    return {k: np.array(table.values(k)) for k in ("target", "weight", "delay", "receptor",
                                                   "synapse_id")}


def _expected(blocks: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    merged = {k: np.concatenate([np.asarray(b[k]) for b in blocks]) for k in blocks[0]}
    order = np.argsort(merged["source"], kind="stable")
    return {k: v[order] for k, v in merged.items() if k != "source"}


def test_scalar_connects_are_stored_as_codes_of_their_combinations() -> None:
    rng = np.random.default_rng(3)
    table = ConnectionTable(coded=True)
    blocks = [_scalar_block(rng, 500, 30, 0.1, 15, 1), _scalar_block(rng, 200, 30, -0.5, 15, 2),
              _scalar_block(rng, 1, 30, -0.0, 3, 0), _scalar_block(rng, 7, 30, 0.0, 3, 0)]
    for b in blocks[:2]:
        table.append(b)
    table.finalize(30)
    for b in blocks[2:]:  # merged into a coded table
        table.append(b)
    table.finalize(30)
    assert table.codes is not None and table.codes.dtype == np.uint16
    assert len(table.cols["weight"]) == 4  # -0.0 and 0.0 are two combinations
    expected = _expected(blocks)
    for k, col in _per_row(table).items():
        np.testing.assert_array_equal(col.view(np.int64) if k == "weight" else col,
                                      expected[k].view(np.int64) if k == "weight"
                                      else expected[k], k)


def test_one_combination_costs_no_memory_per_row() -> None:
    table = ConnectionTable(coded=True)
    table.append(_scalar_block(np.random.default_rng(4), 1000, 50, 2.0, 10, 0))
    table.finalize(50)
    assert table.codes is not None and table.codes.strides == (0,)
    np.testing.assert_array_equal(table.values("weight", np.array([3, 999])), [2.0, 2.0])


def test_drawn_or_set_values_give_a_value_per_row(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(connections, "MAX_SORTED_BLOCK", 50)  # the drawn block is larger
    rng = np.random.default_rng(5)
    table = ConnectionTable(coded=True)
    scalar = _scalar_block(rng, 300, 20, 1.0, 5, 0)
    drawn = {**_scalar_block(rng, 100, 20, 0.0, 5, 0), "weight": rng.normal(size=100)}
    table.append(scalar)
    table.finalize(20)
    rows = np.array([0, 7, 299])
    table.assign("weight", rows, np.array([4.0, 5.0, 4.0]))
    assert table.codes is None  # set values: one per row from now on, written in place
    weights = table.cols["weight"]
    table.assign("delay", rows[:1], np.array([9]))
    table.assign("weight", rows[:1], np.array([4.0]))
    assert table.cols["weight"] is weights
    expected = _expected([scalar])
    expected["weight"][rows] = [4.0, 5.0, 4.0]
    expected["delay"][rows[:1]] = 9
    for k, col in _per_row(table).items():
        np.testing.assert_array_equal(col, expected[k], k)
    old_rows = {"source": table.sources(), **_per_row(table)}
    table.append(drawn)
    table.finalize(20)
    assert table.codes is None
    expected = _expected([old_rows, {k: v for k, v in drawn.items() if k in old_rows}])
    for k, col in _per_row(table).items():
        np.testing.assert_array_equal(col, expected[k], k)


def test_more_distinct_weights_than_codes_give_a_weight_per_row() -> None:
    rng = np.random.default_rng(6)
    table = ConnectionTable(coded=True)
    n = 70_000
    blocks = [_scalar_block(rng, 100, 100, 1.0, 5, 0),
              {**_scalar_block(rng, n, 100, 1.0, 5, 0), "weight": np.arange(n, 0.0, -1.0)}]
    for block in blocks:  # 1 combination, then 70 000 more: too many for 16 bits
        table.append(block)
        table.finalize(100)
    assert table.codes is None
    expected = _expected(blocks)
    for k, col in _per_row(table).items():
        np.testing.assert_array_equal(col, expected[k], k)


def test_removed_rows_keep_the_codes_of_the_others() -> None:
    rng = np.random.default_rng(7)
    table = ConnectionTable(coded=True)
    blocks = [_scalar_block(rng, 50, 10, 1.0, 5, 0), _scalar_block(rng, 50, 10, 2.0, 6, 1)]
    ids = [table.append(b) for b in blocks]
    table.finalize(10)
    before = _per_row(table)
    gone = np.array([ids[0].start + 3, ids[1].start + 10])
    gone_rows = table.rows(gone)
    table.remove(gone, 10)
    keep = np.setdiff1d(np.arange(100), gone_rows)
    for k, col in _per_row(table).items():
        np.testing.assert_array_equal(col, before[k][keep], k)


def test_a_delay_shared_by_every_row_is_one_value_until_one_changes() -> None:
    table = ConnectionTable({"Kplus": np.float64})
    block = {**_scalar_block(np.random.default_rng(8), 40, 10, 1.0, 12, 0),
             "Kplus": np.zeros(40)}
    block["weight"] = np.array(block["weight"])  # plastic weights: one per row
    table.append(block)
    table.finalize(10)
    assert table.cols["delay"].strides == (0,) and table.cols["weight"].strides == (8,)
    table.assign("delay", np.array([5]), np.array([3]))
    assert table.cols["delay"].flags.writeable
    np.testing.assert_array_equal(np.flatnonzero(table.values("delay") == 3), [5])


def test_small_blocks_of_values_per_row_are_coded_too() -> None:
    """A multimeter's receptors or a spike_generator's array of weights come per row: a small
    such block does not leave the table a value per row."""
    rng = np.random.default_rng(9)
    table = ConnectionTable(coded=True)
    small = {**_scalar_block(rng, 40, 25, 1.0, 5, 0),
             "weight": rng.choice([0.5, -0.5, 2.0], 40), "receptor": rng.integers(0, 3, 40)}
    small["receptor"] = small["receptor"].astype(np.int16)
    big = _scalar_block(rng, 5000, 25, 0.1, 15, 0)
    for block in (small, big):
        table.append(block)
    table.finalize(25)
    assert table.codes is not None and len(table.cols["weight"]) <= 10
    expected = _expected([small, big])
    for k, col in _per_row(table).items():
        np.testing.assert_array_equal(col, expected[k], k)


@pytest.mark.parametrize("coded", [True, False])
def test_equal_compares_like_the_values_of_every_row(coded: bool) -> None:
    rng = np.random.default_rng(5)
    table = ConnectionTable({}, coded=coded)
    block = _block(rng, 500, 30)
    del block["Kplus"]
    table.append(block)
    table.finalize(30)
    assert (table.codes is not None) == coded
    for name, value in (("synapse_id", 1), ("delay", 7), ("receptor", 0), ("synapse_id", 9)):
        np.testing.assert_array_equal(table.equal(name, value), table.values(name) == value)
    assert table.equal("synapse_id", 1).any() and not table.equal("synapse_id", 9).any()
