"""What every run folder shares, whatever the controller: paths, checkpoints, milestones,
test-lap summaries, and the train + test job that the table and the comparison run.

A checkpoint is a folder ``RUN/checkpoints/step_NNNNNNNN/`` with the controller's files, a
``state.json`` (format, version, the SHA-256 of the run's ``config.toml`` and the
controller's payload) and a ``manifest.json`` with the SHA-256 of every file. It is written
under a temporary name and renamed, so a kill leaves either the whole folder or none; the
last two are kept.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra
from robotics.experiments.config import load_config

__all__ = [
    "CheckpointError",
    "RunFolder",
    "drive_test_lap",
    "first_lap_step",
    "read_checkpoint",
    "run_job",
    "stable_step",
    "summarize_test_laps",
    "write_checkpoint",
]


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: missing, corrupted, foreign or of another run."""


@dataclass
class RunFolder:
    """Paths of a run folder (see :mod:`robotics.experiments.rstdp_run` and ``dqn_run``)."""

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
    def model(self) -> Path:
        return self.root / "model.zip"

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
        write_atomic(self.metrics, json.dumps(metrics, indent=2) + "\n")

    def start(self, config: Any, seed: int, *, resume: bool, overwrite: bool,
              config_cls: type, controller: str) -> tuple[Any, int]:
        """Check the folder for a new run or a resume; return the run's (config, seed).

        On resume both come from the folder (``config.toml``, ``metrics.json``); a new run
        needs ``config`` and may replace a run already there only with ``overwrite``.
        """
        if resume:
            if not self.config.exists():
                raise CheckpointError(f"{self.root} holds no run to resume (no config.toml)")
            config = load_config(self.config, config_cls)
            seed = int(self.read_metrics().get("seed", seed))
        elif config is None:
            raise ValueError(f"train_{controller} needs a config unless it resumes a run")
        elif self.config.exists() and overwrite:
            shutil.rmtree(self.root)
        elif self.config.exists():
            raise FileExistsError(
                f"{self.root} already holds a run; pick another --out or resume it with "
                f"`python -m robotics train --resume {self.root}`"
            )
        if not (isinstance(seed, int) and seed >= 0):
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        return config, seed

    def latest_checkpoint(self) -> Path:
        """The newest checkpoint folder; :class:`CheckpointError` when there is none."""
        found = sorted(self.checkpoints.glob("step_*")) if self.checkpoints.exists() else []
        if not found:
            raise CheckpointError(
                f"{self.root} has no checkpoint to resume from ({self.checkpoints})")
        return found[-1]


def digest_bytes(data: bytes) -> str:
    """SHA-256 of ``data`` as hex."""
    return hashlib.sha256(data).hexdigest()


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def write_checkpoint(run: RunFolder, step: int, fmt: str, version: int, config_digest: str,
                     payload: dict[str, Any], write_files: Callable[[Path], Sequence[str]],
                     ) -> Path:
    """Write ``checkpoints/step_<step>`` atomically and keep the last two; return it.

    ``write_files(folder)`` writes the controller's files into the folder and returns their
    names; ``payload`` goes into ``state.json``.
    """
    run.checkpoints.mkdir(exist_ok=True)
    final = run.checkpoints / f"step_{step:08d}"
    tmp = run.checkpoints / f".tmp_step_{step:08d}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    names = [*write_files(tmp), "state.json"]
    state = {"format": fmt, "version": version, "config_sha256": config_digest, **payload}
    (tmp / "state.json").write_text(json.dumps(state))
    manifest = {name: digest_bytes((tmp / name).read_bytes()) for name in names}
    (tmp / "manifest.json").write_text(json.dumps({"format": fmt, "files": manifest}))
    shutil.rmtree(final, ignore_errors=True)
    tmp.replace(final)
    for old in sorted(run.checkpoints.glob("step_*"))[:-2]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def read_checkpoint(path: Path, fmt: str, version: int, config_digest: str,
                    kind: str) -> dict[str, Any]:
    """Check a checkpoint folder and return its ``state.json``.

    Raises
    ------
    CheckpointError
        When a file is missing or its digest does not match the manifest (corrupted), when
        the folder is not a ``kind`` checkpoint of this format (foreign), or when it belongs
        to another configuration.
    """
    try:
        manifest = json.loads((path / "manifest.json").read_text())
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"{path}: no readable manifest.json ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != fmt:
        found = manifest.get("format") if isinstance(manifest, dict) else "?"
        raise CheckpointError(f"{path} is not {kind} checkpoint (format {found})")
    for name, digest in manifest.get("files", {}).items():
        file = path / name
        if not file.exists():
            raise CheckpointError(f"{path}: {name} is missing")
        if digest_bytes(file.read_bytes()) != digest:
            raise CheckpointError(f"{path}: {name} is corrupted (its SHA-256 does not match "
                                  "the manifest)")
    state = json.loads((path / "state.json").read_text())
    if state.get("version") != version:
        raise CheckpointError(f"{path}: checkpoint version {state.get('version')!r}, this "
                              f"code reads version {version}")
    if state.get("config_sha256") != config_digest:
        raise CheckpointError(f"{path} belongs to another configuration (config.toml changed "
                              "since it was written)")
    return state


# --- milestones and test laps ----------------------------------------------------------------
def first_lap_step(episodes: list[dict[str, Any]]) -> int | None:
    """End step of the first episode that completed its lap, or None."""
    return next((e["end_step"] for e in episodes if e["end"] == "lap"), None)


def stable_step(episodes: list[dict[str, Any]]) -> int | None:
    """Start step of the episode after the last lane departure, or None.

    None also when no episode after it completed its lap or reached the cap.
    """
    last_fail = max((i for i, e in enumerate(episodes) if e["end"] == "off_track"), default=-1)
    after = episodes[last_fail + 1:]
    if not any(e["end"] in ("lap", "cap") for e in after):
        return None
    return int(after[0]["start_step"])


def drive_test_lap(env: Any, direction: int, seed: int, act: Callable[[Any, dict], Any], *,
                   progress: bool, refresh_every: int = 50,
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    """Drive one test lap: ``act(observation, info)`` gives each action from the latest
    observation and info (the reset's first, with its ``distance``).

    Returns d (M,) the distance to the lane centre after every step (m), xy (M, 2) the
    positions (m) and how the lap ended (``lap``, ``off_track`` or ``cap``).
    """
    obs, info = env.reset(seed=seed, options={"direction": direction})
    # the lap length (m) as the bar shows it; progress is clamped to it
    bar_total = round(env.track.lap_length(direction), 2)
    d: list[float] = []
    xy: list[tuple[float, float]] = []
    bar = None
    if progress:
        with needs_extra(__name__):
            from tqdm.auto import tqdm

        bar = tqdm(total=bar_total, unit="m", desc=f"test lap {direction:+d}",
                   dynamic_ncols=True, mininterval=0.5, bar_format="{l_bar}{bar}| {n:.1f}/"
                   "{total:.1f} m {postfix}")
    end = "cap"
    try:
        while True:
            obs, _, terminated, truncated, info = env.step(act(obs, info))
            d.append(float(info["distance"]))
            xy.append(info["pose"][:2])
            if bar is not None and len(d) % refresh_every == 0:
                bar.n = min(max(info["progress"], 0.0), bar_total)
                bar.set_postfix_str(f"d={d[-1]:+.3f} m", refresh=False)
                bar.refresh()
            if terminated or truncated:
                end = ("off_track" if info["off_track"] else "lap" if info["lap_completed"]
                       else "cap")
                break
    finally:
        if bar is not None:
            bar.n = min(max(info["progress"], 0.0), bar_total)
            bar.close()
    if not math.isfinite(sum(d)):
        raise RuntimeError("the test lap produced a non-finite distance")
    return np.asarray(d), np.asarray(xy, dtype=np.float64).reshape(-1, 2), end


def summarize_test_laps(laps: list[tuple[int, NDArray[np.float64], str]]) -> dict[str, Any]:
    """The ``test`` section of ``metrics.json`` from (direction, d, end) per test lap."""
    d_all = np.concatenate([d for _, d, _ in laps])
    return {
        "lap_completed": all(end == "lap" for _, _, end in laps),
        "mean_abs_error_m": float(np.mean(np.abs(d_all))),
        "rms_error_m": float(np.sqrt(np.mean(d_all**2))),
        "max_abs_error_m": float(np.max(np.abs(d_all))),
        "steps": len(d_all),
        "laps": [{"direction": direction, "steps": len(d), "end": end,
                  "mean_abs_error_m": float(np.mean(np.abs(d))) if len(d) else None,
                  "rms_error_m": float(np.sqrt(np.mean(d**2))) if len(d) else None}
                 for direction, d, end in laps],
    }


# --- one train + test job (the table's and the comparison's) --------------------------------
def run_job(run_dir: str | Path, seed: int, make_config: Callable[[], Any],
            train: Callable[..., Any], evaluate: Callable[..., Any],
            figures: Callable[[Path], Any], *,
            log: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """Train (or resume, or skip when done), test and draw one run; return its metrics.

    A run killed before its first checkpoint starts again; one with a test section is
    done. ``train(config_or_None, root, seed, resume=..., progress=False, log=...)`` and
    ``evaluate(root, progress=False, log=...)`` are the controller's functions; ``log``
    receives their messages (default: none).
    """
    run = RunFolder(Path(run_dir))
    quiet = {"progress": False, "log": log}
    if run.config.exists() and not list(run.checkpoints.glob("step_*")):
        shutil.rmtree(run.root)
    if run.config.exists():
        metrics = run.read_metrics()
        if metrics.get("test"):
            return metrics
        done = metrics.get("train", {})
        if done.get("steps") != done.get("target_steps"):
            train(None, run.root, seed, resume=True, **quiet)
    else:
        train(make_config(), run.root, seed, **quiet)
    evaluate(run.root, **quiet)
    with contextlib.suppress(ImportError):  # matplotlib missing: the run is still complete
        figures(run.root)
    return run.read_metrics()
