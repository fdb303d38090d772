"""Training and evaluation of the FCN on a generated data set (see :mod:`.dataset`).

* :func:`train_fcn`: Adam on binary cross-entropy, mirror augmentation (a lane mirrored left to
  right is still a lane), validation IoU every epoch on a random share of the training
  scenarios, early stopping, and the best model written with its settings.
* :func:`evaluate_fcn`: IoU and pixel accuracy on the held-out scenario, overall, near
  returns and over the lower half of the image (the part that feeds the state).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra
from robotics.perception.dataset import PerceptionDataset
from robotics.perception.errors import PerceptionConfigError
from robotics.perception.metrics import grid_edge_error, near_returns_mask, segmentation_metrics

__all__ = ["TrainResult", "evaluate_fcn", "train_fcn"]


@dataclass
class TrainResult:
    """Outcome of :func:`train_fcn`.

    Attributes
    ----------
    model_path : Path
        Where the best model was written.
    best_epoch : int
        Epoch (1-based) with the best validation IoU.
    best_val_iou : float
        Its validation IoU.
    history : list of dict
        Per epoch: ``epoch``, ``train_loss``, ``val_iou``, ``val_pixel_accuracy``, ``seconds``.
    seconds : float
        Wall-clock training time (s).
    settings : dict
        The settings stored in the model file.
    """

    model_path: Path
    best_epoch: int
    best_val_iou: float
    history: list[dict[str, float]] = field(default_factory=list)
    seconds: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)


def _to_tensor_batch(images: NDArray[np.uint8]) -> Any:
    with needs_extra(__name__):
        import torch

    return torch.from_numpy(images.astype(np.float32) / 255.0)


def _predict(model: Any, images: NDArray[np.uint8], batch_size: int = 64) -> NDArray[np.float32]:
    with needs_extra(__name__):
        import torch

    model.eval()
    out = []
    with torch.inference_mode():
        for i in range(0, len(images), batch_size):
            x = _to_tensor_batch(images[i : i + batch_size])
            out.append(torch.sigmoid(model(x))[:, 0].numpy())
    return np.concatenate(out) if out else np.zeros((0, *images.shape[2:]), np.float32)


def train_fcn(
    dataset: PerceptionDataset,
    out: Path | str,
    *,
    holdout: str | None = "scenario3",
    val_fraction: float = 0.15,
    epochs: int = 60,
    batch_size: int = 16,
    lr: float = 3e-3,
    weight_decay: float = 1e-4,
    patience: int = 10,
    dice_weight: float = 0.5,
    widths: tuple[int, int, int, int] = (16, 32, 48, 64),
    head: int = 128,
    seed: int = 0,
    threads: int | None = None,
    progress: bool = True,
    max_seconds: float | None = None,
) -> TrainResult:
    """Train an :class:`~robotics.perception.fcn.FCN8s` and save the best model.

    Parameters
    ----------
    dataset : PerceptionDataset
        Images and masks (:func:`robotics.perception.dataset.load_dataset`).
    out : path-like
        Model file to write (the best epoch by validation IoU).
    holdout : str or None, default "scenario3"
        Scenario left out of training and validation (for :func:`evaluate_fcn`).
    val_fraction : float, default 0.15
        Share of the remaining samples used for validation.
    epochs : int, default 60
        Maximum number of epochs.
    batch_size : int, default 16
    lr : float, default 3e-3
        Adam learning rate (cosine-decayed to 5 % over ``epochs``).
    weight_decay : float, default 1e-4
    patience : int, default 10
        Stop after this many epochs without a better validation IoU.
    dice_weight : float, default 0.5
        Weight of a soft Dice term added to the cross-entropy (it rewards overlap directly).
    widths, head : network size, see :class:`~robotics.perception.fcn.FCN8s`.
    seed : int, default 0
        Seeds the split, the initial weights and the batch order.
    threads : int, optional
        ``torch.set_num_threads`` for training (default: leave as is).
    progress : bool, default True
        Show a tqdm progress bar.
    max_seconds : float, optional
        Stop after the epoch in which this wall-clock time is exceeded.

    Returns
    -------
    TrainResult

    Raises
    ------
    PerceptionConfigError
        When the data set leaves no training or validation samples.
    """
    with needs_extra(__name__):
        import torch
        from torch import nn

    from robotics.perception.fcn import FCN8s, save_model

    if threads:
        torch.set_num_threads(int(threads))
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    scen = dataset.meta["scenario"]
    pool = np.flatnonzero(scen != holdout) if holdout else np.arange(len(dataset))
    if len(pool) < 4:
        raise PerceptionConfigError(
            f"need at least 4 samples outside the held-out scenario {holdout!r}, got {len(pool)}."
        )
    pool = rng.permutation(pool)
    n_val = max(1, round(val_fraction * len(pool)))
    val_idx, train_idx = np.sort(pool[:n_val]), pool[n_val:]
    x_val, y_val = dataset.images[val_idx], dataset.masks[val_idx]

    model = FCN8s(in_channels=dataset.images.shape[1], widths=widths, head=head)
    opt = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=epochs, eta_min=lr * 0.05)
    loss_fn = nn.BCEWithLogitsLoss()
    settings: dict[str, Any] = {
        "dataset": str(dataset.path) if dataset.path else None,
        "dataset_version": dataset.manifest.get("version"),
        "dataset_seed": dataset.manifest.get("seed"),
        "dataset_samples": len(dataset),
        "holdout": holdout,
        "train_samples": len(train_idx),
        "val_samples": len(val_idx),
        "epochs_max": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "weight_decay": weight_decay,
        "patience": patience,
        "dice_weight": dice_weight,
        "seed": seed,
        "augment": "mirror left-right",
        "loss": f"BCEWithLogits + {dice_weight} soft Dice",
        "n_parameters": model.n_parameters(),
    }
    bar = None
    if progress:
        with needs_extra(__name__):
            from tqdm.auto import tqdm

        bar = tqdm(total=epochs, desc="train FCN", unit="epoch")
    best_iou, best_epoch, bad = -1.0, 0, 0
    history: list[dict[str, float]] = []
    t_start = time.perf_counter()
    out = Path(out)
    for epoch in range(1, epochs + 1):
        t0 = time.perf_counter()
        model.train()
        order = rng.permutation(train_idx)
        losses = []
        for i in range(0, len(order), batch_size):
            idx = np.sort(order[i : i + batch_size])
            if len(idx) < 2:  # batch norm needs two samples
                continue
            x = _to_tensor_batch(dataset.images[idx])
            y = torch.from_numpy(dataset.masks[idx].astype(np.float32))[:, None]
            flip = torch.from_numpy(rng.random(len(idx)) < 0.5)
            x[flip] = x[flip].flip(-1)
            y[flip] = y[flip].flip(-1)
            opt.zero_grad()
            logits = model(x)
            loss = loss_fn(logits, y)
            if dice_weight > 0:
                prob = torch.sigmoid(logits)
                inter = (prob * y).sum(dim=(1, 2, 3))
                union = (prob + y).sum(dim=(1, 2, 3))
                loss = loss + dice_weight * (1.0 - (2 * inter + 1.0) / (union + 1.0)).mean()
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        sched.step()
        prob = _predict(model, x_val)
        m = segmentation_metrics(prob > 0.5, y_val)
        rec = {
            "epoch": epoch,
            "train_loss": float(np.mean(losses)) if losses else float("nan"),
            "val_iou": m["iou"],
            "val_pixel_accuracy": m["pixel_accuracy"],
            "seconds": time.perf_counter() - t0,
        }
        history.append(rec)
        if m["iou"] > best_iou:
            best_iou, best_epoch, bad = m["iou"], epoch, 0
            settings.update(best_epoch=best_epoch, best_val_iou=best_iou)
            from robotics.perception.birdseye import BirdsEyeConfig

            save_model(
                out,
                model,
                BirdsEyeConfig.from_dict(dataset.manifest["birdseye"]),
                train=settings,
                metrics={
                    "val_iou": best_iou,
                    "val_pixel_accuracy": m["pixel_accuracy"],
                    "history": [dict(h) for h in history],
                },
            )
        else:
            bad += 1
        if bar is not None:
            bar.set_postfix(
                loss=f"{rec['train_loss']:.3f}", val_iou=f"{m['iou']:.3f}", best=f"{best_iou:.3f}"
            )
            bar.update(1)
        if bad >= patience:
            break
        if max_seconds is not None and time.perf_counter() - t_start > max_seconds:
            break
    if bar is not None:
        bar.close()
    seconds = time.perf_counter() - t_start
    return TrainResult(out, best_epoch, best_iou, history, seconds, settings)


def evaluate_fcn(
    dataset: PerceptionDataset,
    model_path: Path | str | None = None,
    *,
    scenario: str | None = "scenario3",
    near_radius: int = 1,
    threshold: float = 0.5,
) -> dict[str, Any]:
    """Score a model on the samples of one scenario (the held-out one by default).

    Parameters
    ----------
    dataset : PerceptionDataset
    model_path : path-like, optional
        Model file (default: the shipped model).
    scenario : str or None, default "scenario3"
        Scenario to score; ``None`` scores every sample.
    near_radius : int, default 1
        Pixels within this many pixels of a return count as "near returns".
    threshold : float, default 0.5
        Probability threshold of the mask.

    Returns
    -------
    dict
        ``"overall"``, ``"near_returns"``, ``"lower_half"`` (each from
        :func:`~robotics.perception.metrics.segmentation_metrics`),
        ``"grid_edge_error_lower_half"`` (:func:`~robotics.perception.metrics.grid_edge_error`,
        pixels), per-FOV breakdowns
        ``"fov_15"`` / ``"fov_30"`` (overall IoU), ``"samples"``, ``"scenario"``, ``"model"``.

    Raises
    ------
    PerceptionConfigError
        When no sample of ``scenario`` is in the data set.
    """
    from robotics.perception.fcn import load_model

    model, bev, info = load_model(model_path)
    ds_bev = dataset.manifest.get("birdseye", {})
    if tuple(bev.shape) != tuple(dataset.images.shape[2:]):
        raise PerceptionConfigError(
            f"model {info['path']} expects {bev.shape} images, the data set has "
            f"{dataset.images.shape[2:]} (pixel size {ds_bev.get('pixel_size')} m)."
        )
    sel = (
        np.flatnonzero(dataset.meta["scenario"] == scenario)
        if scenario
        else np.arange(len(dataset))
    )
    if len(sel) == 0:
        raise PerceptionConfigError(
            f"no samples of scenario {scenario!r} in {dataset.path}; it has "
            f"{sorted(set(dataset.meta['scenario'].tolist()))}."
        )
    images, truth = dataset.images[sel], dataset.masks[sel]
    prob = _predict(model, images)
    pred = prob > threshold
    near = near_returns_mask(images[:, 1], near_radius)
    h = truth.shape[1]
    lower = np.zeros_like(near)
    lower[:, h // 2 :, :] = True
    result: dict[str, Any] = {
        "scenario": scenario,
        "samples": len(sel),
        "model": info["path"],
        "overall": segmentation_metrics(pred, truth),
        "near_returns": segmentation_metrics(pred, truth, near),
        "lower_half": segmentation_metrics(pred, truth, lower),
        "near_radius_px": near_radius,
        "grid_edge_error_lower_half": grid_edge_error(pred, truth),
    }
    fov = dataset.meta.get("fov_deg")
    if fov is not None:
        fov = fov[sel]
        for f in sorted(set(fov.tolist())):
            k = fov == f
            result[f"fov_{round(f)}"] = segmentation_metrics(pred[k], truth[k])["iou"]
    return result
