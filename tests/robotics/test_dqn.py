"""The DQN baseline: config and presets, SB3 agents, run folders, exact resume, test laps."""

from __future__ import annotations

import json
import tempfile

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from robotics.control.dqn import LaneDQN, OriginalDQN  # noqa: E402
from robotics.experiments.dqn_config import DQNConfig, dqn_preset_config  # noqa: E402
from robotics.experiments.dqn_run import evaluate_dqn, train_dqn  # noqa: E402
from robotics.experiments.run_folder import CheckpointError  # noqa: E402

pytestmark = [pytest.mark.robotics, pytest.mark.torch]

#: A run of a few hundred steps: learning from step 100, ε at its floor by step 300.
TINY = {"steps": 480, "checkpoint_every": 160, "learning_starts": 100, "buffer_size": 400,
        "exploration_steps": 200, "test_episode_steps": 40}


def test_presets_are_the_thesis_table_and_the_original_code():
    thesis = dqn_preset_config("thesis")
    assert (thesis.net_arch, thesis.learning_rate, thesis.batch_size, thesis.train_freq) == (
        (200, 200), 1e-4, 32, 4)
    assert (thesis.tau, thesis.target_update_interval, thesis.buffer_size, thesis.gamma) == (
        0.001, 4, 5_000, 0.99)
    assert (thesis.learning_starts, thesis.exploration_steps, thesis.steps) == (
        1_000, 49_000, 170_000)
    assert thesis.episode_steps == 1_000 and thesis.algorithm == "sb3"
    assert thesis.reward_scale() == 1.0 and thesis.occupancy == "lane"
    original = dqn_preset_config("original")
    assert original.algorithm == "original" and original.init_uniform == 1e-3
    assert original.exploration_steps == 99_000 and original.reset_distance == 0.4
    assert original.reward_scale() == pytest.approx(2.6596, abs=1e-4)  # density peak, σ 0.15
    with pytest.raises(ValueError, match=r"preset 'thesys' is not allowed.*'thesis'"):
        dqn_preset_config("thesys")


def test_config_checks_and_overrides():
    cfg = DQNConfig().with_overrides(["net_arch=[64, 32]", "reward=density", "steps=800"])
    assert cfg.net_arch == (64, 32) and cfg.reward == "density" and cfg.steps == 800
    with pytest.raises(ValueError, match=r"gamma must be in \[0, 1\), got 1\.5"):
        DQNConfig(gamma=1.5)
    with pytest.raises(ValueError, match=r"checkpoint_every \(1001\) must be a multiple "
                                         r"of train_freq \(4\)"):
        DQNConfig(checkpoint_every=1001)
    with pytest.raises(ValueError, match="algorithm 'double' is not allowed"):
        DQNConfig(algorithm="double")
    with pytest.raises(ValueError, match=r"unknown config key 'lerning_rate'.*'learning_rate'"):
        DQNConfig().with_overrides(["lerning_rate=0.1"])


