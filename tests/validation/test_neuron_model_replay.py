"""Replay of ``tests/data/nest-3.10/neuron_models.json`` (made by NEST 3.10 with the script
beside it): the same script run with spikesim must give the same spike times and every
recorded V_m and synaptic current within 1e-9 (in practice equal to ~1e-13)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import spikesim

_DIR = Path(__file__).parents[1] / "data" / "nest-3.10"
_REFERENCE = json.loads((_DIR / "neuron_models.json").read_text())["cases"]


def _script() -> Any:
    spec = importlib.util.spec_from_file_location("neuron_models_reference",
                                                  _DIR / "neuron_models.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("ref", _REFERENCE, ids=lambda c: c["name"])
def test_neuron_model_replay(ref: dict[str, Any]) -> None:
    script = _script()
    seed = int(ref["name"].rsplit("seed", 1)[1])
    case = script.random_case(seed)
    assert {k: v for k, v in case.items()} == {k: v for k, v in ref.items()
                                               if k not in ("result", "nest_version")}
    ours = script.run(spikesim, case)
    theirs = ref["result"]
    assert set(ours) == set(theirs)
    np.testing.assert_allclose(ours["spike_times"], theirs["spike_times"], rtol=0, atol=1e-9)
    for key in theirs:
        np.testing.assert_allclose(ours[key], theirs[key], rtol=0, atol=1e-9, err_msg=key)
