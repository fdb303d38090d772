"""Train and test the DQN baseline (stable-baselines3) in a run folder like the R-STDP runs.

``RUN/`` holds::

    config.toml        the run's DQNConfig (every constant)
    metrics.json       the R-STDP runs' keys (robotics.experiments.rstdp_run), controller "dqn"
    episodes.csv       one row per training episode (steps of 0.5 s, return)
    model.zip          the trained SB3 model after the last step
    test_laps.npz      per test lap of direction D (+1, -1): d_D (M,) distance (m),
                       xy_D (M, 2) positions (m)
    checkpoints/       step_NNNNNNNN/ folders: model, replay buffer, env and RNG state
    figures/           PNG figures (robotics.experiments.figures.make_dqn_figures)

Training is SB3's own loop (``DQN.learn``), called once per ``checkpoint_every`` steps with
``reset_num_timesteps=False``; a checkpoint holds what the next call needs to continue
exactly: the model with its optimiser (``model.zip``), the replay buffer, the env's state,
numpy's global generator (SB3 draws ε-greedy decisions and replay batches from it), torch's
generator, the action space's generator, and the episode log. A run killed at any moment
and resumed repeats the steps after its last checkpoint and ends with the same network,
episodes and metrics as the run uninterrupted (``tests/robotics/test_dqn.py``).

Episodes end as in the R-STDP runs (``lap``, ``off_track``, ``cap`` at ``episode_steps``,
``budget``), and ``first_lap_step`` and ``stable_step`` have the same definitions
(:func:`robotics.experiments.run_folder.stable_step`), counted in 0.5 s env steps;
``train.env_time_s`` is the simulated time. SB3 stores a truncated (capped) step with
``done = 0``, so the step cap is not learned as a failure.
"""

from __future__ import annotations

import csv
import pickle
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import gymnasium as gym
    from stable_baselines3.common.callbacks import BaseCallback

from robotics.experiments.config import load_config, save_config
from robotics.experiments.dqn_config import DECISION_S, DQNConfig
from robotics.experiments.run_folder import (
    CheckpointError,
    RunFolder,
    digest_bytes,
    drive_test_lap,
    first_lap_step,
    read_checkpoint,
    stable_step,
    summarize_test_laps,
    write_checkpoint,
)

__all__ = ["EpisodeLog", "evaluate_dqn", "restore_checkpoint", "train_dqn"]

CHECKPOINT_FORMAT = "spikesim-robotics-dqn-checkpoint"
CHECKPOINT_VERSION = 1
EPISODE_KEYS = ["episode", "start_step", "end_step", "steps", "end", "direction",
                "progress_m", "lap_fraction", "mean_abs_error_m", "return"]
_TIMING_KEYS = ("physics", "lidar", "perception", "learning", "other")


