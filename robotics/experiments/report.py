"""One self-contained HTML page of a study: ``python -m robotics report DIR``.

``DIR`` holds run folders ``DIR/<configuration>/seed<k>/`` (a sweep's, a table's or a
comparison's). The page (``DIR/report.html``, every figure embedded as a PNG data URI, no
script, no file beside it) has:

* **Runs**: what the folder holds, and which jobs failed or have not finished.
* **Results**: the R-STDP configurations in the layout of Table 5.1 (median [min–max] over
  seeds), the thesis's numbers beside the configurations that are its presets unchanged.
* **Learning curves**: the fraction of the lap driven by the latest training episode,
  against training steps: the median over seeds with the min–max band. Configurations of
  one grid share a panel.
* **Weights of the median run**: the final weight maps of the run whose test error is the
  median of its configuration (for an even count, the lower of the two middle ones).
* **R-STDP against DQN**: when the folder has DQN runs, the comparison of
  :mod:`robotics.experiments.compare` (environment time, cost per decision) with its figure.
* **Sensitivity**: for each grid of a sweep (:mod:`robotics.experiments.sweep`), the test
  error and the step of stable lane keeping against the varied value, every seed shown.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import re
import statistics
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robotics._extras import needs_extra
from robotics.experiments.table import THESIS_TABLE_5_1, format_table, median_range

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["markdown_to_html", "write_report"]

_CURVE_POINTS = 240  # samples of a learning curve
_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 72em; color: #222;
       line-height: 1.4; padding: 0 1em; }
h1 { border-bottom: 2px solid #444; } h2 { border-bottom: 1px solid #bbb; margin-top: 2em; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; }
th { background: #eee; } tr:nth-child(even) td { background: #f8f8f8; }
figure { margin: 1em 0; } figcaption { font-size: 0.9em; color: #555; }
img { max-width: 100%; height: auto; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(32em, 1fr));
        gap: 0 1.5em; }
.failed { color: #a00; } code { background: #f2f2f2; padding: 0 0.2em; }
"""


@dataclass
class _Config:
    """One configuration of the folder: its finished runs and what the sweep said of it."""

    name: str
    runs: list[dict[str, Any]] = field(default_factory=list)  # metrics, in seed order
    unfinished: list[int] = field(default_factory=list)  # seeds without a test section
    group: str = ""
    point: dict[str, Any] = field(default_factory=dict)

    @property
    def controller(self) -> str:
        return str(self.runs[0].get("controller", "rstdp")) if self.runs else "rstdp"

    def folder(self, root: Path, metrics: dict[str, Any]) -> Path:
        return root / self.name / f"seed{metrics['seed']}"


def write_report(folder: str | Path, path: str | Path | None = None) -> Path:
    """Write the HTML report of the run folders in ``folder``; return its path.

    Parameters
    ----------
    folder : path
        The folder of the runs (``folder/<configuration>/seed<k>/``).
    path : path, optional
        The HTML file (default ``folder/report.html``).

    Raises
    ------
    FileNotFoundError
        When ``folder`` holds no run folder.
    ImportError
        When matplotlib is not installed.
    """
    with needs_extra(__name__):
        import matplotlib  # noqa: F401  (the figures need it)
    root = Path(folder)
    sweep = _read_json(root / "sweep.json")
    configs = _read_configs(root, sweep)
    if not configs:
        raise FileNotFoundError(f"{root} holds no run folder (<configuration>/seed<k>/"
                                "metrics.json)")
    title = f"Study {sweep.get('name', root.name)}"
    parts = [f"<h1>{_e(title)}</h1>"]
    if sweep.get("description"):
        parts.append(f"<p>{_e(sweep['description'])}</p>")
    parts += _runs_section(root, configs, sweep)
    rstdp = {c.name: c for c in configs if c.runs and c.controller == "rstdp"}
    if rstdp:
        parts += _results_section(root, rstdp)
    finished = [c for c in configs if c.runs]
    if finished:
        parts += _learning_section(root, finished)
    if rstdp:
        parts += _weights_section(root, rstdp)
    if any(c.controller == "dqn" for c in finished):
        parts += _comparison_section(root, finished)
    groups = list(dict.fromkeys(c.group for c in rstdp.values() if c.group))  # sweep order
    if groups:
        parts += _sensitivity_section(root, [c for c in rstdp.values() if c.group], groups)
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\" />"
            f"<title>{_e(title)}</title><style>{_STYLE}</style></head><body>\n"
            + "\n".join(parts) + "\n</body></html>\n")
    out = Path(path) if path is not None else root / "report.html"
    out.write_text(page, encoding="utf-8")
    return out


