"""Figures of a run folder, after the thesis's chapter 5.

:func:`make_figures` reads a run folder written by :mod:`robotics.experiments.rstdp_run`
and draws into ``RUN/figures/``:

``weights.png``
    Final weight maps of the left and right motor neuron, laid out like the state grid.
``learning.png``
    Where each training episode ended along the lap, and every weight over training.
``episode_steps.png``
    Steps per training episode, coloured by how it ended.
``test_distance.png``
    Distance to the lane centre along each test lap (only with test laps).
``trajectory.png``
    The test laps on the track's top view, coloured by ``|distance|`` (only with test laps).

:func:`make_dqn_figures` draws a DQN run folder (:mod:`robotics.experiments.dqn_run`):
``episodes.png`` (steps and return of every training episode) and the two test-lap figures.

The figures are built on :class:`matplotlib.figure.Figure`, which renders PNGs with the
Agg canvas, so drawing them neither switches the pyplot backend nor leaves figures open.
"""

from __future__ import annotations

import csv
import importlib.util
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from robotics.experiments.config import RSTDPConfig, load_config

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["make_dqn_figures", "make_figures"]

STEP_S = 0.05  # s, one env step
REQUIRED_FILES = ("config.toml", "metrics.json", "episodes.csv", "weights.npz")
# how an episode ended: colour, marker, legend text
END_STYLES = {
    "lap": ("tab:green", "o", "lap completed"),
    "off_track": ("tab:red", "X", "left the lane"),
    "cap": ("tab:blue", "s", "capped"),
    "budget": ("0.55", "D", "cut by budget"),
}
EPISODE_COLUMNS = {"episode": np.int64, "end_step": np.int64, "steps": np.int64,
                   "end": np.str_, "lap_fraction": np.float64}


@dataclass(frozen=True)
class _Lap:
    """One test lap: driving direction (±1), how it ended, d (M,) and xy (M, 2) in m."""

    direction: int
    end: str
    d: NDArray[np.float64]
    xy: NDArray[np.float64]


@dataclass(frozen=True)
class _Run:
    """What the figures need from a run folder (units as in the files: steps, pA, m)."""

    root: Path
    config: RSTDPConfig
    metrics: dict[str, Any]
    episodes: dict[str, NDArray[Any]]
    weight_steps: NDArray[np.int64]
    weights: NDArray[np.float64]
    final: NDArray[np.float64]
    test_laps: list[_Lap]

    @property
    def label(self) -> str:
        """Short run description for figure titles."""
        m = self.metrics
        return f"R-STDP, {m['scenario']}, {m['perception']}, seed {m['seed']}"

    step_s = STEP_S


@dataclass(frozen=True)
class _DQNRun:
    """What the DQN figures need from a run folder (steps of 0.5 s, m)."""

    root: Path
    metrics: dict[str, Any]
    episodes: dict[str, NDArray[Any]]
    test_laps: list[_Lap]
    step_s = 0.5

    @property
    def label(self) -> str:
        """Short run description for figure titles."""
        m = self.metrics
        return f"DQN ({m['preset'] or 'custom'}), {m['scenario']}, seed {m['seed']}"


def make_figures(run_dir: str | Path) -> list[Path]:
    """Draw the figures of an R-STDP run folder into ``RUN/figures/``.

    Parameters
    ----------
    run_dir : path
        Run folder with ``config.toml``, ``metrics.json``, ``episodes.csv``, ``weights.npz``
        and optionally ``test_laps.npz``.

    Returns
    -------
    list of Path
        The PNG files written; the two test-lap figures only when the run has test laps.

    Raises
    ------
    FileNotFoundError
        When one of the required files is missing (the message names it).
    ImportError
        When matplotlib is not installed.
    """
    if importlib.util.find_spec("matplotlib") is None:
        raise ImportError('make_figures needs matplotlib: pip install "spikesim[plot]"')
    run = _read_run(run_dir)
    out = run.root / "figures"
    out.mkdir(exist_ok=True)
    paths = [
        _plot_weights(run, out / "weights.png"),
        _plot_learning(run, out / "learning.png"),
        _plot_episode_steps(run, out / "episode_steps.png"),
    ]
    if run.test_laps:
        paths.append(_plot_test_distance(run, out / "test_distance.png"))
        paths.append(_plot_trajectory(run, out / "trajectory.png"))
    return paths


