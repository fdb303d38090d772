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
  leaves the lane (|d| > reset distance); it is *capped* at ``episode_steps``; the last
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
* ``test.mean_abs_error_m`` is the thesis's e (mean |d| over every step of the test laps),
  ``test.rms_error_m`` its "MSE" column (the root of the mean of d²).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics.control.rstdp import RSTDPNetwork
from robotics.control.steering import SteeringWheel
from robotics.experiments.config import RSTDPConfig, load_config, save_config

__all__ = ["RunFolder", "TrainingState", "evaluate_rstdp", "train_rstdp"]

CHECKPOINT_FORMAT = "spikesim-robotics-rstdp-checkpoint"
CHECKPOINT_VERSION = 1
_TIMING_KEYS = ("physics", "lidar", "perception", "snn", "other")


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: missing, corrupted, foreign or of another run."""


@dataclass
class RunFolder:
    """Paths of a run folder (see the module docstring)."""

    root: Path

    def __post_init__(self) -> None:
        self.root = Path(self.root)

    @property
    def config(self) -> Path:
        return self.root / "config.toml"

    @property
    def metrics(self) -> Path:
        return self.root / "metrics.json"

    @property
    def episodes(self) -> Path:
        return self.root / "episodes.csv"

    @property
    def weights(self) -> Path:
        return self.root / "weights.npz"

    @property
    def network(self) -> Path:
        return self.root / "network.npz"

    @property
    def test_laps(self) -> Path:
        return self.root / "test_laps.npz"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def figures(self) -> Path:
        return self.root / "figures"

    def read_metrics(self) -> dict[str, Any]:
        """``metrics.json`` as a dict (empty when absent)."""
        if not self.metrics.exists():
            return {}
        return json.loads(self.metrics.read_text())

    def write_metrics(self, metrics: dict[str, Any]) -> None:
        _write_atomic(self.metrics, json.dumps(metrics, indent=2) + "\n")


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
    if resume:
        if not run.config.exists():
            raise CheckpointError(f"{run.root} holds no run to resume (no config.toml)")
        config = load_config(run.config)
        seed = int(run.read_metrics().get("seed", seed))
    elif config is None:
        raise ValueError("train_rstdp needs a config unless it resumes a run")
    elif run.config.exists() and overwrite:
        shutil.rmtree(run.root)
    elif run.config.exists():
        raise FileExistsError(
            f"{run.root} already holds a run; pick another --out or resume it with "
            f"`python -m robotics train --resume {run.root}`"
        )
    if not (isinstance(seed, int) and seed >= 0):
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    network = RSTDPNetwork(config.network_config(), seed=seed)
    steering = SteeringWheel(config.steering_config())
    env = _make_env(config)
    if not resume:
        run.root.mkdir(parents=True, exist_ok=True)
        save_config(config, run.config)
    config_digest = _digest_bytes(run.config.read_bytes())
    try:
        if resume:
            state = _restore_latest(run, config_digest, network, steering, env)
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
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit="step", desc="train R-STDP",
                dynamic_ncols=True, mininterval=0.5)


# --- metrics and outputs ---------------------------------------------------------------------
def first_lap_step(episodes: list[dict[str, Any]]) -> int | None:
    """End step of the first episode that completed its lap, or None."""
    return next((e["end_step"] for e in episodes if e["end"] == "lap"), None)


def stable_step(episodes: list[dict[str, Any]]) -> int | None:
    """Start step of the episode after the last failure (module docstring), or None."""
    last_fail = max((i for i, e in enumerate(episodes) if e["end"] == "off_track"), default=-1)
    after = episodes[last_fail + 1:]
    if not any(e["end"] in ("lap", "cap") for e in after):
        return None
    return int(after[0]["start_step"])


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
def _digest_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def _write_checkpoint(run: RunFolder, config_digest: str, state: TrainingState,
                      network: RSTDPNetwork, steering: SteeringWheel, env: Any) -> Path:
    """Write ``checkpoints/step_N`` (network, state, manifest) atomically; keep the last two."""
    run.checkpoints.mkdir(exist_ok=True)
    final = run.checkpoints / f"step_{state.step:08d}"
    tmp = run.checkpoints / f".tmp_step_{state.step:08d}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    network.save(tmp / "network.npz")
    payload = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "config_sha256": config_digest,
        "training": asdict(state),
        "steering": steering.state_dict(),
        "env": env.get_state(),
    }
    (tmp / "state.json").write_text(json.dumps(payload))
    manifest = {name: _digest_bytes((tmp / name).read_bytes())
                for name in ("network.npz", "state.json")}
    (tmp / "manifest.json").write_text(json.dumps({"format": CHECKPOINT_FORMAT,
                                                   "files": manifest}))
    shutil.rmtree(final, ignore_errors=True)
    tmp.replace(final)
    for old in sorted(run.checkpoints.glob("step_*"))[:-2]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def _restore_latest(run: RunFolder, config_digest: str, network: RSTDPNetwork,
                    steering: SteeringWheel, env: Any) -> TrainingState:
    candidates = sorted(run.checkpoints.glob("step_*")) if run.checkpoints.exists() else []
    if not candidates:
        raise CheckpointError(f"{run.root} has no checkpoint to resume from ({run.checkpoints})")
    return restore_checkpoint(candidates[-1], config_digest, network, steering, env)


def restore_checkpoint(path: Path, config_digest: str, network: RSTDPNetwork,
                       steering: SteeringWheel, env: Any) -> TrainingState:
    """Load a checkpoint folder into the network, steering model and env; return the state.

    Raises
    ------
    CheckpointError
        When a file is missing or its digest does not match the manifest (corrupted), when
        the folder is not an R-STDP checkpoint of this format (foreign), or when it belongs
        to another configuration.
    """
    try:
        manifest = json.loads((path / "manifest.json").read_text())
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"{path}: no readable manifest.json ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path} is not an R-STDP checkpoint (format "
                              f"{manifest.get('format') if isinstance(manifest, dict) else '?'})")
    for name, digest in manifest.get("files", {}).items():
        file = path / name
        if not file.exists():
            raise CheckpointError(f"{path}: {name} is missing")
        if _digest_bytes(file.read_bytes()) != digest:
            raise CheckpointError(f"{path}: {name} is corrupted (its SHA-256 does not match "
                                  "the manifest)")
    payload = json.loads((path / "state.json").read_text())
    if payload.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {payload.get('version')!r}, this "
                              f"code reads version {CHECKPOINT_VERSION}")
    if payload.get("config_sha256") != config_digest:
        raise CheckpointError(f"{path} belongs to another configuration (config.toml changed "
                              "since it was written)")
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
    summary = []
    all_d: list[NDArray[np.float64]] = []
    try:
        for direction in env.track.directions:
            network.load(run.network)
            network.plastic = config.test_plastic
            steering.reset()
            d, xy, end = _drive_test_lap(config, network, steering, env, direction, seed,
                                         progress)
            laps[f"d_{direction:+d}"] = d
            laps[f"xy_{direction:+d}"] = xy
            all_d.append(d)
            summary.append({"direction": direction, "steps": len(d), "end": end,
                            "mean_abs_error_m": float(np.mean(np.abs(d))) if len(d) else None,
                            "rms_error_m": float(np.sqrt(np.mean(d**2))) if len(d) else None})
            log(f"test lap, direction {direction:+d}: {end} after {len(d)} steps, "
                f"e = {summary[-1]['mean_abs_error_m']:.4f} m")
    finally:
        env.close()
    np.savez(run.test_laps, **laps)
    d_all = np.concatenate(all_d)
    test = {
        "lap_completed": all(s["end"] == "lap" for s in summary),
        "mean_abs_error_m": float(np.mean(np.abs(d_all))),
        "rms_error_m": float(np.sqrt(np.mean(d_all**2))),
        "max_abs_error_m": float(np.max(np.abs(d_all))),
        "steps": len(d_all),
        "plastic": bool(config.test_plastic),
        "laps": summary,
    }
    metrics["test"] = test
    run.write_metrics(metrics)
    return test


def _drive_test_lap(config: RSTDPConfig, network: RSTDPNetwork, steering: SteeringWheel,
                    env: Any, direction: int, seed: int, progress: bool,
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    obs, info = env.reset(seed=seed, options={"direction": direction})
    reward = float(info["distance"])
    lap_length = env.track.lap_length(direction)
    d: list[float] = []
    xy: list[tuple[float, float]] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=round(lap_length, 2), unit="m", desc=f"test lap {direction:+d}",
                   dynamic_ncols=True, mininterval=0.5, bar_format="{l_bar}{bar}| {n:.1f}/"
                   "{total:.1f} m {postfix}")
    end = "cap"
    try:
        while True:
            omega = steering(*network.step(obs, reward))
            obs, reward, terminated, truncated, info = env.step(np.asarray(omega, np.float32))
            d.append(float(reward))
            xy.append(info["pose"][:2])
            if bar is not None and len(d) % 50 == 0:
                bar.n = min(max(info["progress"], 0.0), lap_length)
                bar.set_postfix_str(f"d={reward:+.3f} m")
                bar.refresh()
            if terminated or truncated:
                end = ("off_track" if info["off_track"] else "lap" if info["lap_completed"]
                       else "cap")
                break
    finally:
        if bar is not None:
            bar.n = min(max(info["progress"], 0.0), lap_length)
            bar.close()
    if not math.isfinite(sum(d)):
        raise RuntimeError("the test lap produced a non-finite distance")
    return np.asarray(d), np.asarray(xy, dtype=np.float64).reshape(-1, 2), end
