"""R-STDP controller: steering model, network protocol, config, run folders, checkpoints."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from robotics.control.rstdp import NetworkConfig, RSTDPNetwork
from robotics.control.steering import SteeringConfig, SteeringWheel
from robotics.experiments.config import (
    PRESETS,
    RSTDPConfig,
    load_config,
    preset_config,
    preset_for,
    save_config,
)
from robotics.experiments.rstdp_run import evaluate_rstdp, train_rstdp
from robotics.experiments.run_folder import CheckpointError, stable_step

pytestmark = pytest.mark.robotics


# --- steering-wheel model ---------------------------------------------------------------------
def test_steering_formula_by_hand() -> None:
    wheel = SteeringWheel()
    assert (wheel.v, wheel.s) == (1.0, 0.0)
    left, right = wheel(9, 3)  # m = 0.6, 0.2
    a, c = 0.4, math.sqrt((0.36 + 0.04) / 2)
    v = c * (1.5 - a * 0.5) + (1 - c) * 1.0
    s = c * 0.5 * a
    assert left == pytest.approx(v + s, abs=1e-15) and right == pytest.approx(v - s, abs=1e-15)
    wheel.reset()
    assert (wheel.v, wheel.s) == (1.0, 0.0)
    # silence keeps the command; the left neuron firing more turns right (left wheel faster)
    assert wheel(0, 0) == (1.0, 1.0)
    left, right = wheel(15, 0)
    assert left > right


def test_steering_activity_clip_and_wheel_limit() -> None:
    free, clipped = SteeringWheel(), SteeringWheel(SteeringConfig(clip_activity=True))
    for _ in range(3):
        f, g = free(60, 0), clipped(60, 0)
    c = math.sqrt(0.5)  # m clipped to (1, 0): s approaches S = 0.5 geometrically
    assert clipped.s == pytest.approx(0.5 * (1 - (1 - c) ** 3), abs=1e-15)
    assert free.s != clipped.s
    assert max(abs(x) for x in f) <= 4.0 and max(abs(x) for x in g) <= 4.0
    wheel = SteeringWheel()
    wheel.load_state_dict({"v": 1.2, "s": -0.1})
    assert wheel.state_dict() == {"v": 1.2, "s": -0.1}
    with pytest.raises(ValueError, match="v_min <= v_max"):
        SteeringConfig(v_min=2.0, v_max=1.5)
    with pytest.raises(ValueError, match="n_max must be > 0"):
        SteeringConfig(n_max=0)


# --- network ------------------------------------------------------------------------------------
def test_rates_follow_the_state() -> None:
    net = RSTDPNetwork(NetworkConfig(n_inputs=4, n_events_max=10.0, f_max=300.0), seed=0)
    np.testing.assert_allclose(net.rates([0, 5, 10, 40]), [0, 150, 300, 300])
    with pytest.raises(ValueError, match="state has 3 cells, the network has 4"):
        net.rates([1, 2, 3])
    with pytest.raises(ValueError, match="finite counts >= 0"):
        net.rates([1, -2, 3, 4])
    with pytest.raises(ValueError, match="reward must be finite"):
        net.step([1, 2, 3, 4], float("nan"))


def test_reward_sign_and_frozen_plasticity() -> None:
    """A positive reward (robot right of centre) strengthens the right neuron's active inputs
    and weakens the left one's; frozen, the weights do not move at all."""
    cfg = NetworkConfig(n_inputs=4, n_events_max=10.0)
    state = [10, 10, 0, 0]
    net = RSTDPNetwork(cfg, seed=3)
    for _ in range(20):
        net.step(state, 0.2)
    w = net.weights()
    assert np.all(w[1, :2] > 200.0) and np.all(w[0, :2] < 200.0)
    np.testing.assert_array_equal(w[:, 2:], 200.0)  # silent inputs: no eligibility
    net.plastic = False
    for _ in range(20):
        counts = net.step(state, 0.2)
    np.testing.assert_array_equal(net.weights(), w)
    assert sum(counts) > 0
    with pytest.raises(ValueError, match="initial weights"):
        NetworkConfig(n_inputs=2, w_init=4000.0)


# --- config ---------------------------------------------------------------------------------------
def test_config_toml_round_trip_and_overrides(tmp_path: Path) -> None:
    cfg = preset_config("s1_fcn_grid").with_overrides(
        ["reward_factor=0", "clip_activity=true", "state_shape=[4, 4]", "scenario=scenario3"])
    assert cfg.reward_factor == 0.0 and cfg.clip_activity and cfg.state_shape == (4, 4)
    assert cfg.scenario == "scenario3" and cfg.n_inputs == 16
    path = save_config(cfg, tmp_path / "config.toml")
    assert load_config(path) == cfg
    with pytest.raises(ValueError, match=r"unknown config key 'reward_factr'.*'reward_factor'"):
        cfg.with_overrides(["reward_factr=0"])
    with pytest.raises(ValueError, match=r"config key 'steps' needs an integer, got 1\.5"):
        cfg.with_overrides(["steps=1.5"])
    with pytest.raises(ValueError, match="perception 'fcn' is not allowed"):
        RSTDPConfig(perception="fcn")
    with pytest.raises(ValueError, match="vertical_fov must be 15 or 30"):
        RSTDPConfig(vertical_fov=20.0)
    with pytest.raises(ValueError, match="--set expects key=value"):
        cfg.with_overrides(["steps"])


