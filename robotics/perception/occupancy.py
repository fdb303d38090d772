"""The DQN's state: the binarised count grid of the crop points (count > 0 → 1).

By default only the lane points count: the points in the height band of the curbs (the
height band perception's filter, :mod:`robotics.perception.height_band`), as the thesis
filters the cloud to lane points before it bins it. ``z_band=None`` marks every crop point,
ground included (at the start pose of scenario 1, 162 of the 512 cells are then set, ~36
of them by curbs).

Rows run from far to near (row 0 at x = 4 m) and columns from left to right (column 0 at
y = +1 m), as every grid of this package (:mod:`robotics.perception.base`). The thesis's 512
inputs are 32 rows × 16 columns (0.125 m cells).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotics.perception.base import (
    CROP_X,
    CROP_Y,
    REFERENCE_MOUNT_HEIGHT,
    check_mount_height,
    clean_points,
    count_grid,
)
from robotics.perception.errors import PerceptionConfigError

__all__ = ["OccupancyGrid"]


class OccupancyGrid:
    """1.0 in every cell that holds at least one (lane) crop point, else 0.0.

    Parameters
    ----------
    state_shape : tuple of int
        ``(rows, cols)``, each 1..1024; default the thesis's 32 × 16.
    crop : tuple of float
        Crop box ``(x_min, x_max, y_min, y_max)`` (m).
    z_band : tuple of float or None, default (-0.26, -0.22)
        Height band (m, sensor frame of the 0.30 m mount, inclusive) of the points that
        count; None counts every crop point.
    mount_height : float, default 0.30
        LiDAR height above the ground (m); the band is shifted with it.
    """

    state_low = 0.0
    state_high = 1.0

    def __init__(
        self,
        state_shape: tuple[int, int] = (32, 16),
        crop: tuple[float, float, float, float] = (*CROP_X, *CROP_Y),
        z_band: tuple[float, float] | None = (-0.26, -0.22),
        mount_height: float = REFERENCE_MOUNT_HEIGHT,
    ) -> None:
        try:
            rows, cols = (int(n) for n in state_shape)
        except (TypeError, ValueError):
            raise PerceptionConfigError(
                f"state_shape must be two positive integers (rows, cols), got {state_shape!r}."
            ) from None
        if not (1 <= rows <= 1024 and 1 <= cols <= 1024):
            raise PerceptionConfigError(
                f"state_shape must have 1..1024 rows and columns, got {state_shape!r}."
            )
        self.state_shape = (rows, cols)
        self.crop = tuple(float(c) for c in crop)
        self.mount_height = check_mount_height(mount_height)
        self.z_band: tuple[float, float] | None = None
        self._sensor_band: tuple[float, float] | None = None
        if z_band is not None:
            try:
                lo, hi = (float(v) for v in z_band)
            except (TypeError, ValueError):
                lo = hi = float("nan")
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise PerceptionConfigError(
                    f"z_band must be (low, high) in m with low < high, or None; got {z_band!r}."
                )
            self.z_band = (lo, hi)
            shift = self.mount_height - REFERENCE_MOUNT_HEIGHT
            self._sensor_band = (lo - shift, hi - shift)

    def __call__(self, points: NDArray[np.float32]) -> NDArray[np.float32]:
        """Float32 grid of ``state_shape``: 1 where a cell holds a (band) point."""
        x0, x1, y0, y1 = self.crop
        if self._sensor_band is not None:
            points = clean_points(points)
            z = points[:, 2]
            points = points[(z >= self._sensor_band[0]) & (z <= self._sensor_band[1])]
        return (count_grid(points, self.state_shape, (x0, x1), (y0, y1)) > 0).astype(np.float32)
