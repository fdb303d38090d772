"""Smoke tests: every engine example runs in quick mode in a fresh interpreter.

The examples are ordinary PyNEST scripts (``import spikesim as nest``); each honours
``--quick`` and writes a figure only when given ``--plot PATH``. The robotics and perception
examples (``examples/robotics_*``, ``examples/perception_*``) are exercised by the robotics
tests, which need pybullet.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ENGINE_EXAMPLES = sorted(
    p for p in EXAMPLES.glob("*.py")
    if not p.name.startswith(("robotics_", "perception_"))
)
TIMEOUT_S = 180  # generous: a cold Numba cache compiles the run loop first


def run_example(path: Path, *args: str, cwd: Path | None = None
                ) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(path), "--quick", *args], env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S,
                          cwd=cwd or EXAMPLES.parent, check=False)


def test_the_engine_examples_are_there() -> None:
    names = {p.name for p in ENGINE_EXAMPLES}
    assert {"one_neuron.py", "spike_generator_input.py", "brunel_network.py"} <= names


@pytest.mark.parametrize("path", ENGINE_EXAMPLES, ids=lambda p: p.stem)
def test_example_runs_quick(path: Path) -> None:
    result = run_example(path)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip(), "an example should print a summary"


def test_brunel_quick_prints_rates() -> None:
    result = run_example(EXAMPLES / "brunel_network.py")
    assert result.returncode == 0, result.stderr[-3000:]
    rates = {line.split(":")[0].strip(): float(line.split(":")[1].split()[0])
             for line in result.stdout.splitlines() if "rate" in line}
    assert set(rates) == {"Excitatory rate", "Inhibitory rate"}
    # an asynchronous irregular regime: neither silent nor saturated (1 / t_ref = 500 Hz)
    assert all(1.0 < r < 200.0 for r in rates.values()), rates


@pytest.mark.parametrize("name", ["one_neuron.py", "spike_generator_input.py"])
def test_example_writes_its_figure_only_when_asked(name: str, tmp_path: Path) -> None:
    result = run_example(EXAMPLES / name, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    assert list(tmp_path.iterdir()) == [], "wrote files without --plot"
    target = tmp_path / "figure.png"
    result = run_example(EXAMPLES / name, "--plot", str(target), cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    assert target.stat().st_size > 1000