def make_dqn_figures(run_dir: str | Path) -> list[Path]:
    """Draw the figures of a DQN run folder into ``RUN/figures/``.

    ``episodes.png`` (steps and return of every training episode, coloured by how it ended),
    and with test laps ``test_distance.png`` and ``trajectory.png`` as for the R-STDP runs.

    Raises
    ------
    FileNotFoundError
        When ``metrics.json`` or ``episodes.csv`` is missing.
    ImportError
        When matplotlib is not installed.
    """
    if importlib.util.find_spec("matplotlib") is None:
        raise ImportError('make_dqn_figures needs matplotlib: pip install "spikesim[plot]"')
    root = Path(run_dir)
    for name in ("metrics.json", "episodes.csv"):
        if not (root / name).is_file():
            raise FileNotFoundError(f"{root / name} is missing: figures need a DQN run folder")
    metrics = json.loads((root / "metrics.json").read_text())
    episodes = _read_episodes(root / "episodes.csv", {**EPISODE_COLUMNS, "return": np.float64})
    run = _DQNRun(root, metrics, episodes, _read_test_laps(root, metrics))
    out = root / "figures"
    out.mkdir(exist_ok=True)
    paths = [_plot_dqn_episodes(run, out / "episodes.png")]
    if run.test_laps:
        paths.append(_plot_test_distance(run, out / "test_distance.png"))
        paths.append(_plot_trajectory(run, out / "trajectory.png"))
    return paths


# --- reading the run folder ------------------------------------------------------------------
def _read_run(run_dir: str | Path) -> _Run:
    """Read the files of a run folder that the figures use."""
    root = Path(run_dir)
    for name in REQUIRED_FILES:
        if not (root / name).is_file():
            raise FileNotFoundError(
                f"{root / name} is missing: figures need an R-STDP run folder with "
                f"{', '.join(REQUIRED_FILES)}"
            )
    config = load_config(root / "config.toml")
    metrics = json.loads((root / "metrics.json").read_text())
    rows, cols = config.state_shape
    with np.load(root / "weights.npz") as npz:
        weight_steps = np.asarray(npz["steps"], dtype=np.int64)
        weights = np.asarray(npz["weights"], dtype=np.float64).reshape(-1, 2, rows, cols)
        final = np.asarray(npz["final"], dtype=np.float64).reshape(2, rows, cols)
    return _Run(root, config, metrics, _read_episodes(root / "episodes.csv"),
                weight_steps, weights, final, _read_test_laps(root, metrics))


def _read_episodes(path: Path, columns: dict[str, Any] | None = None,
                   ) -> dict[str, NDArray[Any]]:
    """Columns of ``episodes.csv`` (default those the R-STDP figures use), as arrays."""
    columns = EPISODE_COLUMNS if columns is None else columns
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [k for k in columns if k not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path} lacks the column(s) {', '.join(missing)}")
        rows = list(reader)
    return {k: np.array([r[k] for r in rows], dtype=np.str_).astype(kind)
            for k, kind in columns.items()}


def _read_test_laps(root: Path, metrics: dict[str, Any]) -> list[_Lap]:
    """The test laps in the order driven; empty without a test section or test_laps.npz."""
    test = metrics.get("test")
    path = root / "test_laps.npz"
    if not test or not path.is_file():
        return []
    laps = []
    with np.load(path) as npz:
        for lap in test["laps"]:
            key = f"{lap['direction']:+d}"
            laps.append(_Lap(int(lap["direction"]), str(lap["end"]),
                             npz[f"d_{key}"].astype(np.float64),
                             npz[f"xy_{key}"].astype(np.float64).reshape(-1, 2)))
    return laps