class EpisodeLog(gym.Wrapper):
    """The training env as SB3 sees it: scales the reward and logs every episode.

    Parameters
    ----------
    env : LaneKeepingDQNEnv
        The lane env.
    reward_scale : float
        Factor on the env's reward (:meth:`DQNConfig.reward_scale`).
    """

    def __init__(self, env: gym.Env, reward_scale: float = 1.0) -> None:
        super().__init__(env)
        self.reward_scale = float(reward_scale)
        self.step_count = 0
        self.episodes: list[dict[str, Any]] = []
        self.episode_start = 0
        self.abs_error = 0.0
        self.episode_return = 0.0
        self.last_info: dict[str, Any] = {}

    def reset(self, **kwargs: Any) -> tuple[NDArray[np.float32], dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.episode_start = self.step_count
        self.abs_error = 0.0
        self.episode_return = 0.0
        self.last_info = info
        return obs, info

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        reward *= self.reward_scale
        self.step_count += 1
        self.abs_error += abs(info["distance"])
        self.episode_return += reward
        self.last_info = info
        if terminated or truncated:
            self.episodes.append(self.episode_row(
                "off_track" if info["off_track"] else "lap" if info["lap_completed"] else "cap"))
        return obs, reward, terminated, truncated, info

    def episode_row(self, end: str) -> dict[str, Any]:
        """The ``episodes.csv`` row of the current episode, ending with ``end``."""
        steps = self.step_count - self.episode_start
        lap_length = self.env.unwrapped.track.lap_length(self.env.unwrapped.direction)
        progress = float(self.last_info.get("progress", 0.0))
        return {"episode": len(self.episodes) + 1, "start_step": self.episode_start,
                "end_step": self.step_count, "steps": steps, "end": end,
                "direction": int(self.env.unwrapped.direction), "progress_m": progress,
                "lap_fraction": progress / lap_length,
                "mean_abs_error_m": self.abs_error / max(steps, 1),
                "return": self.episode_return}

    def get_state(self) -> dict[str, Any]:
        """The log's and the env's state (JSON-serialisable)."""
        return {"env": self.env.unwrapped.get_state(), "step_count": self.step_count,
                "episodes": self.episodes, "episode_start": self.episode_start,
                "abs_error": self.abs_error, "episode_return": self.episode_return,
                "last_info": {k: self.last_info[k] for k in ("progress",)
                              if k in self.last_info}}

    def set_state(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`get_state`."""
        self.env.unwrapped.set_state(state["env"])
        self.step_count = int(state["step_count"])
        self.episodes = list(state["episodes"])
        self.episode_start = int(state["episode_start"])
        self.abs_error = float(state["abs_error"])
        self.episode_return = float(state["episode_return"])
        self.last_info = dict(state["last_info"])


@dataclass
class DQNTrainingState:
    """What a DQN run keeps beside the model and the env (checkpointed)."""

    seed: int
    timings: dict[str, float] = field(default_factory=lambda: dict.fromkeys(_TIMING_KEYS, 0.0))
    wall_s: float = 0.0


# --- training ------------------------------------------------------------------------------
def _make_env(config: DQNConfig, *, test: bool = False) -> Any:
    from robotics.envs.lane_keeping import LaneKeepingDQNEnv

    return LaneKeepingDQNEnv(**config.env_kwargs(test=test))


def _model_class(config: DQNConfig) -> type:
    from robotics.control.dqn import LaneDQN, OriginalDQN

    return OriginalDQN if config.algorithm == "original" else LaneDQN


def _new_model(config: DQNConfig, vec_env: Any, seed: int) -> Any:
    import torch

    return _model_class(config)(
        "MlpPolicy", vec_env,
        learning_rate=config.learning_rate, buffer_size=config.buffer_size,
        learning_starts=config.learning_starts, batch_size=config.batch_size, tau=config.tau,
        gamma=config.gamma, train_freq=config.train_freq,
        gradient_steps=config.gradient_steps,
        target_update_interval=config.target_update_interval,
        exploration_initial_eps=config.exploration_initial_eps,
        exploration_final_eps=config.exploration_final_eps,
        exploration_steps=config.exploration_steps, init_uniform=config.init_uniform,
        max_grad_norm=config.max_grad_norm,
        policy_kwargs={"net_arch": list(config.net_arch), "activation_fn": torch.nn.ReLU},
        seed=seed, device="cpu", verbose=0,
    )


def train_dqn(
    config: DQNConfig | None,
    out: str | Path,
    seed: int,
    *,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    stop_after: int | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Train the DQN baseline into the run folder ``out``; return ``metrics.json``.

    Parameters are those of :func:`robotics.experiments.rstdp_run.train_rstdp`, except that
    ``stop_after`` stops the run after that many steps *without* a checkpoint, as a kill
    would (for tests of resuming).
    """
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    run = RunFolder(Path(out))
    config, seed = run.start(config, seed, resume=resume, overwrite=overwrite,
                             config_cls=DQNConfig, controller="dqn")
    if config.steps % config.train_freq:
        raise ValueError(f"steps ({config.steps}) must be a multiple of train_freq "
                         f"({config.train_freq})")
    torch.set_num_threads(config.torch_threads)
    env = EpisodeLog(_make_env(config), config.reward_scale())
    vec_env = DummyVecEnv([lambda: env])
    if not resume:
        run.root.mkdir(parents=True, exist_ok=True)
        save_config(config, run.config)
    config_digest = digest_bytes(run.config.read_bytes())
    try:
        if resume:
            model, state = restore_checkpoint(run.latest_checkpoint(), config, config_digest,
                                              env, vec_env)
            log(f"resuming {run.root} at step {model.num_timesteps} of {config.steps}")
        else:
            state = DQNTrainingState(seed=int(seed))
            vec_env.seed(int(seed))
            model = _new_model(config, vec_env, int(seed))
            run.write_metrics(_metrics(config, state, env, model, None))
        _train_loop(config, run, config_digest, state, model, env, progress=progress,
                    stop_after=stop_after)
    finally:
        vec_env.close()
    metrics = _metrics(config, state, env, model, run.read_metrics().get("test"),
                       final=model.num_timesteps >= config.steps)
    run.write_metrics(metrics)
    return metrics


def _train_loop(config: DQNConfig, run: RunFolder, config_digest: str,
                state: DQNTrainingState, model: Any, env: EpisodeLog, *, progress: bool,
                stop_after: int | None) -> None:
    from stable_baselines3.common.logger import Logger

    # SB3's default logger makes an empty folder SB3-<time> in the temp dir at every learn()
    model.set_logger(Logger(folder=None, output_formats=[]))
    callback = _ProgressCallback(config, env, int(model.num_timesteps), progress, stop_after)
    try:
        while model.num_timesteps < config.steps:
            done = model.num_timesteps
            chunk = min(config.checkpoint_every - done % config.checkpoint_every,
                        config.steps - done)
            env.unwrapped.reset_timings()
            model.learning_time_s = 0.0
            t0 = time.perf_counter()
            model.learn(chunk, reset_num_timesteps=False, callback=callback)
            if callback.killed:
                return
            _add_timings(state, env.unwrapped.timings, model.learning_time_s,
                         time.perf_counter() - t0)
            checkpoint = _write_checkpoint(run, config_digest, state, model, env)
            shutil.copyfile(checkpoint / "model.zip", run.model)
            final = model.num_timesteps >= config.steps
            _write_episodes(run, env, final=final)
            run.write_metrics(_metrics(config, state, env, model,
                                       run.read_metrics().get("test"), final=final))
    finally:
        callback.close()


def _add_timings(state: DQNTrainingState, env_times: dict[str, float], learning_s: float,
                 wall_s: float) -> None:
    known = env_times["physics"] + env_times["lidar"] + env_times["perception"] + learning_s
    state.timings["physics"] += env_times["physics"]
    state.timings["lidar"] += env_times["lidar"]
    state.timings["perception"] += env_times["perception"]
    state.timings["learning"] += learning_s
    state.timings["other"] += max(wall_s - known, 0.0)
    state.wall_s += wall_s


class _ProgressCallback(BaseCallback):
    """SB3 callback: a tqdm bar (steps, episodes, ε, last episode) and the tests' kill switch."""

    def __init__(self, config: DQNConfig, env: EpisodeLog, initial: int, progress: bool,
                 stop_after: int | None) -> None:
        super().__init__()
        self.env_log = env
        self.stop_after = stop_after
        self.killed = False
        self.bar = None
        if progress:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=config.steps, initial=initial, unit="step", desc="train DQN",
                            dynamic_ncols=True, mininterval=0.5)

    def _on_step(self) -> bool:
        n = self.model.num_timesteps
        if self.bar is not None and (n - self.bar.n >= 100 or n == self.bar.total):
            self.bar.update(n - self.bar.n)
            last = self.env_log.episodes[-1] if self.env_log.episodes else None
            self.bar.set_postfix(episode=len(self.env_log.episodes) + 1,
                                 eps=f"{self.model.exploration_rate:.2f}",
                                 last=f"{last['steps']} {last['end']}" if last else "-",
                                 refresh=False)
        if self.stop_after is not None and n >= self.stop_after:
            self.killed = True
            return False
        return True

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _write_episodes(run: RunFolder, env: EpisodeLog, *, final: bool) -> None:
    rows = list(env.episodes)
    if final and env.step_count > env.episode_start:
        rows.append(env.episode_row("budget"))
    tmp = run.episodes.with_name(run.episodes.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=EPISODE_KEYS)
        writer.writeheader()
        writer.writerows(rows)
    tmp.replace(run.episodes)


def _metrics(config: DQNConfig, state: DQNTrainingState, env: EpisodeLog, model: Any,
             test: dict[str, Any] | None, *, final: bool = False) -> dict[str, Any]:
    steps = int(model.num_timesteps)
    episodes = list(env.episodes)
    if final and env.step_count > env.episode_start:
        episodes.append(env.episode_row("budget"))
    per_step = {k: 1e3 * v / max(steps, 1) for k, v in state.timings.items()}
    return {
        "controller": "dqn",
        "scenario": config.scenario,
        "perception": config.perception,
        "preset": config.preset,
        "seed": state.seed,
        "train": {
            "steps": steps,
            "target_steps": config.steps,
            "episodes": len(episodes),
            "first_lap_step": first_lap_step(episodes),
            "first_lap_episode": next((e["episode"] for e in episodes if e["end"] == "lap"),
                                      None),
            "stable_step": stable_step(episodes),
            "laps_completed": sum(e["end"] == "lap" for e in episodes),
            "off_track_episodes": sum(e["end"] == "off_track" for e in episodes),
            "env_time_s": steps * DECISION_S,
            "step_s": DECISION_S,
            "wall_s": state.wall_s,
            "startup_s": 0.0,
            "steps_per_s": steps / state.wall_s if state.wall_s > 0 else None,
            "per_step_ms": per_step,
            "exploration_rate": float(model.exploration_rate),
            "gradient_steps": int(model._n_updates),
        },
        "test": test,
    }


# --- checkpoints -----------------------------------------------------------------------------
def _write_checkpoint(run: RunFolder, config_digest: str, state: DQNTrainingState,
                      model: Any, env: EpisodeLog) -> Path:
    """Write ``checkpoints/step_N``: model, replay buffer, env and random generators."""
    import torch

    def write_files(folder: Path) -> list[str]:
        model.save(folder / "model.zip")
        model.save_replay_buffer(folder / "replay_buffer.pkl")
        return ["model.zip", "replay_buffer.pkl"]

    np_state = np.random.get_state()  # noqa: NPY002 (SB3 draws from the legacy global)
    payload = {
        "training": asdict(state),
        "env": env.get_state(),
        "numpy_global": [np_state[0], np_state[1].tolist(), *np_state[2:]],
        "torch": torch.get_rng_state().tolist(),
        "action_space": model.action_space.np_random.bit_generator.state,
    }
    return write_checkpoint(run, int(model.num_timesteps), CHECKPOINT_FORMAT,
                            CHECKPOINT_VERSION, config_digest, payload, write_files)


def restore_checkpoint(path: Path, config: DQNConfig, config_digest: str, env: EpisodeLog,
                       vec_env: Any) -> tuple[Any, DQNTrainingState]:
    """Load a DQN checkpoint folder: the model (with ``vec_env``), its buffer, the env, RNGs.

    Raises
    ------
    CheckpointError
        When the checkpoint is corrupted, foreign or of another configuration
        (:func:`robotics.experiments.run_folder.read_checkpoint`).
    """
    import torch

    payload = read_checkpoint(path, CHECKPOINT_FORMAT, CHECKPOINT_VERSION, config_digest,
                              "a DQN")
    model = _model_class(config).load(path / "model.zip", env=vec_env, device="cpu",
                                      force_reset=False)  # keep the saved last observation
    try:
        model.load_replay_buffer(path / "replay_buffer.pkl")
    except (pickle.UnpicklingError, EOFError) as exc:
        raise CheckpointError(f"{path}: the replay buffer cannot be read ({exc})") from None
    env.set_state(payload["env"])
    name, keys, pos, has_gauss, cached = payload["numpy_global"]
    np.random.set_state((name, np.asarray(keys, dtype=np.uint32), pos, has_gauss, cached))  # noqa: NPY002
    torch.set_rng_state(torch.tensor(payload["torch"], dtype=torch.uint8))
    model.action_space.np_random.bit_generator.state = payload["action_space"]
    return model, DQNTrainingState(**payload["training"])


# --- test laps ---------------------------------------------------------------------------------
def evaluate_dqn(run_dir: str | Path, *, progress: bool = True,
                 log: Callable[[str], None] = print) -> dict[str, Any]:
    """Drive one test lap per driving direction with the greedy trained policy.

    Writes ``test_laps.npz`` and the ``test`` section of ``metrics.json`` (the R-STDP runs'
    keys); returns that section. A lap ends at the lap line, a lane departure or the guard
    ``test_episode_steps``.
    """
    import torch

    run = RunFolder(Path(run_dir))
    model_path = run.model
    if not model_path.exists():
        raise FileNotFoundError(
            f"{run.root} has no trained model (model.zip); train it first with "
            "`python -m robotics train dqn ... --out RUN`"
        )
    config = load_config(run.config, DQNConfig)
    metrics = run.read_metrics()
    seed = int(metrics.get("seed", 0))
    torch.set_num_threads(config.torch_threads)
    model = _model_class(config).load(model_path, device="cpu")
    env = _make_env(config, test=True)
    laps: dict[str, NDArray[np.float64]] = {}
    driven = []
    try:
        for direction in env.track.directions:
            d, xy, end = drive_test_lap(
                env, direction, seed, lambda obs, _: int(model.predict(obs, deterministic=True)[0]),
                progress=progress, refresh_every=10)
            laps[f"d_{direction:+d}"] = d
            laps[f"xy_{direction:+d}"] = xy
            driven.append((direction, d, end))
            log(f"test lap, direction {direction:+d}: {end} after {len(d)} steps, "
                f"e = {float(np.mean(np.abs(d))) if len(d) else float('nan'):.4f} m")
    finally:
        env.close()
    np.savez(run.test_laps, **laps)
    test = {**summarize_test_laps(driven), "step_s": DECISION_S, "plastic": False}
    metrics["test"] = test
    run.write_metrics(metrics)
    return test
