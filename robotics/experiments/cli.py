"""``python -m robotics``: train, test, draw and tabulate the lane-keeping study.

::

    python -m robotics train rstdp --scenario scenario1 --perception height_band \\
        --steps 6000 --seed 0 --out runs/s1-height [--set reward_factor=0 ...]
    python -m robotics train dqn --scenario scenario1 --preset thesis --steps 170000 \
        --seed 0 --out runs/s1-dqn                       # the DQN baseline (SB3)
    python -m robotics train --resume runs/s1-height     # continue an interrupted run
    python -m robotics test runs/s1-height               # one test lap per direction
    python -m robotics figures runs/s1-height            # (re)draw the run's figures
    python -m robotics table --seeds 5 --out runs/table  # the thesis's Table 5.1
    python -m robotics compare --seeds 3 --out runs/compare  # R-STDP against DQN, scenario 1
    python -m robotics sweep sweeps/sensitivity.toml --out runs/sens [--steps N --seeds K]
    python -m robotics report runs/sens                  # one HTML page: runs/sens/report.html
    python -m robotics calibrate --perception fcn_grid   # n_events_max for our sensor
    python -m robotics presets                           # list the presets
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from robotics._command import exit_status

__all__ = ["main"]


def _add_train(sub: Any) -> None:
    p = sub.add_parser("train", help="train a controller into a run folder")
    p.add_argument("controller", nargs="?", choices=["rstdp", "dqn"],
                   help="the controller to train: rstdp (R-STDP) or dqn (the DQN baseline)")
    p.add_argument("--scenario", default="scenario1",
                   help="scenario1, scenario2, scenario3 or right_lane (default scenario1)")
    p.add_argument("--perception", default="height_band",
                   help="height_band, grid_gradient, fcn_grid or fcn_laplacian")
    p.add_argument("--preset", help="a preset name (see `presets`): for rstdp instead of "
                   "scenario and perception, for dqn thesis (default) or original")
    p.add_argument("--steps", type=int, help="training steps (50 ms for rstdp, 0.5 s for dqn; "
                   "default: the preset's)")
    p.add_argument("--seed", type=int, default=0, help="fixes every random stream")
    p.add_argument("--out", help="run folder to create")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a config value (repeatable)")
    p.add_argument("--resume", metavar="RUN", help="continue the run in this folder")
    p.add_argument("--force", action="store_true", help="replace a run already in --out")
    p.add_argument("--no-test", action="store_true", help="skip the test laps after training")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m robotics", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    _add_train(sub)
    p = sub.add_parser("test", help="drive the test laps of a trained run")
    p.add_argument("run", help="run folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p = sub.add_parser("figures", help="draw a run's figures into RUN/figures")
    p.add_argument("run", help="run folder")
    p = sub.add_parser("table", help="Table 5.1: the seven R-STDP rows over seeds")
    p.add_argument("--seeds", type=int, default=5, help="seeds per row (0..N-1)")
    p.add_argument("--out", default="runs/table51", help="folder for the runs and table")
    p.add_argument("--rows", nargs="*", help="preset names (default: all seven)")
    p.add_argument("--steps", type=int, help="training steps per run (default: the preset's)")
    p.add_argument("--jobs", type=int, help="parallel processes (default: all cores)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value in every run (repeatable)")
    p.add_argument("--report", action="store_true",
                   help="only write the table from the finished runs in --out")
    p = sub.add_parser("compare", help="R-STDP against DQN on scenario 1 over seeds")
    p.add_argument("--seeds", type=int, default=3, help="seeds per row (0..N-1)")
    p.add_argument("--out", default="runs/compare", help="folder for the runs and report "
                   "(may be a table's folder: its finished R-STDP runs are reused)")
    p.add_argument("--rows", nargs="*", help="rows (default: s1_height s1_fcn_grid "
                   "dqn_thesis; also dqn_original)")
    p.add_argument("--rstdp-steps", type=int, help="R-STDP training steps (default: preset's)")
    p.add_argument("--dqn-steps", type=int, help="DQN training steps (default: 170 000)")
    p.add_argument("--jobs", type=int, help="parallel processes (default: all cores)")
    p.add_argument("--report", action="store_true",
                   help="only write the report from the finished runs in --out")
    p = sub.add_parser("sweep", help="run a sweep file's configurations × seeds")
    p.add_argument("file", help="the sweep's TOML file (e.g. sweeps/table51.toml)")
    p.add_argument("--out", required=True, help="folder for the runs (a finished run there "
                   "is skipped, an unfinished one resumes)")
    p.add_argument("--steps", type=int, help="training steps of every run (a smoke test)")
    p.add_argument("--seeds", type=int, help="seeds 0..K-1 instead of the file's")
    p.add_argument("--jobs", type=int, help="parallel local processes (default: all cores)")
    p.add_argument("--ray", metavar="ADDRESS", help="run on the Ray cluster at ADDRESS "
                   "(e.g. auto or ray://head:10001; `local` starts one on this machine)")
    p.add_argument("--report", action="store_true",
                   help="write DIR/report.html when the runs are done")
    p = sub.add_parser("report", help="one HTML page of a sweep's or table's run folders")
    p.add_argument("dir", help="the folder of the runs (DIR/<configuration>/seed<k>/)")
    p.add_argument("--out", help="the HTML file (default DIR/report.html)")
    p = sub.add_parser("calibrate", help="n_events_max for our sensor (see config docs)")
    p.add_argument("--scenario", default="scenario1",
                   help="scenario1, scenario2, scenario3 or right_lane (default scenario1)")
    p.add_argument("--perception", default="height_band",
                   help="height_band (default), grid_gradient, fcn_grid or fcn_laplacian")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value (repeatable)")
    sub.add_parser("presets", help="list the presets")
    return ap


def _train(args: argparse.Namespace) -> int:
    progress = not args.no_progress
    if args.resume:
        run = Path(args.resume)
        controller = _controller_of(run)
        print(f"Resuming the {_NAMES[controller]} run in {run}", flush=True)
        if controller == "dqn":
            from robotics.experiments.dqn_run import train_dqn

            metrics = train_dqn(None, run, 0, resume=True, progress=progress)
        else:
            from robotics.experiments.rstdp_run import train_rstdp

            metrics = train_rstdp(None, run, 0, resume=True, progress=progress)
    else:
        if args.controller is None:
            print("train: name the controller (`train rstdp ...` or `train dqn ...`) or give "
                  "--resume RUN", file=sys.stderr)
            return 2
        if not args.out:
            print("train: --out RUN is required", file=sys.stderr)
            return 2
        run = Path(args.out)
        controller = args.controller
        metrics = (_train_dqn(args, run, progress) if controller == "dqn"
                   else _train_rstdp(args, run, progress))
    _print_train(metrics)
    if not args.no_test:
        what = ("policy (greedy)" if controller == "dqn"
                else "weights (plasticity frozen unless test_plastic)")
        print(f"Testing: one lap per driving direction with the trained {what}", flush=True)
        _print_test(_evaluate(run, progress))
    _figures(run)
    return 0


_NAMES = {"rstdp": "R-STDP", "dqn": "DQN"}


def _controller_of(run: Path) -> str:
    """The controller of a run folder, from its ``metrics.json`` (R-STDP when absent)."""
    metrics = run / "metrics.json"
    if not metrics.exists():
        return "rstdp"
    return str(json.loads(metrics.read_text()).get("controller", "rstdp"))


def _train_rstdp(args: argparse.Namespace, run: Path, progress: bool) -> dict[str, Any]:
    from robotics.experiments.config import preset_config, preset_for
    from robotics.experiments.rstdp_run import train_rstdp

    config = (preset_config(args.preset) if args.preset
              else preset_for(args.scenario, args.perception))
    if args.steps is not None:
        config = config.replace(steps=args.steps)
    config = config.with_overrides(args.overrides)
    print(f"Training R-STDP on {config.scenario} with the {config.perception} perception "
          f"({config.state_shape[0]}x{config.state_shape[1]} cells, n_events_max "
          f"{config.n_events_max:g}, f_max {config.f_max:g} Hz) for {config.steps} steps "
          f"of 50 ms, seed {args.seed} -> {run}", flush=True)
    return train_rstdp(config, run, args.seed, overwrite=args.force, progress=progress)


def _train_dqn(args: argparse.Namespace, run: Path, progress: bool) -> dict[str, Any]:
    from robotics.experiments.dqn_config import dqn_preset_config
    from robotics.experiments.dqn_run import train_dqn

    config = dqn_preset_config(args.preset or "thesis", args.scenario)
    if args.steps is not None:
        config = config.replace(steps=args.steps)
    config = config.with_overrides(args.overrides)
    print(f"Training DQN ({config.preset} preset, {config.algorithm} algorithm) on "
          f"{config.scenario} with the {config.perception} grid "
          f"({config.grid_shape[0]}x{config.grid_shape[1]}) for {config.steps} steps of 0.5 s, "
          f"seed {args.seed} -> {run}", flush=True)
    return train_dqn(config, run, args.seed, overwrite=args.force, progress=progress)


def _evaluate(run: Path, progress: bool) -> dict[str, Any]:
    if _controller_of(run) == "dqn":
        from robotics.experiments.dqn_run import evaluate_dqn

        return evaluate_dqn(run, progress=progress)
    from robotics.experiments.rstdp_run import evaluate_rstdp

    return evaluate_rstdp(run, progress=progress)


def _print_train(metrics: dict[str, Any]) -> None:
    t = metrics["train"]
    ms = t["per_step_ms"]
    split = ", ".join(f"{k} {v:.2f}" for k, v in ms.items())
    startup = (f" ({t['startup_s']:.1f} s of it loading or compiling the kernels)"
               if metrics["controller"] == "rstdp" else "")
    print(f"Trained {t['steps']} steps ({t['env_time_s']:.0f} s of robot time) in "
          f"{t['wall_s']:.1f} s{startup}: {t['episodes']} episodes, {t['laps_completed']} "
          f"laps; first "
          f"lap at step {t['first_lap_step']}, stable from step {t['stable_step']}. "
          f"Per step (ms): {split}", flush=True)


def _print_test(test: dict[str, Any]) -> None:
    print(f"Test: lap{'s' if len(test['laps']) > 1 else ''} completed: "
          f"{test['lap_completed']}; e = {test['mean_abs_error_m']:.4f} m, RMS "
          f"{test['rms_error_m']:.4f} m, max {test['max_abs_error_m']:.3f} m over "
          f"{test['steps']} steps", flush=True)


def _figures(run: Path) -> None:
    from robotics.experiments.figures import make_dqn_figures, make_figures

    try:
        paths = make_dqn_figures(run) if _controller_of(run) == "dqn" else make_figures(run)
    except ImportError as exc:  # matplotlib missing
        print(f"figures skipped: {exc}")
        return
    print(f"Figures in {run / 'figures'}: {', '.join(p.name for p in paths)}", flush=True)


def _report(folder: Path, path: Path | None) -> None:
    from robotics.experiments.report import write_report

    print(f"Report: {write_report(folder, path)}", flush=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m robotics``."""
    args = _parser().parse_args(argv)
    return exit_status(lambda: _dispatch(args))


