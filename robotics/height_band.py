"""Count-grid perceptions of the crop: the height band (spec §4) and the DQN's occupancy grid.

Grid convention (shared with ``robotics.perception``): rows run from **far to near** (row 0 is
the far edge of the crop, x = 4 m) and columns from **left to right** (column 0 is y = +1 m),
as in a picture taken from above with the robot at the bottom.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["HeightBandGrid", "OccupancyGrid", "count_grid"]

_CROP = (0.0, 4.0, -1.0, 1.0)


def _check_shape(shape: tuple[int, int], what: str) -> tuple[int, int]:
    try:
        rows, cols = (int(n) for n in shape)
    except (TypeError, ValueError):
        raise ValueError(
            f"{what} must be two positive integers (rows, cols), got {shape!r}"
        ) from None
    if rows < 1 or cols < 1 or rows > 1024 or cols > 1024:
        raise ValueError(f"{what} must have 1..1024 rows and columns, got {shape!r}")
    return rows, cols


def count_grid(
    points: NDArray[np.floating],
    shape: tuple[int, int],
    crop: tuple[float, float, float, float] = _CROP,
) -> NDArray[np.float32]:
    """Count sensor-frame points per cell of a grid over the crop.

    Parameters
    ----------
    points : ndarray, shape (N, 3) or (N, 2)
        Sensor-frame points (m); points outside the crop are ignored.
    shape : tuple of int
        ``(rows, cols)``: rows along x (far to near), columns along y (left to right).
    crop : tuple of float
        ``(x_min, x_max, y_min, y_max)`` (m).

    Returns
    -------
    ndarray of float32, shape ``shape``
        Point counts.
    """
    rows, cols = shape
    x0, x1, y0, y1 = crop
    pts = np.asarray(points)
    counts = np.zeros(rows * cols, dtype=np.float32)
    if len(pts) == 0:
        return counts.reshape(rows, cols)
    x, y = pts[:, 0].astype(np.float64), pts[:, 1].astype(np.float64)
    inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    x, y = x[inside], y[inside]
    r = np.minimum(((x1 - x) / (x1 - x0) * rows).astype(np.int64), rows - 1)
    c = np.minimum(((y1 - y) / (y1 - y0) * cols).astype(np.int64), cols - 1)
    np.add.at(counts, r * cols + c, 1.0)
    return counts.reshape(rows, cols)


class HeightBandGrid:
    """Count the curb hits, points in a height band above the ground, on a coarse grid.

    With the 0.30 m mount the default band is sensor-frame z in [-0.26, -0.22] m (4–8 cm
    above the ground, where 6 cm curbs are hit and the ground is not).

    Parameters
    ----------
    state_shape : tuple of int
        ``(rows, cols)`` of the grid (thesis: 4×4).
    sensor_height : float
        Sensor height above the ground (m); the band follows it.
    band : tuple of float
        ``(low, high)`` heights above the ground (m).
    crop : tuple of float
        Crop box (m).
    max_count : int
        Upper bound of a cell count (for the observation space).
    """

    def __init__(
        self,
        state_shape: tuple[int, int] = (4, 4),
        *,
        sensor_height: float = 0.30,
        band: tuple[float, float] = (0.04, 0.08),
        crop: tuple[float, float, float, float] = _CROP,
        max_count: int = 28_800,
    ) -> None:
        self.state_shape = _check_shape(state_shape, "state_shape")
        if not (math.isfinite(sensor_height) and sensor_height > 0):
            raise ValueError(f"sensor_height must be > 0 m, got {sensor_height!r}")
        lo, hi = float(band[0]), float(band[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"band must be (low, high) heights with low < high, got {band!r}")
        self.z_band = (lo - sensor_height, hi - sensor_height)
        self.crop = crop
        self.state_low = 0.0
        self.state_high = float(max_count)

    def __call__(self, points: NDArray[np.float32]) -> NDArray[np.float32]:
        """Counts of band points per cell, float32 of ``state_shape``."""
        pts = np.asarray(points)
        if len(pts) == 0:
            return np.zeros(self.state_shape, dtype=np.float32)
        z = pts[:, 2]
        sel = pts[(z >= self.z_band[0]) & (z <= self.z_band[1])]
        return count_grid(sel, self.state_shape, self.crop)


class OccupancyGrid:
    """Binarised count grid of all crop points (count > 0 → 1): the DQN state (spec §6).

    Parameters
    ----------
    state_shape : tuple of int
        ``(rows, cols)``; the thesis's 512 inputs are 32 rows × 16 columns (0.125 m cells).
    crop : tuple of float
        Crop box (m).
    """

    def __init__(
        self,
        state_shape: tuple[int, int] = (32, 16),
        crop: tuple[float, float, float, float] = _CROP,
    ) -> None:
        self.state_shape = _check_shape(state_shape, "state_shape")
        self.crop = crop
        self.state_low = 0.0
        self.state_high = 1.0

    def __call__(self, points: NDArray[np.float32]) -> NDArray[np.float32]:
        """1.0 where a cell holds at least one point, else 0.0; float32 of ``state_shape``."""
        return (count_grid(points, self.state_shape, self.crop) > 0).astype(np.float32)
