"""Train and test the R-STDP controller; every run lives in one run folder.

``RUN/`` holds::

    config.toml        the run's RSTDPConfig (every constant)
    metrics.json       controller, scenario, perception, seed, train.*, test.*
    episodes.csv       one row per training episode
    weights.npz        the weight history: steps (K,), weights (K, 2, rows, cols) in pA
    network.npz        the trained network (spikesim snapshot) after the last step
    test_laps.npz      per test lap of direction D (+1, -1): d_D (M,) distance (m),
                       xy_D (M, 2) positions (m)
    checkpoints/       step_NNNNNNNN/ folders, the whole state every checkpoint_every steps
    figures/           PNG figures (robotics.experiments.figures)

The training loop per 50 ms step: the network gets the state and the reward of the previous
step (:meth:`RSTDPNetwork.step`), the steering model turns its two spike counts into wheel
speeds, the env drives them. When an episode ends, the step that ended it still trains on
its state and reward (``deliver_terminal_reward``); then the env resets (the driving
direction alternates), the steering model forgets its command, the reward restarts at the
reset pose's distance, and the network keeps its weights and traces.

Definitions used in ``metrics.json``:

* an episode *completes its lap* when the robot drives one full lap; it *fails* when it
  leaves the lane (``|d|`` > reset distance); it is *capped* at ``episode_steps``; the last
  episode is *cut* by the training budget;
* ``first_lap_step``: the training step (1-based count of env steps) at which the first
  episode completed its lap, or null;
* ``stable_step``: the step after which no episode failed any more, i.e. the step at which
  the episode after the last failure began (0 if none failed), provided at least one
  episode after it completed its lap or reached the cap; null otherwise;
* ``train.wall_s`` is the wall-clock time of the training loop; ``train.startup_s`` the part
  of it spent in the first control step of each session (spikesim loads its compiled
  kernels there, and compiles them on a machine's first run), which ``per_step_ms`` leaves
  out;
* ``test.mean_abs_error_m`` is the thesis's e (mean ``|d|`` over every step of the test laps),
  ``test.rms_error_m`` its "MSE" column (the root of the mean of d²).
"""

from __future__ import annotations

import csv
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra
from robotics.control.rstdp import RSTDPNetwork
from robotics.control.steering import SteeringWheel
from robotics.experiments.config import RSTDPConfig, load_config, save_config
from robotics.experiments.run_folder import (
    RunFolder,
    digest_bytes,
    drive_test_lap,
    first_lap_step,
    read_checkpoint,
    stable_step,
    summarize_test_laps,
    write_checkpoint,
)

__all__ = ["TrainingState", "evaluate_rstdp", "restore_checkpoint", "train_rstdp"]

CHECKPOINT_FORMAT = "spikesim-robotics-rstdp-checkpoint"
CHECKPOINT_VERSION = 1
_TIMING_KEYS = ("physics", "lidar", "perception", "snn", "other")


@dataclass
class TrainingState:
    """Everything of a training run that is not the network or the env (checkpointed)."""

    seed: int
    step: int = 0
    episodes: list[dict[str, Any]] = field(default_factory=list)
    episode_start: int = 0
    episode_abs_error: float = 0.0
    episode_spikes: int = 0
    reward: float = 0.0
    observation: list[float] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=lambda: dict.fromkeys(_TIMING_KEYS, 0.0))
    wall_s: float = 0.0
    startup_s: float = 0.0
    weight_steps: list[int] = field(default_factory=list)
    weight_rows: list[list[float]] = field(default_factory=list)


# --- training ------------------------------------------------------------------------------
def _make_env(config: RSTDPConfig, *, test: bool = False) -> Any:
    from robotics.envs.lane_keeping import LaneKeepingSNNEnv

    return LaneKeepingSNNEnv(**config.env_kwargs(test=test))


