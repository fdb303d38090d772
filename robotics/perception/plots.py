"""A picture like the thesis's Fig. 3.9 ("FCN8 process") for one point cloud.

Panels: the cropped point cloud (top view, coloured by height), the bird's-eye height image,
the predicted mask against the ground truth (green: both, red: predicted only, blue: missed),
the Grid and the Laplacian edges (the lower half, which feeds the state, outlined), and the
state grid of every perception method.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotics._extras import needs_extra
from robotics.perception.base import CROP_X, CROP_Y, Perception, clean_points, crop

__all__ = ["mask_overlay", "plot_perception_figure", "plot_state"]

_EXTENT = (CROP_Y[1], CROP_Y[0], CROP_X[0], CROP_X[1])  # imshow: left = +y (left of robot)


def mask_overlay(pred: NDArray[Any], truth: NDArray[Any] | None) -> NDArray[np.float32]:
    """RGB image comparing a predicted mask with the truth.

    Returns
    -------
    ndarray of float32, shape (H, W, 3)
        Green where both are drivable, red where only the prediction is, blue where only the
        truth is; grey for the prediction alone when ``truth`` is None.
    """
    p = np.asarray(pred) > 0
    rgb = np.zeros((*p.shape, 3), dtype=np.float32)
    if truth is None:
        rgb[p] = 0.7
        return rgb
    t = np.asarray(truth) > 0
    rgb[p & t] = (0.1, 0.75, 0.2)
    rgb[p & ~t] = (0.9, 0.15, 0.1)
    rgb[~p & t] = (0.15, 0.3, 0.95)
    return rgb


def plot_state(state: NDArray[Any], ax: Any = None, title: str | None = None) -> Any:
    """Draw a state grid with its cell values; returns the ``Axes``."""
    with needs_extra(__name__):
        import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    ax.imshow(state, cmap="magma", interpolation="nearest")
    if state.size <= 64:
        vmax = float(state.max()) if state.size else 0.0
        for (r, c), v in np.ndenumerate(state):
            ax.text(
                c,
                r,
                f"{v:.0f}" if float(v).is_integer() else f"{v:.1f}",
                ha="center",
                va="center",
                fontsize=6,
                color="white" if v < 0.6 * vmax else "black",
            )
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=8)
    return ax


def plot_perception_figure(
    points: ArrayLike,
    perceptions: Mapping[str, Perception] | Sequence[Perception],
    *,
    truth_mask: NDArray[Any] | None = None,
    title: str | None = None,
    path: Path | str | None = None,
) -> Any:
    """Draw the Fig. 3.9-style panel for one sensor-frame point cloud.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Sensor-frame points (m).
    perceptions : mapping or sequence of Perception
        The methods whose state grids are drawn; the first FCN perception among them also
        provides the bird's-eye image, mask and edges (the other edge method is computed on
        the same mask).
    truth_mask : ndarray, shape (H, W), optional
        Ground-truth drivable mask for the comparison panel.
    title : str, optional
        Figure title.
    path : path-like, optional
        Write the figure there (PNG, 120 dpi).

    Returns
    -------
    matplotlib.figure.Figure
    """
    with needs_extra(__name__):
        import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from robotics.perception.birdseye import birdseye_image
    from robotics.perception.edges import grid_edges, laplacian_edges

    percs = (
        dict(perceptions) if isinstance(perceptions, Mapping) else {p.name: p for p in perceptions}
    )
    pts = crop(clean_points(points))
    results = {name: p.process(points) for name, p in percs.items()}
    fcn = next((r for r in results.values() if "mask" in r.images), None)
    n_top = 6
    n_bottom = max(1, len(results))
    fig = plt.figure(figsize=(max(11.0, 1.9 * n_bottom), 6.2), layout="constrained")
    grid = fig.add_gridspec(2, max(n_top, n_bottom))
    ax = [fig.add_subplot(grid[0, i]) for i in range(n_top)]

    a = ax[0]
    if len(pts):
        order = np.argsort(pts[:, 2])
        a.scatter(
            pts[order, 1],
            pts[order, 0],
            c=pts[order, 2],
            s=1.0,
            cmap="viridis",
            vmin=-0.30,
            vmax=-0.20,
        )
    a.set_xlim(CROP_Y[1], CROP_Y[0])
    a.set_ylim(*CROP_X)
    a.set_aspect("equal")
    a.set_title(f"point cloud ({len(pts)} pts)", fontsize=8)
    a.set_xlabel("y (m, left +)", fontsize=7)
    a.set_ylabel("x (m, forward)", fontsize=7)

    bev = fcn.images["birdseye"] if fcn is not None else birdseye_image(pts)
    ax[1].imshow(bev[0], cmap="gray", extent=_EXTENT, vmin=0, vmax=1)
    ax[1].set_title("bird's-eye height", fontsize=8)
    ax[2].imshow(bev[1], cmap="gray", extent=_EXTENT, vmin=0, vmax=1)
    ax[2].set_title("has a return", fontsize=8)
    if fcn is not None:
        mask = fcn.images["mask"]
        ax[3].imshow(mask_overlay(mask, truth_mask), extent=_EXTENT)
        ax[3].set_title("FCN mask vs truth" if truth_mask is not None else "FCN mask", fontsize=8)
        for a, e, name in (
            (ax[4], grid_edges(mask), "Grid edges"),
            (ax[5], laplacian_edges(mask), "Laplacian edges"),
        ):
            a.imshow(e, cmap="gray_r", extent=_EXTENT, vmin=0, vmax=1)
            a.add_patch(
                Rectangle(
                    (CROP_Y[0], 0.0),
                    CROP_Y[1] - CROP_Y[0],
                    2.0,
                    fill=False,
                    ec="tab:orange",
                    lw=1.2,
                )
            )
            a.set_title(name, fontsize=8)
    else:
        for a in ax[3:]:
            a.axis("off")
    for a in ax[1:]:
        a.tick_params(labelsize=6)
    for i, (name, r) in enumerate(results.items()):
        b = fig.add_subplot(grid[1, i])
        plot_state(
            r.state, b, f"{name} {r.state.shape[0]}×{r.state.shape[1]} (sum {r.state.sum():.0f})"
        )
    if title:
        fig.suptitle(title, fontsize=9)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig
