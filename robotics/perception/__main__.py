"""Command line: ``python -m robotics.perception {dataset,train,evaluate,build-model,figure}``.

Examples
--------
Generate a data set, train, evaluate on the held-out scenario::

    python -m robotics.perception dataset --out out/perception/dataset-v2 --seed 0
    python -m robotics.perception train --data out/perception/dataset-v2 \\
        --out out/perception/fcn8s_80x40.pt
    python -m robotics.perception evaluate --data out/perception/dataset-v2 \\
        --model out/perception/fcn8s_80x40.pt --scenario scenario3

or all three in one go, writing the model the package loads by default::

    python -m robotics.perception build-model
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from robotics._command import exit_status

DEFAULT_DATA = Path("out/perception/dataset-v2")


def _add_dataset_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    p.add_argument("--pixel-size", type=float, default=0.05, help="m (0.05 -> 80x40)")
    p.add_argument(
        "--samples",
        type=str,
        default=None,
        help="per-scenario counts, e.g. scenario1=400,scenario2=250,right_lane=250,"
        "scenario3=200 (default)",
    )
    p.add_argument("--png", action="store_true", help="also write PNG image/mask pairs")


def _add_train_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--holdout", default="scenario3", help="scenario left out (default scenario3)")
    p.add_argument("--epochs", type=int, default=60, help="most training epochs (default 60)")
    p.add_argument("--batch-size", type=int, default=16, help="images per batch (default 16)")
    p.add_argument("--lr", type=float, default=3e-3, help="Adam learning rate (default 3e-3)")
    p.add_argument("--patience", type=int, default=10,
                   help="stop after this many epochs without a better validation IoU")
    p.add_argument("--dice-weight", type=float, default=0.5,
                   help="weight of the Dice term in the loss, beside cross-entropy (default 0.5)")
    p.add_argument("--train-seed", type=int, default=0,
                   help="seed of the weight init and batch order (default 0)")
    p.add_argument("--threads", type=int, default=None, help="torch threads for training")
    p.add_argument("--max-seconds", type=float, default=None, help="stop after this long (s)")


def _samples(arg: str | None) -> dict[str, int] | None:
    if not arg:
        return None
    out = {}
    for part in arg.split(","):
        name, _, n = part.partition("=")
        out[name.strip()] = int(n)
    return out


def _dataset(args: argparse.Namespace, out: Path) -> Any:
    from robotics.perception.dataset import DatasetConfig, generate_dataset

    kw: dict[str, Any] = {"pixel_size": args.pixel_size}
    counts = _samples(args.samples)
    if counts:
        kw["samples_per_scenario"] = counts
    t0 = time.perf_counter()
    ds = generate_dataset(out, DatasetConfig(**kw), seed=args.seed, png=args.png)
    print(f"wrote {len(ds)} samples to {out} in {time.perf_counter() - t0:.1f} s")
    return ds


def _train(args: argparse.Namespace, ds: Any, out: Path) -> Any:
    from robotics.perception.training import train_fcn

    res = train_fcn(
        ds,
        out,
        holdout=args.holdout or None,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        patience=args.patience,
        dice_weight=args.dice_weight,
        seed=args.train_seed,
        threads=args.threads,
        max_seconds=args.max_seconds,
    )
    print(
        f"best epoch {res.best_epoch}: validation IoU {res.best_val_iou:.4f}; "
        f"{len(res.history)} epochs in {res.seconds:.1f} s; model written to {res.model_path}"
    )
    return res


def _evaluate(ds: Any, model: Path | None, scenario: str | None) -> dict[str, Any]:
    from robotics.perception.training import evaluate_fcn

    r = evaluate_fcn(ds, model, scenario=scenario)
    o, n, lo = r["overall"], r["near_returns"], r["lower_half"]
    edge = r["grid_edge_error_lower_half"]
    if edge["mean_px"] is None:
        edge_text = "no row of the lower half has an edge in both masks, so no Grid edge error"
    else:
        edge_text = (f"Grid edge error (lower half, {edge['scored_rows']} rows) "
                     f"{edge['mean_px']:.2f} px mean, {edge['p95_px']:.1f} px p95")
    print(
        f"{r['scenario'] or 'all'} ({r['samples']} images): IoU {o['iou']:.4f}, pixel accuracy "
        f"{o['pixel_accuracy']:.4f}; near returns IoU {n['iou']:.4f}, accuracy "
        f"{n['pixel_accuracy']:.4f}; lower half IoU {lo['iou']:.4f}; {edge_text}"
    )
    return r


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    ap = argparse.ArgumentParser(
        prog="python -m robotics.perception",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)

    p = sub.add_parser("dataset", help="generate a bird's-eye image / mask data set")
    p.add_argument("--out", type=Path, default=DEFAULT_DATA,
                   help=f"folder to write the data set to (default {DEFAULT_DATA})")
    _add_dataset_args(p)

    p = sub.add_parser("train", help="train the FCN on a data set")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA,
                   help=f"data set folder (default {DEFAULT_DATA})")
    p.add_argument("--out", type=Path, default=Path("out/perception/fcn8s_80x40.pt"),
                   help="model file to write (default out/perception/fcn8s_80x40.pt)")
    _add_train_args(p)

    p = sub.add_parser("evaluate", help="IoU / pixel accuracy on the held-out scenario")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA,
                   help=f"data set folder (default {DEFAULT_DATA})")
    p.add_argument("--model", type=Path, default=None, help="default: the shipped model")
    p.add_argument("--scenario", default="scenario3", help="'all' scores every sample")
    p.add_argument("--json", type=Path, default=None, help="also write the metrics as JSON")

    p = sub.add_parser("build-model", help="dataset + train + evaluate, store the metrics")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA,
                   help=f"data set folder (default {DEFAULT_DATA})")
    p.add_argument("--out", type=Path, default=None, help="default: the packaged model path")
    _add_dataset_args(p)
    _add_train_args(p)

    p = sub.add_parser("figure", help="Fig. 3.9-style picture for one pose")
    p.add_argument("--scenario", default="scenario1",
                   help="scenario1 (default), scenario2, scenario3 or right_lane")
    p.add_argument("--s", type=float, default=3.0, help="arc length along the lane (m)")
    p.add_argument("--lateral", type=float, default=0.05, help="offset, + right (m)")
    p.add_argument("--heading", type=float, default=5.0, help="heading error (deg)")
    p.add_argument("--direction", type=int, default=1, help="driving direction, 1 or -1")
    p.add_argument("--fov", type=float, default=15.0, help="vertical half FOV (deg)")
    p.add_argument("--out", type=Path, default=Path("out/perception/figure.png"),
                   help="PNG to write (default out/perception/figure.png)")

    args = ap.parse_args(argv)
    return exit_status(lambda: _run(args))


def _run(args: argparse.Namespace) -> int:
    """Run the chosen subcommand; returns the exit status."""
    if args.cmd == "dataset":
        _dataset(args, args.out)
    elif args.cmd == "train":
        from robotics.perception.dataset import load_dataset

        _train(args, load_dataset(args.data), args.out)
    elif args.cmd == "evaluate":
        from robotics.perception.dataset import load_dataset

        scen = None if args.scenario == "all" else args.scenario
        r = _evaluate(load_dataset(args.data), args.model, scen)
        if args.json:
            args.json.write_text(json.dumps(r, indent=2) + "\n")
    elif args.cmd == "build-model":
        from robotics.perception.fcn import default_model_path, load_model, save_model

        out = args.out or default_model_path(args.pixel_size)
        t0 = time.perf_counter()
        ds = _dataset(args, args.data)
        t_data = time.perf_counter() - t0
        res = _train(args, ds, out)
        r = _evaluate(ds, out, args.holdout or None)
        model, bev, info = load_model(out)
        metrics = dict(info["metrics"])
        metrics.update(
            holdout=r,
            dataset_seconds=round(t_data, 1),
            train_seconds=round(res.seconds, 1),
        )
        save_model(out, model, bev, train=info["train"], metrics=metrics)
        print(f"model with metrics written to {out}")
    elif args.cmd == "figure":
        from robotics.perception.figure import figure_for_pose

        figure_for_pose(
            args.scenario,
            s=args.s,
            lateral=args.lateral,
            heading_error_deg=args.heading,
            direction=args.direction,
            fov_deg=args.fov,
            path=args.out,
        )
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