def train_rstdp(
    config: RSTDPConfig | None,
    out: str | Path,
    seed: int,
    *,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    stop_after: int | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Train the R-STDP controller into the run folder ``out``; return ``metrics.json``.

    Parameters
    ----------
    config : RSTDPConfig or None
        The run's constants; None (or ignored) on resume, which reads the folder's
        ``config.toml``.
    out : path
        Run folder; must not hold a run yet unless ``resume``.
    seed : int
        Fixes every random stream (spikesim's kernel and the env); ignored on resume.
    resume : bool
        Continue the run in ``out`` from its latest checkpoint (the same weights and
        metrics as the run uninterrupted, wall-clock times aside).
    overwrite : bool
        Replace a run already in ``out`` (a folder with a ``config.toml``).
    progress : bool
        Show a progress bar (tqdm) with steps, episodes, lap progress and distance error.
    stop_after : int, optional
        Stop (after writing a checkpoint) once this many steps are done, as if killed; for
        tests of resuming.
    log : callable
        Receives one-line status messages.
    """
    run = RunFolder(Path(out))
    config, seed = run.start(config, seed, resume=resume, overwrite=overwrite,
                             config_cls=RSTDPConfig, controller="rstdp")
    network = RSTDPNetwork(config.network_config(), seed=seed)
    steering = SteeringWheel(config.steering_config())
    env = _make_env(config)
    if not resume:
        run.root.mkdir(parents=True, exist_ok=True)
        save_config(config, run.config)
    config_digest = digest_bytes(run.config.read_bytes())
    try:
        if resume:
            state = restore_checkpoint(run.latest_checkpoint(), config_digest, network,
                                       steering, env)
            log(f"resuming {run.root} at step {state.step} of {config.steps}")
        else:
            state = TrainingState(seed=int(seed))
            obs, info = env.reset(seed=int(seed))
            state.observation = obs.ravel().tolist()
            state.reward = float(info["distance"])
            run.write_metrics(_metrics(config, state, env, None))
        _train_loop(config, run, config_digest, state, network, steering, env,
                    progress=progress, stop_after=stop_after)
    finally:
        env.close()
    metrics = _metrics(config, state, env, run.read_metrics().get("test"))
    run.write_metrics(metrics)
    return metrics


def _train_loop(
    config: RSTDPConfig,
    run: RunFolder,
    config_digest: str,
    state: TrainingState,
    network: RSTDPNetwork,
    steering: SteeringWheel,
    env: Any,
    *,
    progress: bool,
    stop_after: int | None,
) -> None:
    bar = _progress_bar(config.steps, state.step) if progress else None
    lap_length = env.track.lap_length(env.direction)
    env.reset_timings()
    obs = np.asarray(state.observation, dtype=np.float32)
    session_start = time.perf_counter()
    snn_time = 0.0
    last_update = state.step
    first_step = True
    startup_mark = state.startup_s
    try:
        while state.step < config.steps:
            t0 = time.perf_counter()
            n_left, n_right = network.step(obs, state.reward)
            if first_step:  # loads (or, once per machine, compiles) the kernels: kept apart
                state.startup_s += time.perf_counter() - t0
                first_step = False
            else:
                snn_time += time.perf_counter() - t0
            omega = steering(n_left, n_right)
            obs, reward, terminated, truncated, info = env.step(np.asarray(omega, np.float32))
            state.step += 1
            state.reward = float(reward)
            state.episode_abs_error += abs(reward)
            state.episode_spikes += n_left + n_right
            if state.step % config.weight_record_every == 0:
                state.weight_steps.append(state.step)
                state.weight_rows.append(network.weights().ravel().tolist())
            budget_done = state.step >= config.steps
            if terminated or truncated or budget_done:
                end = ("off_track" if info["off_track"] else "lap" if info["lap_completed"]
                       else "cap" if truncated else "budget")
                if end != "budget" and config.deliver_terminal_reward:
                    t0 = time.perf_counter()
                    network.step(obs, state.reward)
                    snn_time += time.perf_counter() - t0
                _close_episode(state, end, info, lap_length, env.direction)
                if end != "budget":
                    obs, info = env.reset()
                    lap_length = env.track.lap_length(env.direction)
                    steering.reset()
                    state.reward = float(info["distance"])
                    state.episode_start = state.step
            if bar is not None and (state.step - last_update >= 50 or budget_done):
                lane = env.lane_state
                bar.update(state.step - last_update)
                last_update = state.step
                bar.set_postfix(episode=len(state.episodes) + (not budget_done),
                                lap=f"{100 * lane.progress / lap_length:.0f}%",
                                d=f"{lane.lateral:+.3f}m", refresh=False)
            checkpoint_due = state.step % config.checkpoint_every == 0
            stopping = stop_after is not None and state.step >= stop_after
            if checkpoint_due or budget_done or stopping:
                state.observation = obs.ravel().tolist()
                _add_timings(state, env, snn_time, time.perf_counter() - session_start,
                             startup_mark)
                startup_mark = state.startup_s
                env.reset_timings()
                snn_time = 0.0
                session_start = time.perf_counter()
                checkpoint = _write_checkpoint(run, config_digest, state, network, steering,
                                               env)
                _write_outputs(config, run, state, network, env, checkpoint)
                if stopping and not budget_done:
                    return
    finally:
        if bar is not None:
            bar.close()


def _close_episode(state: TrainingState, end: str, info: dict[str, Any], lap_length: float,
                   direction: int) -> None:
    steps = state.step - state.episode_start
    state.episodes.append({
        "episode": len(state.episodes) + 1,
        "start_step": state.episode_start,
        "end_step": state.step,
        "steps": steps,
        "end": end,
        "direction": int(direction),
        "progress_m": float(info["progress"]),
        "lap_fraction": float(info["progress"]) / lap_length,
        "mean_abs_error_m": state.episode_abs_error / max(steps, 1),
        "spikes_per_step": state.episode_spikes / max(steps, 1),
    })
    state.episode_abs_error = 0.0
    state.episode_spikes = 0


def _add_timings(state: TrainingState, env: Any, snn_s: float, wall_s: float,
                 startup_before: float) -> None:
    t = env.timings
    state.timings["physics"] += t["physics"]
    state.timings["lidar"] += t["lidar"]
    state.timings["perception"] += t["perception"]
    state.timings["snn"] += snn_s
    known = t["physics"] + t["lidar"] + t["perception"] + snn_s
    state.timings["other"] += max(wall_s - known - (state.startup_s - startup_before), 0.0)
    state.wall_s += wall_s


def _progress_bar(total: int, initial: int) -> Any:
    with needs_extra(__name__):
        from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit="step", desc="train R-STDP",
                dynamic_ncols=True, mininterval=0.5)


# --- metrics and outputs ---------------------------------------------------------------------
def _metrics(config: RSTDPConfig, state: TrainingState, env: Any,
             test: dict[str, Any] | None) -> dict[str, Any]:
    steps = max(state.step, 1)
    per_step = {k: 1e3 * v / steps for k, v in state.timings.items()}
    done = [e for e in state.episodes if e["end"] != "budget"]
    return {
        "controller": "rstdp",
        "scenario": config.scenario,
        "perception": config.perception,
        "preset": config.preset,
        "seed": state.seed,
        "train": {
            "steps": state.step,
            "target_steps": config.steps,
            "episodes": len(state.episodes),
            "first_lap_step": first_lap_step(state.episodes),
            "first_lap_episode": next((e["episode"] for e in state.episodes
                                       if e["end"] == "lap"), None),
            "stable_step": stable_step(state.episodes),
            "laps_completed": sum(e["end"] == "lap" for e in state.episodes),
            "off_track_episodes": sum(e["end"] == "off_track" for e in done),
            "env_time_s": state.step * 0.05,
            "wall_s": state.wall_s,
            "startup_s": state.startup_s,
            "steps_per_s": state.step / state.wall_s if state.wall_s > 0 else None,
            "per_step_ms": per_step,
        },
        "test": test,
    }


def _write_outputs(config: RSTDPConfig, run: RunFolder, state: TrainingState,
                   network: RSTDPNetwork, env: Any, checkpoint: Path) -> None:
    """Rewrite every derived file of the run folder from the state (idempotent)."""
    shutil.copyfile(checkpoint / "network.npz", run.network)  # saved once, in the checkpoint
    rows, cols = config.state_shape
    weights = np.asarray(state.weight_rows, dtype=np.float64).reshape(-1, 2, rows, cols)
    np.savez(run.weights, steps=np.asarray(state.weight_steps, dtype=np.int64),
             weights=weights, final=network.weights().reshape(2, rows, cols))
    keys = ["episode", "start_step", "end_step", "steps", "end", "direction", "progress_m",
            "lap_fraction", "mean_abs_error_m", "spikes_per_step"]
    tmp = run.episodes.with_name(run.episodes.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        writer.writerows(state.episodes)
    tmp.replace(run.episodes)
    run.write_metrics(_metrics(config, state, env, run.read_metrics().get("test")))


# --- checkpoints -----------------------------------------------------------------------------
def _write_checkpoint(run: RunFolder, config_digest: str, state: TrainingState,
                      network: RSTDPNetwork, steering: SteeringWheel, env: Any) -> Path:
    """Write ``checkpoints/step_N``: the network snapshot and the rest of the state."""
    def write_files(folder: Path) -> list[str]:
        network.save(folder / "network.npz")
        return ["network.npz"]

    payload = {"training": asdict(state), "steering": steering.state_dict(),
               "env": env.get_state()}
    return write_checkpoint(run, state.step, CHECKPOINT_FORMAT, CHECKPOINT_VERSION,
                            config_digest, payload, write_files)


def restore_checkpoint(path: Path, config_digest: str, network: RSTDPNetwork,
                       steering: SteeringWheel, env: Any) -> TrainingState:
    """Load a checkpoint folder into the network, steering model and env; return the state.

    Raises
    ------
    CheckpointError
        When the checkpoint is corrupted, foreign or of another configuration
        (:func:`robotics.experiments.run_folder.read_checkpoint`).
    """
    payload = read_checkpoint(path, CHECKPOINT_FORMAT, CHECKPOINT_VERSION, config_digest,
                              "an R-STDP")
    network.load(path / "network.npz")
    steering.load_state_dict(payload["steering"])
    env.set_state(payload["env"])
    return TrainingState(**payload["training"])


# --- test laps ---------------------------------------------------------------------------------
def evaluate_rstdp(run_dir: str | Path, *, progress: bool = True,
               log: Callable[[str], None] = print) -> dict[str, Any]:
    """Drive one test lap per driving direction with the trained network (no step cap).

    Plasticity is frozen unless the config's ``test_plastic``; every lap starts from the
    trained network. Writes ``test_laps.npz`` and the ``test`` section of ``metrics.json``;
    returns that section.
    """
    run = RunFolder(Path(run_dir))
    if not run.network.exists():
        raise FileNotFoundError(
            f"{run.root} has no trained network (network.npz); train it first with "
            "`python -m robotics train rstdp ... --out RUN`"
        )
    config = load_config(run.config)
    metrics = run.read_metrics()
    seed = int(metrics.get("seed", 0))
    network = RSTDPNetwork(config.network_config(), seed=seed)
    steering = SteeringWheel(config.steering_config())
    env = _make_env(config, test=True)
    laps: dict[str, NDArray[np.float64]] = {}
    driven = []
    try:
        for direction in env.track.directions:
            network.load(run.network)
            network.plastic = config.test_plastic
            steering.reset()
            def act(obs: Any, info: dict[str, Any]) -> NDArray[np.float32]:
                # the network gets the previous step's reward: the distance after it
                return np.asarray(steering(*network.step(obs, info["distance"])), np.float32)

            d, xy, end = drive_test_lap(env, direction, seed, act, progress=progress)
            laps[f"d_{direction:+d}"] = d
            laps[f"xy_{direction:+d}"] = xy
            driven.append((direction, d, end))
            log(f"test lap, direction {direction:+d}: {end} after {len(d)} steps, "
                f"e = {float(np.mean(np.abs(d))) if len(d) else float('nan'):.4f} m")
    finally:
        env.close()
    np.savez(run.test_laps, **laps)
    test = {**summarize_test_laps(driven), "plastic": bool(config.test_plastic)}
    metrics["test"] = test
    run.write_metrics(metrics)
    return test
