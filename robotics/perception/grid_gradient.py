"""Grid-gradient perception (thesis §3.1.2 "Gradient Thresholding"; docs/study.md, "Perceptions").

The crop is cut into fine cells (default 0.1 m forward × 0.2 m lateral, 40 × 10 cells); a cell
is an edge when the height spread ``max z − min z`` of its returns is at least a threshold
(default 0.01 m). The state sums the edge cells into a coarse grid (thesis: 4 × 8); fine cells
that straddle a coarse border are split by area, so the state's total is the number of edge
cells.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotics.perception.base import (
    CROP_X,
    CROP_Y,
    REFERENCE_MOUNT_HEIGHT,
    Perception,
    PerceptionResult,
    check_mount_height,
    pool_sum,
    validate_state_shape,
)
from robotics.perception.errors import PerceptionConfigError

__all__ = ["GridGradientPerception", "height_spread"]


def height_spread(
    points: NDArray[np.float32],
    fine_shape: tuple[int, int],
    x_range: tuple[float, float] = CROP_X,
    y_range: tuple[float, float] = CROP_Y,
) -> NDArray[np.float32]:
    """Per-cell ``max z − min z`` of the returns on a fine grid.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Cropped sensor-frame points (m).
    fine_shape : tuple of int
        ``(rows, cols)`` of the fine grid (rows far → near).
    x_range, y_range : tuple of float
        Crop extents (m).

    Returns
    -------
    ndarray of float32, shape ``fine_shape``
        Height spread (m); 0 for cells with fewer than two returns.
    """
    rows, cols = fine_shape
    n = rows * cols
    if len(points) == 0:
        return np.zeros(fine_shape, dtype=np.float32)
    dx = (x_range[1] - x_range[0]) / rows
    dy = (y_range[1] - y_range[0]) / cols
    r = np.clip(np.floor((x_range[1] - points[:, 0]) / dx).astype(np.intp), 0, rows - 1)
    c = np.clip(np.floor((y_range[1] - points[:, 1]) / dy).astype(np.intp), 0, cols - 1)
    flat = r * cols + c
    zmax = np.full(n, -np.inf, dtype=np.float32)
    zmin = np.full(n, np.inf, dtype=np.float32)
    np.maximum.at(zmax, flat, points[:, 2])
    np.minimum.at(zmin, flat, points[:, 2])
    spread = np.where(np.isfinite(zmax), zmax - zmin, 0.0).astype(np.float32)
    return spread.reshape(fine_shape)


class GridGradientPerception(Perception):
    """Count fine cells whose height spread marks an edge, per coarse state cell.

    Parameters
    ----------
    state_shape : tuple of int, default (4, 8)
        ``(rows, cols)`` of the state, each side 4..8 cells (rows far → near).
    cell_size : tuple of float, default (0.1, 0.2)
        Fine cell ``(forward, lateral)`` size (m); must divide the 4 m × 2 m crop.
    threshold : float, default 0.01
        Minimum ``max z − min z`` of an edge cell (m).
    mount_height : float, default 0.30
        LiDAR height above the ground (m); only height differences matter here, it is
        accepted for a uniform interface.
    """

    name = "grid_gradient"

    def __init__(
        self,
        state_shape: tuple[int, int] = (4, 8),
        cell_size: tuple[float, float] = (0.1, 0.2),
        threshold: float = 0.01,
        mount_height: float = REFERENCE_MOUNT_HEIGHT,
    ) -> None:
        self.state_shape = validate_state_shape(state_shape)
        fx, fy = (float(v) for v in cell_size)
        nx = (CROP_X[1] - CROP_X[0]) / fx if fx > 0 else -1.0
        ny = (CROP_Y[1] - CROP_Y[0]) / fy if fy > 0 else -1.0
        if min(nx, ny) < 1 or abs(nx - round(nx)) > 1e-6 or abs(ny - round(ny)) > 1e-6:
            raise PerceptionConfigError(
                f"cell_size (forward, lateral) must divide the 4 m × 2 m crop, got {cell_size!r}."
            )
        self.cell_size = (fx, fy)
        self.fine_shape = (round(nx), round(ny))
        thr = float(threshold)
        if not np.isfinite(thr) or thr <= 0:
            raise PerceptionConfigError(f"threshold must be > 0 m, got {threshold!r}.")
        self.threshold = thr
        self.mount_height = check_mount_height(mount_height)

    @property
    def state_high(self) -> float:
        """Largest possible cell value: the number of fine cells a state cell covers."""
        return (self.fine_shape[0] / self.state_shape[0]) * (
            self.fine_shape[1] / self.state_shape[1]
        )

    def process(self, points: ArrayLike) -> PerceptionResult:
        """Compute the height spread, the edge cells and the pooled state.

        Returns
        -------
        PerceptionResult
            ``images["spread"]`` (m) and ``images["edges"]`` (0/1) on the fine grid.
        """
        pts = self._prepare(points)
        spread = height_spread(pts, self.fine_shape)
        edges = (spread >= self.threshold).astype(np.float32)
        state = pool_sum(edges, self.state_shape)
        return PerceptionResult(state=state, points=pts, images={"spread": spread, "edges": edges})