def test_presets_cover_table_5_1() -> None:
    assert len(PRESETS) == 7
    for name in PRESETS:
        cfg = preset_config(name)
        assert cfg.preset == name and cfg.n_events_max > 0 and cfg.n_events_max_thesis > 0
    assert preset_for("scenario1", "height_band").preset == "s1_height"
    right = preset_for("right_lane", "fcn_grid")
    assert right.reset_distance == 0.15 and right.f_max == 225.0
    assert preset_for("scenario1", "grid_gradient").vertical_fov == 30.0
    other = preset_for("scenario3", "height_band")
    assert other.preset == "" and other.state_shape == (4, 4)


def test_one_way_training_episodes_can_reach_the_whole_lap() -> None:
    """On a one-way track every training episode starts at the same place: a cap shorter
    than a lap at full speed would never train on the rest of the track."""
    from robotics.world.robot import WHEEL_RADIUS
    from robotics.world.tracks import make_track

    for name in PRESETS:
        cfg = preset_config(name)
        track = make_track(cfg.scenario)
        if len(track.directions) > 1:
            continue
        reach = cfg.episode_steps * 0.05 * cfg.v_max * WHEEL_RADIUS  # m at full speed
        assert reach > track.path(track.directions[0]).length, name
    assert preset_for("scenario2", "height_band").episode_steps == 4_000


def test_stable_step_definition() -> None:
    eps = [{"end": "off_track", "start_step": 0}, {"end": "lap", "start_step": 10},
           {"end": "off_track", "start_step": 50}, {"end": "cap", "start_step": 60},
           {"end": "budget", "start_step": 90}]
    assert stable_step(eps) == 60
    assert stable_step(eps[:3]) is None
    assert stable_step([{"end": "lap", "start_step": 0}]) == 0
    assert stable_step([{"end": "budget", "start_step": 0}]) is None


# --- run folders, resume, test laps ------------------------------------------------------------
def _tiny(**changes) -> RSTDPConfig:
    base = {"steps": 240, "checkpoint_every": 80, "weight_record_every": 5,
            "episode_steps": 70, "n_events_max": 60.0, "reward_factor": 2.0}
    return preset_config("s1_height").replace(**{**base, **changes})


def _outputs(run: Path) -> tuple[dict, list, dict]:
    metrics = json.loads((run / "metrics.json").read_text())
    with (run / "episodes.csv").open() as fh:
        episodes = list(csv.DictReader(fh))
    with np.load(run / "weights.npz") as data:
        weights = {k: data[k] for k in data.files}
    for key in ("wall_s", "startup_s", "steps_per_s", "per_step_ms"):
        metrics["train"].pop(key)
    return metrics, episodes, weights


def test_killed_run_resumes_to_the_same_result(tmp_path: Path) -> None:
    cfg = _tiny()
    train_rstdp(cfg, tmp_path / "full", seed=4, progress=False)
    train_rstdp(cfg, tmp_path / "part", seed=4, progress=False, stop_after=100)
    part = json.loads((tmp_path / "part" / "metrics.json").read_text())
    assert part["train"]["steps"] == 100
    train_rstdp(None, tmp_path / "part", seed=99, resume=True, progress=False)
    m_full, e_full, w_full = _outputs(tmp_path / "full")
    m_part, e_part, w_part = _outputs(tmp_path / "part")
    assert m_full == m_part and e_full == e_part
    assert m_full["train"]["steps"] == 240 and m_full["train"]["episodes"] >= 3
    for key in w_full:
        np.testing.assert_array_equal(w_full[key], w_part[key])
    assert w_full["weights"].shape == (48, 2, 4, 4)
    assert not np.all(w_full["final"] == 200.0)  # it learned something
    with pytest.raises(FileExistsError, match="already holds a run"):
        train_rstdp(cfg, tmp_path / "full", seed=4, progress=False)