def _cartpole_model(cls: type, **kwargs):
    env = gym.make("CartPole-v1")
    return cls("MlpPolicy", env, learning_starts=50, buffer_size=500, batch_size=16,
               train_freq=4, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu", **kwargs)


def test_epsilon_holds_through_the_warm_up_then_falls_linearly():
    model = _cartpole_model(LaneDQN, exploration_steps=100, exploration_final_eps=0.1)
    assert [model.epsilon(t) for t in (0, 49, 50, 100, 150, 10_000)] == pytest.approx(
        [1.0, 1.0, 1.0, 0.55, 0.1, 0.1])
    model.learn(120)
    assert model.exploration_rate == pytest.approx(model.epsilon(120))


def test_original_dqn_uses_the_double_dqn_target_and_mse_without_clipping():
    model = _cartpole_model(OriginalDQN, init_uniform=1e-3, max_grad_norm=1e-9)
    for name, p in model.q_net.named_parameters():
        bound = 0.0 if name.endswith("bias") else 1e-3
        assert float(p.detach().abs().max()) <= bound
    for a, b in zip(model.q_net.parameters(), model.q_net_target.parameters(), strict=True):
        assert torch.equal(a, b)
    model.learn(48)  # fills the buffer, no gradient step yet
    with torch.no_grad():  # make the online and target networks disagree
        for p in model.q_net_target.parameters():
            p.add_(0.05 * torch.randn_like(p))
    state = np.random.get_state()  # noqa: NPY002 (SB3 samples batches from it)
    data = model.replay_buffer.sample(16)
    np.random.set_state(state)  # noqa: NPY002
    with torch.no_grad():
        best = model.q_net(data.next_observations).argmax(dim=1, keepdim=True)
        target = data.rewards + (1 - data.dones) * 0.99 * torch.gather(
            model.q_net_target(data.next_observations), 1, best)
        current = torch.gather(model.q_net(data.observations), 1, data.actions.long())
        expected_loss = float(((current - target) ** 2).mean())
    before = [p.detach().clone() for p in model.q_net.parameters()]
    model.train(1, 16)
    assert model.logger.name_to_value["train/loss"] == pytest.approx(expected_loss, rel=1e-6)
    # max_grad_norm is tiny: SB3's clipping would freeze the weights; the original does not clip
    after = [p.detach() for p in model.q_net.parameters()]
    moved = max(float((p - q).abs().max()) for p, q in zip(after, before, strict=True))
    assert moved > 1e-6
    assert model.learning_time_s > 0


def test_killed_run_resumes_exactly(tmp_path):
    cfg = DQNConfig(**TINY)
    whole = train_dqn(cfg, tmp_path / "whole", 5, progress=False)
    killed = train_dqn(cfg, tmp_path / "cut", 5, progress=False, stop_after=250)
    assert killed["train"]["steps"] < cfg.steps
    with pytest.raises(FileExistsError, match="--resume"):
        train_dqn(cfg, tmp_path / "cut", 5, progress=False)
    resumed = train_dqn(None, tmp_path / "cut", 0, resume=True, progress=False)
    keys = ("steps", "episodes", "first_lap_step", "stable_step", "gradient_steps",
            "laps_completed", "off_track_episodes")
    assert {k: resumed["train"][k] for k in keys} == {k: whole["train"][k] for k in keys}
    assert whole["train"]["gradient_steps"] == (480 - 100) // 4
    assert (tmp_path / "whole" / "episodes.csv").read_text() == (
        tmp_path / "cut" / "episodes.csv").read_text()
    a = LaneDQN.load(tmp_path / "whole" / "model.zip")
    b = LaneDQN.load(tmp_path / "cut" / "model.zip")
    for p, q in zip(a.q_net.parameters(), b.q_net.parameters(), strict=True):
        assert torch.equal(p, q)
    ms = whole["train"]["per_step_ms"]
    assert set(ms) == {"physics", "lidar", "perception", "learning", "other"}
    assert ms["lidar"] > 0 and ms["learning"] > 0


def test_metrics_test_laps_and_a_corrupted_checkpoint(tmp_path):
    cfg = DQNConfig(**{**TINY, "steps": 160})
    metrics = train_dqn(cfg, tmp_path / "run", 1, progress=False)
    assert metrics["controller"] == "dqn" and metrics["perception"] == "occupancy_lane"
    assert metrics["train"]["env_time_s"] == 80.0 and metrics["train"]["steps"] == 160
    test = evaluate_dqn(tmp_path / "run", progress=False, log=lambda _: None)
    assert set(test) >= {"lap_completed", "mean_abs_error_m", "rms_error_m",
                         "max_abs_error_m", "steps"}
    assert len(test["laps"]) == 2 and all(0 < lap["steps"] <= 40 for lap in test["laps"])
    assert test["rms_error_m"] >= test["mean_abs_error_m"] > 0
    on_disk = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert on_disk["test"]["steps"] == test["steps"]
    checkpoint = sorted((tmp_path / "run" / "checkpoints").glob("step_*"))[-1]
    with (checkpoint / "replay_buffer.pkl").open("ab") as fh:
        fh.write(b"x")
    with pytest.raises(CheckpointError, match=r"replay_buffer\.pkl is corrupted"):
        train_dqn(None, tmp_path / "run", 0, resume=True, progress=False)


def test_training_leaves_nothing_in_the_temp_dir(tmp_path, monkeypatch):
    """SB3's default logger would make an empty folder SB3-<time> there at every learn()."""
    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    train_dqn(DQNConfig(**{**TINY, "steps": 160, "checkpoint_every": 80}), tmp_path / "run", 1,
              progress=False)
    assert [p.name for p in temp.glob("SB3-*")] == []


def test_a_capped_episode_is_not_stored_as_a_failure(tmp_path):
    """SB3 stores the step cap as a timeout (done = 0 in the TD target), a lane departure
    as done = 1."""
    cfg = DQNConfig(**{**TINY, "steps": 160, "episode_steps": 7, "learning_starts": 200})
    train_dqn(cfg, tmp_path / "run", 2, progress=False)
    rows = (tmp_path / "run" / "episodes.csv").read_text().splitlines()[1:]
    finished = [row.split(",")[4] for row in rows if row.split(",")[4] != "budget"]
    model = LaneDQN.load(tmp_path / "run" / "model.zip")
    model.load_replay_buffer(sorted((tmp_path / "run" / "checkpoints").glob("step_*"))[-1]
                             / "replay_buffer.pkl")
    buf = model.replay_buffer
    timeouts, dones = buf.timeouts[:buf.pos, 0], buf.dones[:buf.pos, 0]
    assert buf.pos == 160
    assert int(timeouts.sum()) == finished.count("cap") > 10
    assert int(((1 - timeouts) * dones).sum()) == len(finished) - finished.count("cap")


def test_cli_trains_tests_and_resumes_a_dqn_run(tmp_path, capsys):
    from robotics.experiments.cli import main

    run = tmp_path / "run"
    args = ["train", "dqn", "--preset", "original", "--steps", "80", "--seed", "4", "--out",
            str(run), "--no-progress", "--set", "test_episode_steps=10",
            "--set", "checkpoint_every=40", "--set", "learning_starts=20"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "Training DQN (original preset, original algorithm) on scenario1" in out
    assert "Test: laps completed: False" in out and "Figures in" in out
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["controller"] == "dqn" and metrics["preset"] == "original"
    assert metrics["train"]["steps"] == 80 and metrics["test"]["steps"] <= 20
    assert (run / "figures" / "episodes.png").exists()
    assert main(["test", str(run), "--no-progress"]) == 0
    assert main(["train", "--resume", str(run), "--no-progress", "--no-test"]) == 0
    assert "Resuming the DQN run" in capsys.readouterr().out
    assert main(["train", "dqn", "--preset", "fast", "--out", str(tmp_path / "x")]) == 2
    assert "preset 'fast' is not allowed" in capsys.readouterr().err
