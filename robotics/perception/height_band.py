"""Height-band perception (thesis §3.1.2 "Height Thresholding", spec §4).

Points whose height lies in a band just above the ground (default ``z ∈ [-0.26, -0.22] m`` in
the sensor frame of the 0.30 m mount, i.e. 0.04–0.08 m above the ground) are curb hits; the
state counts them on a coarse grid over the crop (thesis: 4 × 4).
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
    validate_state_shape,
)
from robotics.perception.birdseye import BirdsEyeConfig, pixel_index
from robotics.perception.errors import PerceptionConfigError

__all__ = ["HeightBandPerception", "count_grid"]


def count_grid(
    points: NDArray[np.float32],
    shape: tuple[int, int],
    x_range: tuple[float, float] = CROP_X,
    y_range: tuple[float, float] = CROP_Y,
) -> NDArray[np.float32]:
    """Count points per cell of a ``(rows, cols)`` grid over the crop.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Sensor-frame points (m), already cropped.
    shape : tuple of int
        ``(rows, cols)``; rows far → near, columns left → right.
    x_range, y_range : tuple of float
        Crop extents (m).

    Returns
    -------
    ndarray of float32, shape ``shape``
        Number of points per cell.
    """
    rows, cols = shape
    out = np.zeros(rows * cols, dtype=np.float32)
    if len(points) == 0:
        return out.reshape(shape)
    dx = (x_range[1] - x_range[0]) / rows
    dy = (y_range[1] - y_range[0]) / cols
    r = np.clip(np.floor((x_range[1] - points[:, 0]) / dx).astype(np.intp), 0, rows - 1)
    c = np.clip(np.floor((y_range[1] - points[:, 1]) / dy).astype(np.intp), 0, cols - 1)
    np.add.at(out, r * cols + c, 1.0)
    return out.reshape(shape)


class HeightBandPerception(Perception):
    """Count the returns in a height band per state cell.

    Parameters
    ----------
    state_shape : tuple of int, default (4, 4)
        ``(rows, cols)`` of the state, each side 4..8 cells (rows far → near).
    z_band : tuple of float, default (-0.26, -0.22)
        Band limits (m, sensor frame of the 0.30 m mount), inclusive.
    mount_height : float, default 0.30
        LiDAR height above the ground (m); the band is shifted with it.

    Examples
    --------
    >>> import numpy as np
    >>> p = HeightBandPerception()
    >>> curb = np.array([[1.5, 0.25, -0.24], [1.6, -0.25, -0.24], [1.7, 0.0, -0.30]])
    >>> p(curb).sum()
    np.float32(2.0)
    """

    name = "height_band"

    def __init__(
        self,
        state_shape: tuple[int, int] = (4, 4),
        z_band: tuple[float, float] = (-0.26, -0.22),
        mount_height: float = REFERENCE_MOUNT_HEIGHT,
    ) -> None:
        self.state_shape = validate_state_shape(state_shape)
        lo, hi = (float(v) for v in z_band)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise PerceptionConfigError(
                f"z_band must be (low, high) with low < high, got {z_band!r}."
            )
        self.z_band = (lo, hi)
        self.mount_height = check_mount_height(mount_height)

    def process(self, points: ArrayLike) -> PerceptionResult:
        """Count band points per cell.

        Returns
        -------
        PerceptionResult
            ``images["band_hits"]``: band points per 5 cm pixel (80 × 40), for plotting.
        """
        pts = self._prepare(points)
        z = pts[:, 2]
        band = pts[(z >= self.z_band[0]) & (z <= self.z_band[1])]
        state = count_grid(band, self.state_shape)
        cfg = BirdsEyeConfig()
        hits = np.zeros(cfg.shape, dtype=np.float32)
        if len(band):
            r, c, inside = pixel_index(band, cfg)
            np.add.at(hits, (r[inside], c[inside]), 1.0)
        return PerceptionResult(state=state, points=pts, images={"band_hits": hits})
