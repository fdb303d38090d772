"""Replay NEST 3.10's own reference scripts with spikesim standing in for ``nest``.

The scripts in ``tests/data/nest-3.10`` are ordinary PyNEST scripts that produced the JSON files
beside them with NEST 3.10.0. Running them on spikesim and comparing every number exercises the
API, the models, the plastic synapses and the recorders together. Spike times must agree on the
grid; voltages, currents, weights, c, n and K+ within 1e-9 absolute (stricter than 1e-9
relative for every quantity of magnitude ≥ 1).
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import spikesim

TOL = 1e-9
IGNORED_KEYS = {"nest_version", "description"}


def compare(ref: Any, ours: Any, path: str, diffs: list[str]) -> None:
    """Collect differences between two JSON trees (numbers within TOL)."""
    if isinstance(ref, dict):
        for key, value in ref.items():
            if key in IGNORED_KEYS:
                continue
            if key not in ours:
                diffs.append(f"{path}.{key}: missing")
            else:
                compare(value, ours[key], f"{path}.{key}", diffs)
    elif isinstance(ref, list):
        if len(ref) != len(ours):
            diffs.append(f"{path}: length {len(ref)} (NEST) vs {len(ours)}")
        elif ref and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in ref):
            err = np.max(np.abs(np.asarray(ref, float) - np.asarray(ours, float)))
            if not err <= TOL:
                diffs.append(f"{path}: max abs difference {err}")
        else:
            for i, (a, b) in enumerate(zip(ref, ours, strict=True)):
                compare(a, b, f"{path}[{i}]", diffs)
    elif isinstance(ref, float) and isinstance(ours, (int, float)):
        if not abs(ref - ours) <= TOL:
            diffs.append(f"{path}: {ref} (NEST) vs {ours}")
    elif ref != ours:
        diffs.append(f"{path}: {ref!r} (NEST) vs {ours!r}")


@pytest.fixture
def reference_module(reference_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Any:
    """``make_reference`` imported with ``nest`` = spikesim, writing into ``tmp_path``."""
    monkeypatch.setitem(sys.modules, "nest", spikesim)
    monkeypatch.syspath_prepend(str(reference_dir))
    for name in ("make_reference", "refcommon"):
        sys.modules.pop(name, None)
    module = importlib.import_module("make_reference")
    monkeypatch.setattr(module, "HERE", str(tmp_path))
    yield module
    for name in ("make_reference", "refcommon"):
        sys.modules.pop(name, None)


@pytest.mark.parametrize(
    ("case", "filename"),
    [
        ("case_a", "iaf_current_input.json"),
        ("case_b", "iaf_spike_input.json"),
        ("case_c", "iaf_resolution.json"),
        ("case_d", "stdp_synapse.json"),
        ("case_e", "stdp_dopamine.json"),
    ],
)
def test_replay_matches_nest(
    reference_module: Any, reference_dir: Path, tmp_path: Path, case: str, filename: str
) -> None:
    getattr(reference_module, case)()
    ref = json.loads((reference_dir / filename).read_text())
    ours = json.loads((tmp_path / filename).read_text())
    diffs: list[str] = []
    compare(ref, ours, filename, diffs)
    assert not diffs, "\n".join(diffs[:20])


def test_replay_lane_keeping_loop_matches_nest(
    reference_module: Any, reference_dir: Path, tmp_path: Path
) -> None:
    """The closed loop that writes the reward into ``n`` between runs (spec §6.6)."""
    reference_module.lane_case(path=str(tmp_path))
    filename = "stdp_dopamine_lane.json"
    ref = json.loads((reference_dir / filename).read_text())
    ours = json.loads((tmp_path / filename).read_text())
    diffs: list[str] = []
    compare(ref, ours, filename, diffs)
    assert not diffs, "\n".join(diffs[:20])
    for ref_step, our_step in zip(ref["steps"], ours["steps"], strict=True):
        assert ref_step["out_spike_counts"] == our_step["out_spike_counts"]