# --- reading ---------------------------------------------------------------------------------
def _read_json(path: Path) -> dict[str, Any]:
    if not path.exists():
        return {}
    return json.loads(path.read_text())


def _read_configs(root: Path, sweep: dict[str, Any]) -> list[_Config]:
    """Every configuration folder of ``root``, in the sweep's order (else by name)."""
    declared = {c["name"]: c for c in sweep.get("configurations", [])}
    from robotics.experiments.compare import ROWS

    known = [*THESIS_TABLE_5_1, *ROWS]  # a table's or comparison's folder: the thesis's order
    found = {p.parent.parent.name for p in root.glob("*/seed*/metrics.json")}
    names = [n for n in declared if (root / n).is_dir()]
    names += sorted(found - set(declared),
                    key=lambda n: (known.index(n) if n in known else len(known), n))
    configs = []
    for name in dict.fromkeys(names):
        spec = declared.get(name, {})
        config = _Config(name, group=spec.get("group", ""), point=spec.get("point", {}))
        for path in sorted((root / name).glob("seed*/metrics.json"),
                           key=lambda p: _seed_number(p.parent.name)):
            metrics = json.loads(path.read_text())
            if metrics.get("test"):
                config.runs.append(metrics)
            else:
                config.unfinished.append(_seed_number(path.parent.name))
        if config.runs or config.unfinished:
            configs.append(config)
    return configs


def _seed_number(folder_name: str) -> int:
    digits = folder_name.removeprefix("seed")
    return int(digits) if digits.isdigit() else -1


# --- sections ----------------------------------------------------------------------------------
def _runs_section(root: Path, configs: list[_Config], sweep: dict[str, Any]) -> list[str]:
    finished = sum(len(c.runs) for c in configs)
    unfinished = [(c.name, s) for c in configs for s in c.unfinished]
    failed = [j for j in sweep.get("jobs", []) if j.get("status") == "failed"]
    parts = ["<h2>Runs</h2>",
             f"<p>{len(configs)} configurations, {finished} finished runs (trained and "
             f"tested) in <code>{_e(str(root))}</code>"
             + (f", seeds {', '.join(map(str, sweep['seeds']))}" if sweep.get("seeds") else "")
             + (f", training steps set to {sweep['steps_override']} for every run"
                if sweep.get("steps_override") else "") + ".</p>"]
    if failed:
        items = "".join(f"<li>{_e(j['name'])} seed {j['seed']}: failed after "
                        f"{j['attempts']} attempts, log <code>{_e(j['log'])}</code></li>"
                        for j in failed)
        parts.append(f"<p class=\"failed\">Failed jobs:</p><ul class=\"failed\">{items}</ul>")
    if unfinished:
        listed = ", ".join(f"{_e(n)} seed {s}" for n, s in unfinished)
        parts.append(f"<p>Not finished (no test yet): {listed}.</p>")
    return parts


