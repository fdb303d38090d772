"""The figures of an R-STDP run folder, drawn from a synthetic run."""

from __future__ import annotations

import csv
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
from PIL import Image

from robotics.experiments.config import RSTDPConfig, save_config
from robotics.experiments.figures import make_figures
from robotics.world.tracks import make_track

pytestmark = pytest.mark.robotics

TRAINING_FIGURES = ["weights.png", "learning.png", "episode_steps.png"]
TEST_FIGURES = ["test_distance.png", "trajectory.png"]
EPISODE_KEYS = ["episode", "start_step", "end_step", "steps", "end", "direction", "progress_m",
                "lap_fraction", "mean_abs_error_m", "spikes_per_step"]


def write_run(root: Path, *, state_shape: tuple[int, int] = (4, 4), weight_rows: int = 60,
              test: bool = True, test_laps: bool = True) -> Path:
    """A plausible run folder: 600 training steps, 12 episodes, two test laps on scenario 1."""
    rng = np.random.default_rng(0)
    config = RSTDPConfig(state_shape=state_shape, steps=600)
    root.mkdir(parents=True, exist_ok=True)
    save_config(config, root / "config.toml")
    track = make_track("scenario1")

    ends = ["off_track"] * 5 + ["lap", "off_track", "lap", "lap", "cap", "lap", "budget"]
    lengths = [15, 22, 30, 41, 38, 60, 25, 58, 57, 70, 62, 122]
    episodes, start = [], 0
    for i, (end, steps) in enumerate(zip(ends, lengths, strict=True)):
        direction = 1 if i % 2 == 0 else -1
        lap = track.lap_length(direction)
        progress = lap if end == "lap" else lap * min(steps / 60, 0.95)
        episodes.append({"episode": i + 1, "start_step": start, "end_step": start + steps,
                         "steps": steps, "end": end, "direction": direction,
                         "progress_m": progress, "lap_fraction": progress / lap,
                         "mean_abs_error_m": 0.05, "spikes_per_step": 8.0})
        start += steps
    with (root / "episodes.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=EPISODE_KEYS)
        writer.writeheader()
        writer.writerows(episodes)

    rows, cols = state_shape
    walk = np.cumsum(rng.normal(0.0, 60.0, (weight_rows, 2, rows, cols)), axis=0)
    weights = np.clip(config.w_init + walk, config.w_min, config.w_max)
    final = weights[-1] if weight_rows else np.full((2, rows, cols), config.w_init)
    np.savez(root / "weights.npz", steps=10 * np.arange(1, weight_rows + 1, dtype=np.int64),
             weights=weights, final=final)

    laps, summary = {}, []
    for direction in track.directions:
        xy, s = track.path(direction).sample(0.05)
        d = 0.04 * np.sin(6 * np.pi * s / s[-1]) + rng.normal(0.0, 0.005, len(s))
        laps[f"d_{direction:+d}"], laps[f"xy_{direction:+d}"] = d, xy
        summary.append({"direction": direction, "steps": len(d), "end": "lap",
                        "mean_abs_error_m": float(np.mean(np.abs(d))),
                        "rms_error_m": float(np.sqrt(np.mean(d**2)))})
    if test_laps:
        np.savez(root / "test_laps.npz", **laps)
    d_all = np.concatenate([laps["d_+1"], laps["d_-1"]])
    metrics = {
        "controller": "rstdp", "scenario": "scenario1", "perception": "height_band",
        "seed": 0,
        "train": {"steps": 600, "episodes": len(episodes), "first_lap_step": 206,
                  "stable_step": 269},
        "test": {"lap_completed": True, "mean_abs_error_m": float(np.mean(np.abs(d_all))),
                 "rms_error_m": float(np.sqrt(np.mean(d_all**2))),
                 "max_abs_error_m": float(np.max(np.abs(d_all))), "steps": len(d_all),
                 "laps": summary} if test else None,
    }
    (root / "metrics.json").write_text(json.dumps(metrics))
    return root


def assert_image(path: Path) -> None:
    """A readable PNG of some size with more than a handful of colours."""
    with Image.open(path) as image:
        assert image.format == "PNG"
        assert image.width > 300 and image.height > 200
        rgb = np.asarray(image.convert("RGB")).astype(np.int32)
    colours = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    assert np.unique(colours).size > 20


@pytest.mark.parametrize("state_shape", [(4, 4), (8, 8)])
def test_all_figures(tmp_path: Path, state_shape: tuple[int, int]) -> None:
    import matplotlib.pyplot as plt

    run = write_run(tmp_path / "run", state_shape=state_shape)
    paths = make_figures(run)
    assert paths == [run / "figures" / name for name in TRAINING_FIGURES + TEST_FIGURES]
    for path in paths:
        assert_image(path)
    assert plt.get_fignums() == []  # nothing left open in pyplot


@pytest.mark.parametrize(("test", "test_laps"), [(False, False), (True, False), (False, True)])
def test_training_figures_only_without_test_data(tmp_path: Path, test: bool,
                                                 test_laps: bool) -> None:
    run = write_run(tmp_path / "run", test=test, test_laps=test_laps)
    paths = make_figures(run)
    assert [p.name for p in paths] == TRAINING_FIGURES
    assert sorted(p.name for p in (run / "figures").iterdir()) == sorted(TRAINING_FIGURES)


def test_no_weight_history(tmp_path: Path) -> None:
    run = write_run(tmp_path / "run", weight_rows=0, test=False, test_laps=False)
    paths = make_figures(run)
    assert [p.name for p in paths] == TRAINING_FIGURES
    for path in paths:
        assert_image(path)


def test_missing_metrics_names_the_file(tmp_path: Path) -> None:
    run = write_run(tmp_path / "run")
    (run / "metrics.json").unlink()
    with pytest.raises(FileNotFoundError, match=r"metrics\.json"):
        make_figures(run)
    assert not (run / "figures").exists()


def test_missing_matplotlib_hint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "matplotlib" else find_spec(name, *a))
    with pytest.raises(ImportError, match=r'pip install "spikesim\[plot\]"'):
        make_figures(tmp_path)