def test_bad_checkpoints_give_clear_errors(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train_rstdp(_tiny(steps=80), run, seed=0, progress=False)
    (ckpt,) = sorted((run / "checkpoints").glob("step_*"))
    state = ckpt / "state.json"
    state.write_text(state.read_text().replace('"step": 80', '"step": 81'))
    with pytest.raises(CheckpointError, match=r"state\.json is corrupted"):
        train_rstdp(None, run, 0, resume=True, progress=False)
    (ckpt / "manifest.json").write_text('{"format": "something-else"}')
    with pytest.raises(CheckpointError, match="is not an R-STDP checkpoint"):
        train_rstdp(None, run, 0, resume=True, progress=False)
    with pytest.raises(CheckpointError, match="no checkpoint"):
        (tmp_path / "empty").mkdir()
        save_config(_tiny(), tmp_path / "empty" / "config.toml")
        train_rstdp(None, tmp_path / "empty", 0, resume=True, progress=False)


def test_test_laps_write_the_test_section(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train_rstdp(_tiny(steps=40, test_episode_steps=60), run, seed=1, progress=False)
    test = evaluate_rstdp(run, progress=False, log=lambda _: None)
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["test"] == test and metrics["controller"] == "rstdp"
    assert set(test) >= {"lap_completed", "mean_abs_error_m", "rms_error_m",
                         "max_abs_error_m", "steps"}
    assert [lap["direction"] for lap in test["laps"]] == [1, -1]
    with np.load(run / "test_laps.npz") as laps:
        d = np.concatenate([laps["d_+1"], laps["d_-1"]])
        assert laps["xy_+1"].shape == (len(laps["d_+1"]), 2)
    assert test["steps"] == len(d)
    assert test["mean_abs_error_m"] == pytest.approx(np.mean(np.abs(d)))
    assert test["rms_error_m"] == pytest.approx(np.sqrt(np.mean(d**2)))
    # the frozen test does not change the trained network
    with np.load(run / "weights.npz") as w:
        final = w["final"]
    evaluate_rstdp(run, progress=False, log=lambda _: None)
    with np.load(run / "weights.npz") as w:
        np.testing.assert_array_equal(w["final"], final)


# --- commands -------------------------------------------------------------------------------------
def test_cli_train_test_resume(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from robotics.experiments.cli import main

    run = tmp_path / "run"
    args = ["train", "rstdp", "--scenario", "scenario1", "--perception", "height_band",
            "--steps", "30", "--seed", "2", "--out", str(run), "--no-progress",
            "--set", "test_episode_steps=20", "--set", "checkpoint_every=10"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "Training R-STDP on scenario1 with the height_band perception" in out
    assert "Test: laps completed: False" in out and "Figures in" in out
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["train"]["steps"] == 30 and metrics["seed"] == 2
    assert set(metrics["train"]["per_step_ms"]) == {"physics", "lidar", "perception", "snn",
                                                    "other"}
    assert load_config(run / "config.toml").test_episode_steps == 20
    assert (run / "figures" / "weights.png").exists()
    assert main(args) == 2  # the folder holds a run
    assert "already holds a run" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0
    assert main(["train", "--resume", str(run), "--no-progress", "--no-test"]) == 0
    assert "Resuming the R-STDP run" in capsys.readouterr().out
    assert main(["train", "rstdp", "--out", str(tmp_path / "x"), "--set", "stps=3"]) == 2
    assert "unknown config key 'stps'. Did you mean 'steps'?" in capsys.readouterr().err


def test_table_runs_rows_over_seeds(tmp_path: Path) -> None:
    from robotics.experiments.table import format_table, run_table

    path = run_table(tmp_path, seeds=1, rows=["s1_height"], steps=20, jobs=1,
                     overrides=["test_episode_steps=20"])
    text = path.read_text()
    assert "| S1 height (4×4) | 1 |" in text and "| 0.023 |" in text
    assert "paced by a wall clock" in text
    first = (tmp_path / "s1_height" / "seed0" / "metrics.json").read_text()
    run_table(tmp_path, seeds=1, rows=["s1_height"], steps=20, jobs=1,
              overrides=["test_episode_steps=20"])  # done runs are not run again
    assert (tmp_path / "s1_height" / "seed0" / "metrics.json").read_text() == first
    fake = {"train": {"first_lap_step": None, "stable_step": 100, "episodes": 3},
            "test": {"mean_abs_error_m": 0.02, "rms_error_m": 0.03, "lap_completed": True}}
    table = format_table({"s1_grid": [fake, fake, {**fake, "train": {**fake["train"],
                                                                     "first_lap_step": 5}}]})
    assert "| S1 grid (4×8) | 3 | 0.020 [0.020–0.020] |" in table and "— (1/3)" in table
    report = run_table(tmp_path, rows=["s1_height"], report_only=True).read_text()
    assert "| S1 height (4×4) | 1 |" in report
    with pytest.raises(ValueError, match="preset 's1_hight' is not allowed"):
        run_table(tmp_path, rows=["s1_hight"])


def test_calibration_bisects_to_the_target_spike_count() -> None:
    from robotics.experiments.calibrate import calibrate_n_events_max, mean_spikes

    config = preset_config("s1_height").replace(calibration_target_spikes=6.0)
    states = np.random.default_rng(0).integers(0, 60, (60, 4, 4)).astype(np.float32)
    value, spikes = calibrate_n_events_max(config, states)
    assert spikes == mean_spikes(config, states, value)
    assert abs(spikes - 6.0) < 1.0
    assert mean_spikes(config, states, value / 3) > spikes > mean_spikes(config, states,
                                                                          value * 3)
    with pytest.raises(ValueError, match="all-zero state"):
        calibrate_n_events_max(config, np.zeros((5, 4, 4), np.float32))