def _results_section(root: Path, rstdp: dict[str, _Config]) -> list[str]:
    results = {}
    changed = []
    for name, config in rstdp.items():
        key = name
        if name in THESIS_TABLE_5_1 and not _is_preset(root, config):
            key = f"{name} (changed)"
            changed.append(name)
        results[key] = config.runs
    text = format_table(results).replace("# Table 5.1, R-STDP rows", "Table 5.1 layout")
    parts = ["<h2>Results</h2>", markdown_to_html(text.split("\n", 2)[2])]
    if changed:
        parts.append(f"<p>Configurations named after a preset but changed from it (no thesis "
                     f"numbers beside them): {_e(', '.join(changed))}.</p>")
    return parts


def _is_preset(root: Path, config: _Config) -> bool:
    """Whether every run of a preset-named configuration is that preset (steps aside)."""
    from robotics.experiments.config import load_config, preset_config

    wanted = preset_config(config.name).to_dict()
    wanted.pop("steps")
    for metrics in config.runs:
        found = load_config(config.folder(root, metrics) / "config.toml").to_dict()
        found.pop("steps")
        if found != wanted:
            return False
    return True


def _learning_section(root: Path, configs: list[_Config]) -> list[str]:
    panels: dict[str, list[_Config]] = {}
    for config in configs:
        panels.setdefault(config.group or config.name, []).append(config)
    return [
        "<h2>Learning curves</h2>",
        "<p>Median over seeds (line) and min–max (band), against the training step (50 ms "
        "for R-STDP, 0.5 s for the DQN). Episodes cut by the end of training are left "
        "out.</p>",
        _figure_html(_learning_figure(root, panels, "fraction"),
                     "Fraction of the lap driven by the latest finished training episode. A "
                     "capped episode ends before the lap: the FCN presets cap theirs at 1 300 "
                     "steps, about 30 % of scenario 1."),
        _figure_html(_learning_figure(root, panels, "departures"),
                     "Lane departures so far (training episodes that left the lane): the "
                     "curve flattens once the controller keeps the lane."),
    ]


def _learning_figure(root: Path, panels: dict[str, list[_Config]], kind: str) -> Figure:
    from matplotlib import colormaps

    columns = min(3, len(panels))
    rows = math.ceil(len(panels) / columns)
    fig = _figure(4.2 * columns, 3.0 * rows)
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    for ax, (title, members) in zip(axes, panels.items(), strict=False):
        colours = colormaps["viridis"](np.linspace(0.0, 0.85, len(members)))
        for colour, config in zip(colours, members, strict=True):
            steps, median, low, high = _curve(root, config, kind)
            label = (", ".join(f"{_point_text(v)}" for v in config.point.values())
                     if config.point else None)
            ax.plot(steps, median, color=colour, lw=1.3, label=label)
            ax.fill_between(steps, low, high, color=colour, alpha=0.2, lw=0)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("training step")
        if kind == "fraction":
            ax.set_ylim(-0.03, 1.05)
            ax.set_ylabel("lap fraction")
        else:
            ax.set_ylim(bottom=0.0)
            ax.set_ylabel("lane departures")
        if any(c.point for c in members):
            ax.legend(fontsize=7, title=", ".join(members[0].point), title_fontsize=7)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    return fig


def _curve(root: Path, config: _Config, kind: str) -> tuple[np.ndarray, ...]:
    """Training steps and the median, min and max over seeds, at each step, of the latest
    finished episode's lap fraction (``kind`` "fraction"; NaN before a seed's first episode
    ends) or of the lane departures so far ("departures")."""
    last = max(int(m["train"]["steps"]) for m in config.runs)
    steps = np.linspace(0, last, _CURVE_POINTS)
    values = []
    for metrics in config.runs:
        with (config.folder(root, metrics) / "episodes.csv").open(newline="") as fh:
            episodes = [e for e in csv.DictReader(fh) if e["end"] != "budget"]
        ends = np.array([int(e["end_step"]) for e in episodes], dtype=np.int64)
        index = np.searchsorted(ends, steps, side="right") - 1
        if kind == "fraction":
            per_episode = np.clip([float(e["lap_fraction"]) for e in episodes], 0.0, 1.0)
            before = np.nan
        else:
            per_episode = np.cumsum([e["end"] == "off_track" for e in episodes])
            before = 0.0
        per_episode = np.asarray(per_episode, dtype=np.float64)
        values.append(np.where(index >= 0, per_episode[np.maximum(index, 0)]
                               if len(per_episode) else before, before))
    stack = np.vstack(values)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN before the first end
        return (steps, np.nanmedian(stack, axis=0), np.nanmin(stack, axis=0),
                np.nanmax(stack, axis=0))