def _dispatch(args: argparse.Namespace) -> int:
    """Run the chosen subcommand; returns the exit status."""
    if args.command == "train":
        return _train(args)
    if args.command == "test":
        _print_test(_evaluate(Path(args.run), progress=not args.no_progress))
        _figures(Path(args.run))
        return 0
    if args.command == "figures":
        _figures(Path(args.run))
        return 0
    if args.command == "table":
        from robotics.experiments.table import run_table

        run_table(Path(args.out), seeds=args.seeds, rows=args.rows, steps=args.steps,
                  jobs=args.jobs, overrides=args.overrides, report_only=args.report)
        return 0
    if args.command == "compare":
        from robotics.experiments.compare import run_comparison

        run_comparison(Path(args.out), seeds=args.seeds, rows=args.rows,
                       rstdp_steps=args.rstdp_steps, dqn_steps=args.dqn_steps,
                       jobs=args.jobs, report_only=args.report)
        return 0
    if args.command == "sweep":
        from robotics.experiments.sweep import run_sweep

        results = run_sweep(args.file, args.out, steps=args.steps, seeds=args.seeds,
                            jobs=args.jobs, ray=args.ray)
        if args.report:
            _report(Path(args.out), None)
        return 1 if any(r.status == "failed" for r in results) else 0
    if args.command == "report":
        _report(Path(args.dir), Path(args.out) if args.out else None)
        return 0
    if args.command == "calibrate":
        from robotics.experiments.calibrate import calibrate_command

        calibrate_command(args.scenario, args.perception, args.overrides)
        return 0
    if args.command == "presets":
        from robotics.experiments.config import PRESETS, preset_config
        from robotics.experiments.dqn_config import DQN_PRESETS, dqn_preset_config

        for name in PRESETS:
            print("rstdp", name, json.dumps(preset_config(name).to_dict()))
        for name in DQN_PRESETS:
            print("dqn", name, json.dumps(dqn_preset_config(name).to_dict()))
        return 0
    return 2
