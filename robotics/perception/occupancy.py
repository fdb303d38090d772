"""The DQN's state: the binarised count grid of all crop points (count > 0 → 1).

Rows run from far to near (row 0 at x = 4 m) and columns from left to right (column 0 at
y = +1 m), as every grid of this package (:mod:`robotics.perception.base`). The thesis's 512
inputs are 32 rows × 16 columns (0.125 m cells).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotics.perception.base import CROP_X, CROP_Y, count_grid
from robotics.perception.errors import PerceptionConfigError

__all__ = ["OccupancyGrid"]


class OccupancyGrid:
    """1.0 in every cell that holds at least one crop point, else 0.0.

    Parameters
    ----------
    state_shape : tuple of int
        ``(rows, cols)``, each 1..1024; default the thesis's 32 × 16.
    crop : tuple of float
        Crop box ``(x_min, x_max, y_min, y_max)`` (m).
    """

    state_low = 0.0
    state_high = 1.0

    def __init__(
        self,
        state_shape: tuple[int, int] = (32, 16),
        crop: tuple[float, float, float, float] = (*CROP_X, *CROP_Y),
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

    def __call__(self, points: NDArray[np.float32]) -> NDArray[np.float32]:
        """Float32 grid of ``state_shape``: 1 where a cell holds a point."""
        x0, x1, y0, y1 = self.crop
        return (count_grid(points, self.state_shape, (x0, x1), (y0, y1)) > 0).astype(np.float32)