def _median_run(config: _Config) -> dict[str, Any]:
    """The run whose test error is the median (the lower middle one for an even count)."""
    ordered = sorted(config.runs, key=lambda m: m["test"]["mean_abs_error_m"])
    return ordered[(len(ordered) - 1) // 2]


def _weights_section(root: Path, rstdp: dict[str, _Config]) -> list[str]:
    from robotics.experiments.figures import make_figures

    parts = ["<h2>Weights of the median run</h2>",
             "<p>Final weights (pA) of the left and right motor neuron, laid out like the state "
             "grid (rows far → near, columns left → right), of the run with the median test "
             "error of each configuration.</p>", "<div class=\"grid\">"]
    for name, config in rstdp.items():
        metrics = _median_run(config)
        run = config.folder(root, metrics)
        image = run / "figures" / "weights.png"
        if not image.exists():
            make_figures(run)
        caption = (f"{name}: seed {metrics['seed']}, test e = "
                   f"{metrics['test']['mean_abs_error_m']:.4f} m")
        parts.append(_image_html(image.read_bytes(), caption))
    return [*parts, "</div>"]


def _comparison_section(root: Path, configs: list[_Config]) -> list[str]:
    from robotics.experiments.compare import decision_cost, format_comparison, plot_comparison

    results = {c.name: c.runs for c in configs}
    costs: dict[str, dict[str, Any]] = {}
    for config in configs:
        try:
            costs[config.name] = decision_cost(root, config.name, config.runs)
        except ImportError:  # the DQN's cost needs torch: the table has the other columns
            continue
    text = format_comparison(results, costs)
    parts = ["<h2>R-STDP against DQN</h2>", markdown_to_html(text.split("\n", 2)[2])]
    figure = plot_comparison(root, results)
    parts.append(_image_html(figure.read_bytes(), "Lap fraction of every training episode "
                             "against environment time, and the environment time to stable "
                             "lane keeping."))
    return parts


def _sensitivity_section(root: Path, configs: list[_Config], groups: list[str]) -> list[str]:
    parts = ["<h2>Sensitivity</h2>",
             "<p>Each grid of the sweep varies its parameters and keeps the rest of its "
             "configuration. Test error e (mean |d| over the test laps) and the training step "
             "after which no episode left the lane, against the varied value: median (line), "
             "every seed (dots); a seed that never became stable is drawn at the top. The "
             "tables give the median [min–max] over seeds.</p>"]
    for group in groups:
        members = [c for c in configs if c.group == group]
        parts.append(f"<h3>{_e(group)}</h3>")
        parts.append(_figure_html(_sensitivity_figure(members, group),
                                  f"Sensitivity to {group}."))
        parts.append(_sensitivity_table(root, members))
    return parts


def _sensitivity_table(root: Path, members: list[_Config]) -> str:
    """One row per value of a grid: the varied values, n_events_max where it differs
    between rows (a calibrated grid), and the milestones over seeds."""
    from robotics.experiments.config import load_config

    events = [sorted({load_config(c.folder(root, m) / "config.toml").n_events_max
                      for m in c.runs}) for c in members]
    show_events = len({tuple(e) for e in events}) > 1
    head = [*members[0].point, *(["n_events_max"] if show_events else []), "seeds", "e (m)",
            "RMS (m)", "first lap (step)", "stable from (step)", "test laps done"]
    rows = []
    for config, values in zip(members, events, strict=True):
        runs = config.runs
        rows.append([
            *(_point_text(v) for v in config.point.values()),
            *([", ".join(f"{v:g}" for v in values)] if show_events else []),
            str(len(runs)),
            median_range([m["test"]["mean_abs_error_m"] for m in runs], ".3f"),
            median_range([m["test"]["rms_error_m"] for m in runs], ".3f"),
            median_range([m["train"]["first_lap_step"] for m in runs], ".0f"),
            median_range([m["train"]["stable_step"] for m in runs], ".0f"),
            f"{sum(bool(m['test']['lap_completed']) for m in runs)}/{len(runs)}",
        ])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return markdown_to_html("\n".join(lines))


def _sensitivity_figure(members: list[_Config], group: str) -> Figure:
    fig = _figure(10.0, 3.4)
    left, right = fig.subplots(1, 2)
    labels = [", ".join(_point_text(v) for v in c.point.values()) for c in members]
    x = np.arange(len(members))
    top = max(int(m["train"]["steps"]) for c in members for m in c.runs)
    for ax, key, what in ((left, "e", "test e (m)"), (right, "stable", "stable from step")):
        medians = []
        for xi, config in zip(x, members, strict=True):
            if key == "e":
                values = [m["test"]["mean_abs_error_m"] for m in config.runs]
            else:
                values = [top if m["train"]["stable_step"] is None
                          else m["train"]["stable_step"] for m in config.runs]
            ax.scatter(np.full(len(values), xi), values, s=14, color="tab:blue", alpha=0.6)
            medians.append(statistics.median(values))
        ax.plot(x, medians, color="tab:blue", lw=1.5, marker="o")
        ax.set_xticks(x, labels, fontsize=8)
        ax.set_xlabel(", ".join(members[0].point) or group)
        ax.set_ylabel(what)
        if key == "stable":
            ax.axhline(top, color="0.6", ls=":", lw=1.0)
    fig.suptitle(f"Sensitivity: {group}", fontsize=10)
    return fig


# --- HTML ------------------------------------------------------------------------------------
def markdown_to_html(text: str) -> str:
    """The Markdown that the table and comparison reports write, as HTML: ``#`` headings,
    pipe tables and paragraphs (everything escaped)."""
    out: list[str] = []
    for block in re.split(r"\n\s*\n", text.strip()):
        lines = block.strip().splitlines()
        if not lines:
            continue
        if lines[0].startswith("#"):
            level = min(len(lines[0]) - len(lines[0].lstrip("#")) + 1, 6)
            out.append(f"<h{level}>{_e(lines[0].lstrip('#').strip())}</h{level}>")
            lines = lines[1:]
            if not lines:
                continue
        if lines[0].startswith("|"):
            rows = [[cell.strip() for cell in line.strip().strip("|").split("|")]
                    for line in lines if not re.fullmatch(r"\|[\s|:-]+\|", line.strip())]
            head = "".join(f"<th>{_e(c)}</th>" for c in rows[0])
            body = "".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in row) + "</tr>"
                           for row in rows[1:])
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        else:
            out.append(f"<p>{_e(' '.join(lines))}</p>")
    return "\n".join(out)


def _e(text: str) -> str:
    return html.escape(str(text), quote=True)


def _point_text(value: Any) -> str:
    if isinstance(value, list):
        return "×".join(str(v) for v in value)
    return format(value, "g") if isinstance(value, float) else str(value)


def _figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _figure_html(fig: Figure, caption: str) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return _image_html(buffer.getvalue(), caption)


def _image_html(png: bytes, caption: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f"<figure><img alt=\"{_e(caption)}\" src=\"data:image/png;base64,{data}\" />"
            f"<figcaption>{_e(caption)}</figcaption></figure>")
