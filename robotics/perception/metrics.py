"""Segmentation metrics for drivable-area masks: IoU and pixel accuracy, overall and near returns.

"Near returns" are the pixels within ``radius`` pixels of a pixel with at least one LiDAR
return (the has-a-return channel, dilated). With the ±15° field of view the first ~1.1 m in
front of the robot is blind, so the network's mask there is extrapolated; the near-returns
figure says how well it segments where it has evidence.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

__all__ = ["grid_edge_error", "near_returns_mask", "segmentation_metrics"]


def near_returns_mask(hit: NDArray[np.generic], radius: int = 1) -> NDArray[np.bool_]:
    """Pixels within ``radius`` pixels (Chebyshev) of a return.

    Parameters
    ----------
    hit : ndarray, shape (..., H, W)
        Has-a-return channel (nonzero = return).
    radius : int, default 1
        Dilation radius (pixels); 0 keeps only the pixels with returns.

    Returns
    -------
    ndarray of bool, same shape as ``hit``
    """
    h = np.asarray(hit) > 0
    if radius <= 0:
        return h
    size = [1] * (h.ndim - 2) + [2 * radius + 1, 2 * radius + 1]
    return ndimage.maximum_filter(h, size=size, mode="constant", cval=False).astype(bool)


def segmentation_metrics(
    pred: NDArray[np.generic],
    truth: NDArray[np.generic],
    valid: NDArray[np.bool_] | None = None,
) -> dict[str, Any]:
    """IoU of the drivable class and pixel accuracy over a set of masks.

    Parameters
    ----------
    pred, truth : ndarray, shape (..., H, W)
        Predicted and true masks (nonzero = drivable).
    valid : ndarray of bool, optional
        Pixels to score (default: all).

    Returns
    -------
    dict
        ``"iou"`` = TP / (TP + FP + FN) pooled over all scored pixels, ``"pixel_accuracy"``,
        ``"mean_image_iou"`` (mean of per-image IoUs, images with an empty union count as 1),
        and ``"pixels"`` (number scored).
    """
    p = np.asarray(pred) > 0
    t = np.asarray(truth) > 0
    v = np.ones_like(p, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    tp = p & t & v
    fp = p & ~t & v
    fn = ~p & t & v
    tn = ~p & ~t & v
    n_tp, n_fp, n_fn, n_tn = (int(a.sum()) for a in (tp, fp, fn, tn))
    union = n_tp + n_fp + n_fn
    iou = n_tp / union if union else 1.0
    acc = (n_tp + n_tn) / max(1, n_tp + n_fp + n_fn + n_tn)
    if p.ndim >= 3:
        axes = tuple(range(p.ndim - 2, p.ndim))
        i_tp = tp.sum(axis=axes)
        i_union = (tp | fp | fn).sum(axis=axes)
        per = np.where(i_union > 0, i_tp / np.maximum(i_union, 1), 1.0)
        mean_iou = float(per.mean())
    else:
        mean_iou = iou
    return {
        "iou": float(iou),
        "pixel_accuracy": float(acc),
        "mean_image_iou": mean_iou,
        "pixels": int(v.sum()),
    }


def grid_edge_error(
    pred: NDArray[np.generic], truth: NDArray[np.generic], lower_fraction: float = 0.5
) -> dict[str, float | int | None]:
    """Column error of the Grid edges (first / last drivable pixel per row) in the lower rows.

    This is the error that reaches the ``fcn_grid`` state.

    Parameters
    ----------
    pred, truth : ndarray, shape (N, H, W)
        Predicted and true masks (nonzero = drivable).
    lower_fraction : float, default 0.5
        Share of the rows, from the bottom, that are scored.

    Returns
    -------
    dict
        ``"mean_px"`` and ``"p95_px"``: mean and 95th percentile of ``|column error|`` over
        both edges of every row where both masks have a drivable pixel, ``None`` when no row
        has (there is no edge to score); ``"scored_rows"``: the number of such rows;
        ``"missed_rows"``: share of the lower rows where exactly one of the two has none.
    """
    p = np.asarray(pred) > 0
    t = np.asarray(truth) > 0
    _, h, w = p.shape
    lo = h - max(1, round(h * lower_fraction))
    p, t = p[:, lo:], t[:, lo:]
    pa, ta = p.any(axis=2), t.any(axis=2)
    both = pa & ta
    first_p, first_t = p.argmax(axis=2), t.argmax(axis=2)
    last_p = w - 1 - p[:, :, ::-1].argmax(axis=2)
    last_t = w - 1 - t[:, :, ::-1].argmax(axis=2)
    err = np.concatenate([np.abs(first_p - first_t)[both], np.abs(last_p - last_t)[both]])
    return {
        "mean_px": float(err.mean()) if err.size else None,
        "p95_px": float(np.percentile(err, 95)) if err.size else None,
        "scored_rows": int(both.sum()),
        "missed_rows": float((pa ^ ta).mean()),
    }
