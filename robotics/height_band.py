"""The DQN's occupancy grid (spec §6) and the names the envs import for the count grids.

The count grid and the height band live in :mod:`robotics.perception` (one implementation
for the perception package and the envs):

* :func:`count_grid` is :func:`robotics.perception.base.count_grid`;
* the envs' ``"height_band"`` is :class:`robotics.perception.HeightBandPerception`;
  :class:`HeightBandGrid` is kept as a thin constructor with this module's older signature
  (band heights above the ground, ``sensor_height``).

Grid convention (shared with ``robotics.perception``): rows run from **far to near** (row 0 is
the far edge of the crop, x = 4 m) and columns from **left to right** (column 0 is y = +1 m),
as in a picture taken from above with the robot at the bottom.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from robotics.perception.base import CROP_X, CROP_Y, REFERENCE_MOUNT_HEIGHT, count_grid
from robotics.perception.height_band import HeightBandPerception

__all__ = ["HeightBandGrid", "OccupancyGrid", "count_grid"]

_CROP = (*CROP_X, *CROP_Y)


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


class HeightBandGrid(HeightBandPerception):
    """:class:`~robotics.perception.HeightBandPerception` built from heights above the ground.

    Parameters
    ----------
    state_shape : tuple of int
        ``(rows, cols)`` of the grid (thesis: 4×4; each side 4..8).
    sensor_height : float
        Sensor height above the ground (m); the band follows it.
    band : tuple of float
        ``(low, high)`` heights above the ground (m); (0.04, 0.08) is the sensor-frame band
        z ∈ [-0.26, -0.22] m of the 0.30 m mount.
    crop : tuple of float
        Crop box (m); only the standard ``(0, 4, -1, 1)`` is supported.
    max_count : int
        Upper bound of a cell count (for the observation space).
    """

    def __init__(
        self,
        state_shape: tuple[int, int] = (4, 4),
        *,
        sensor_height: float = REFERENCE_MOUNT_HEIGHT,
        band: tuple[float, float] = (0.04, 0.08),
        crop: tuple[float, float, float, float] = _CROP,
        max_count: int = 28_800,
    ) -> None:
        lo, hi = float(band[0]), float(band[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"band must be (low, high) heights with low < high, got {band!r}")
        if tuple(float(c) for c in crop) != _CROP:
            raise ValueError(f"the height band counts over the crop {_CROP}, got {crop!r}")
        super().__init__(
            state_shape,
            z_band=(lo - REFERENCE_MOUNT_HEIGHT, hi - REFERENCE_MOUNT_HEIGHT),
            mount_height=sensor_height,
            max_count=max_count,
        )


class OccupancyGrid:
    """Binarised count grid of all crop points (count > 0 → 1): the DQN state (spec §6).

    Parameters
    ----------
    state_shape : tuple of int
        ``(rows, cols)``; the thesis's 512 inputs are 32 rows × 16 columns (0.125 m cells).
    crop : tuple of float
        Crop box ``(x_min, x_max, y_min, y_max)`` (m).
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
        x0, x1, y0, y1 = self.crop
        return (count_grid(points, self.state_shape, (x0, x1), (y0, y1)) > 0).astype(np.float32)
