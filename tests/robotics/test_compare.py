"""The R-STDP against DQN comparison: report in environment time, cost per decision, figure."""

from __future__ import annotations

import csv
import json

import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
pytest.importorskip("matplotlib")

from robotics.experiments.compare import run_comparison
from robotics.experiments.dqn_config import DQNConfig
from robotics.experiments.dqn_run import evaluate_dqn, train_dqn

pytestmark = [pytest.mark.robotics, pytest.mark.torch]


def _fake_rstdp_run(root, seed: int, stable_step: int) -> None:
    """An R-STDP run folder's metrics and episodes (the report reads nothing else; its
    decision cost is given, as measuring it drives a scripted lap)."""
    root.mkdir(parents=True)
    episodes = [{"episode": 1, "end_step": stable_step, "lap_fraction": 0.3, "end": "off_track"},
                {"episode": 2, "end_step": stable_step + 6000, "lap_fraction": 1.0, "end": "lap"}]
    with (root / "episodes.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(episodes[0]))
        writer.writeheader()
        writer.writerows(episodes)
    metrics = {"controller": "rstdp", "seed": seed, "scenario": "scenario1",
               "train": {"steps": 20_000, "first_lap_step": stable_step + 6000,
                         "stable_step": stable_step, "wall_s": 100.0},
               "test": {"mean_abs_error_m": 0.017, "rms_error_m": 0.02, "lap_completed": True}}
    (root / "metrics.json").write_text(json.dumps(metrics))


def test_report_compares_in_environment_time(tmp_path):
    _fake_rstdp_run(tmp_path / "s1_height" / "seed0", 0, 1000)
    _fake_rstdp_run(tmp_path / "s1_height" / "seed1", 1, 3000)
    (tmp_path / "s1_height" / "decision_cost.json").write_text(json.dumps(
        {"controller": "rstdp", "decision_ms": 0.3, "work_per_decision": 60.0,
         "work_unit": "synaptic events"}))
    run = tmp_path / "dqn_thesis" / "seed0"
    train_dqn(DQNConfig(steps=160, checkpoint_every=80, learning_starts=40, buffer_size=200,
                        test_episode_steps=20), run, 0, progress=False)
    evaluate_dqn(run, progress=False, log=lambda _: None)

    path = run_comparison(tmp_path, seeds=2, rows=["s1_height", "dqn_thesis"], report_only=True)
    text = path.read_text()
    height = next(line for line in text.splitlines() if line.startswith("| R-STDP, height"))
    cells = [c.strip() for c in height.split("|")[1:-1]]
    # stable at steps 1000 and 3000 of 50 ms: 50 and 150 s, median 100 s
    assert cells[1] == "2" and cells[3] == "100 [50–150]" and cells[5] == "2000 [1000–3000]"
    assert cells[10] == "2/2"
    dqn_cost = json.loads((tmp_path / "dqn_thesis" / "decision_cost.json").read_text())
    assert dqn_cost["work_per_decision"] == 512 * 200 + 200 * 200 + 200 * 3
    assert dqn_cost["parameters"] == 512 * 200 + 200 + 200 * 200 + 200 + 200 * 3 + 3
    assert "143,000 multiply-accumulates" in text and "60 synaptic events" in text
    dqn_row = next(line for line in text.splitlines() if line.startswith("| DQN, thesis"))
    assert "| 1 |" in dqn_row and "| 160 |" in dqn_row
    assert (tmp_path / "compare.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="comparison row 'dqn' is not known"):
        run_comparison(tmp_path, rows=["dqn"], report_only=True)
