"""Connect, the merge of the connection tables in Prepare and loading a snapshot allocate
without numpy's advice to use transparent huge pages, and give the caller's setting back
(spikesim/_hugepages.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import spikesim as nest
from spikesim import _hugepages
from spikesim.io import snapshot
from spikesim.kernel import connections

pytestmark = pytest.mark.skipif(_hugepages._set_advice is None,
                                reason="this numpy has no huge-page switch")


def advice() -> bool:
    """numpy's current setting (read by setting it back to itself)."""
    assert _hugepages._set_advice is not None
    current = _hugepages._set_advice(True)
    _hugepages._set_advice(current)
    return current


@pytest.fixture(params=[True, False], ids=["caller-on", "caller-off"])
def caller_setting(request: pytest.FixtureRequest):
    """The caller's own setting, whichever it is, restored after the test."""
    assert _hugepages._set_advice is not None
    before = _hugepages._set_advice(request.param)
    yield request.param
    _hugepages._set_advice(before)


def test_small_pages_switches_off_and_restores_even_after_an_error(caller_setting):
    with _hugepages.small_pages():
        assert advice() is False
    assert advice() is caller_setting
    with pytest.raises(RuntimeError), _hugepages.small_pages():
        raise RuntimeError("inside")
    assert advice() is caller_setting


def test_connect_prepare_and_load_allocate_with_small_pages(caller_setting, monkeypatch,
                                                            tmp_path: Path):
    seen: dict[str, list[bool]] = {"append": [], "finalize": [], "read": []}

    def spy(name: str, func):
        def wrapper(*args):
            seen[name].append(advice())
            return func(*args)
        return wrapper

    table = connections.ConnectionTable
    monkeypatch.setattr(table, "append", spy("append", table.append))
    monkeypatch.setattr(table, "finalize", spy("finalize", table.finalize))
    monkeypatch.setattr(snapshot, "_read", spy("read", snapshot._read))
    nest.ResetKernel()
    neurons = nest.Create("iaf_psc_alpha", 20)
    nest.Connect(neurons, neurons, {"rule": "fixed_indegree", "indegree": 5})
    assert seen["append"] and not any(seen["append"])
    assert advice() is caller_setting
    seen["finalize"].clear()
    nest.Prepare()
    assert seen["finalize"] and not any(seen["finalize"])
    assert advice() is caller_setting
    nest.Run(5.0)
    nest.Cleanup()
    weights = nest.GetConnections().get("weight")
    nest.load(nest.save(tmp_path / "net.zip"))
    assert seen["read"] == [False]
    assert advice() is caller_setting
    np.testing.assert_array_equal(nest.GetConnections().get("weight"), weights)