# --- figures ---------------------------------------------------------------------------------
def _new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches with constrained layout, outside pyplot."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _save(fig: Figure, path: Path) -> Path:
    """Write the figure as a 120 dpi PNG; return the path."""
    fig.savefig(path, dpi=120)
    return path


def _legend(ax: Axes, **kwargs: Any) -> None:
    """Draw a legend when the axes have labelled artists."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def _plot_weights(run: _Run, path: Path) -> Path:
    """Heatmaps of the final weights (pA) of both motor neurons, one shared 0..w_max scale."""
    rows, cols = run.config.state_shape
    w_max = run.config.w_max
    fontsize = 10 if max(rows, cols) <= 4 else 7 if max(rows, cols) <= 8 else 5
    fig = _new_figure(2.0 + 1.1 * cols, 1.4 + 0.55 * rows)
    axes = fig.subplots(1, 2)
    for ax, weights, name in zip(axes, run.final, ("Left", "Right"), strict=True):
        image = ax.imshow(weights, cmap="viridis", vmin=0.0, vmax=w_max)
        for (r, c), value in np.ndenumerate(weights):
            colour = "black" if value > 0.6 * w_max else "white"
            ax.text(c, r, f"{value:.0f}", ha="center", va="center", color=colour,
                    fontsize=fontsize)
        ax.set_title(f"{name} motor neuron")
        ax.set_xticks(range(cols))
        ax.set_yticks(range(rows))
        ax.set_xlabel("column (left → right)")
    axes[0].set_ylabel("row (far → near)")
    fig.colorbar(image, ax=axes, label="weight (pA)", shrink=0.9)
    fig.suptitle(f"Final weights, {run.label}")
    return _save(fig, path)


def _plot_learning(run: _Run, path: Path) -> Path:
    """End position of every episode (% of the lap) and every weight (pA) over training steps."""
    fig = _new_figure(9.0, 6.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    ep = run.episodes
    for end, (colour, marker, text) in END_STYLES.items():
        mask = ep["end"] == end
        if mask.any():
            top.scatter(ep["end_step"][mask], 100.0 * ep["lap_fraction"][mask], s=22,
                        color=colour, marker=marker, label=text, zorder=3)
    top.axhline(100.0, color="0.7", lw=0.8, ls=":")
    top.set_ylim(min(0.0, 100.0 * ep["lap_fraction"].min(initial=0.0)) - 5.0, 108.0)
    top.set_ylabel("episode end (% of the lap)")
    train = run.metrics["train"]
    for key, colour, text in (("first_lap_step", "tab:green", "first lap"),
                              ("stable_step", "tab:purple", "stable")):
        step = train.get(key)
        if step is not None:
            top.axvline(step, color=colour, ls="--", lw=1.2, label=f"{text} (step {step})")
            bottom.axvline(step, color=colour, ls="--", lw=1.2)
    _legend(top, fontsize=8, loc="best")

    if len(run.weight_steps) == 0:
        bottom.text(0.5, 0.5, "no weight history recorded", transform=bottom.transAxes,
                    ha="center", va="center", color="0.4", backgroundcolor="white")
    else:
        _plot_weight_traces(bottom, run)
    bottom.set_ylim(0.0, 1.05 * run.config.w_max)
    bottom.set_xlim(0, 1.02 * max(int(train["steps"]), 1))  # room for the last marker
    bottom.set_xlabel("training step (50 ms)")
    bottom.set_ylabel("weight (pA)")
    _legend(bottom, fontsize=8, loc="upper left")
    fig.suptitle(f"Learning, {run.label}")
    return _save(fig, path)


def _plot_weight_traces(ax: Axes, run: _Run) -> None:
    """Every weight (pA) over training steps: left neuron's in blues, right's in reds."""
    from matplotlib import colormaps

    for neuron, (name, cmap) in enumerate((("left", "Blues"), ("right", "Reds"))):
        series = run.weights[:, neuron].reshape(len(run.weight_steps), run.config.n_inputs)
        colours = colormaps[cmap](np.linspace(0.4, 0.95, series.shape[1]))
        for j, colour in enumerate(colours):
            ax.plot(run.weight_steps, series[:, j], color=colour, lw=0.7,
                    label=f"{name} motor neuron" if j == 0 else None)


def _plot_episode_steps(run: _Run, path: Path) -> Path:
    """Bar chart of the steps (50 ms) of each training episode, coloured by how it ended."""
    from matplotlib.patches import Patch

    fig = _new_figure(9.0, 3.8)
    ax = fig.subplots()
    ep = run.episodes
    ax.bar(ep["episode"], ep["steps"], width=0.85,
           color=[END_STYLES[end][0] for end in ep["end"]])
    ax.legend(handles=[Patch(color=colour, label=text)
                       for end, (colour, _, text) in END_STYLES.items()
                       if (ep["end"] == end).any()], fontsize=8, loc="upper left")
    ax.set_xlabel("episode")
    ax.set_ylabel("steps (50 ms)")
    ax.set_title(f"Steps per episode, {run.label}")
    return _save(fig, path)


def _plot_dqn_episodes(run: _DQNRun, path: Path) -> Path:
    """Steps (0.5 s) and return of every training episode, coloured by how it ended."""
    from matplotlib.patches import Patch

    fig = _new_figure(9.0, 6.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    ep = run.episodes
    colours = [END_STYLES[end][0] for end in ep["end"]]
    top.bar(ep["episode"], ep["steps"], width=1.0, color=colours)
    top.set_ylabel("steps (0.5 s)")
    top.legend(handles=[Patch(color=colour, label=text)
                        for end, (colour, _, text) in END_STYLES.items()
                        if (ep["end"] == end).any()], fontsize=8, loc="upper left")
    bottom.scatter(ep["episode"], ep["return"], s=6, c=colours)
    bottom.set_ylabel("return (sum of rewards)")
    bottom.set_xlabel("episode")
    top.set_title(f"Training episodes, {run.label}")
    return _save(fig, path)


def _plot_test_distance(run: _Run | _DQNRun, path: Path) -> Path:
    """Signed distance to the lane centre (m, positive right) over time (s) of each test lap."""
    fig = _new_figure(9.0, 4.0)
    ax = fig.subplots()
    for lap in run.test_laps:
        time_s = run.step_s * np.arange(1, len(lap.d) + 1)
        ax.plot(time_s, lap.d, lw=1.0, label=f"direction {lap.direction:+d} ({lap.end})")
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance to lane centre (m)")
    _legend(ax, fontsize=8, loc="upper right")
    test = run.metrics["test"]
    ax.set_title(f"Test laps, {run.label}: e = {test['mean_abs_error_m']:.3f} m, "
                 f"RMS = {test['rms_error_m']:.3f} m")
    return _save(fig, path)


def _plot_trajectory(run: _Run | _DQNRun, path: Path) -> Path:
    """Top view of each test lap, coloured by |distance to the lane centre| (m, one scale)."""
    from robotics.world.render import plot_top_view
    from robotics.world.tracks import make_track

    track = make_track(run.metrics["scenario"])
    vmax = max(max(float(np.abs(lap.d).max(initial=0.0)) for lap in run.test_laps), 1e-3)
    fig = _new_figure(6.0 * len(run.test_laps), 5.6)
    axes = fig.subplots(1, len(run.test_laps), squeeze=False)[0]
    for ax, lap in zip(axes, run.test_laps, strict=True):
        plot_top_view(track, lap.xy, lap.d, direction=lap.direction, ax=ax, vmax=vmax,
                      title=f"Test lap, direction {lap.direction:+d} ({lap.end})")
    fig.suptitle(f"Test laps, {run.label}")
    return _save(fig, path)
