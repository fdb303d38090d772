"""Height-band perception (thesis §3.1.2 "Height Thresholding"; docs/study.md, "Perceptions").

Points whose height lies in a band just above the ground (default ``z ∈ [-0.26, -0.22] m`` in
the sensor frame of the 0.30 m mount, i.e. 0.04–0.08 m above the ground) are curb hits; the
state counts them on a coarse grid over the crop (thesis: 4 × 4).

This is the only height-band implementation: the registry's ``"height_band"``
(:mod:`robotics.perception.registry`) builds this class with the env's sensor height.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotics.perception.base import (
    REFERENCE_MOUNT_HEIGHT,
    Perception,
    PerceptionResult,
    check_mount_height,
    clean_points,
    count_grid,
    crop,
    validate_state_shape,
)
from robotics.perception.birdseye import BirdsEyeConfig, pixel_index
from robotics.perception.errors import PerceptionConfigError

__all__ = ["HeightBandPerception", "count_grid"]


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
    max_count : float, optional
        Upper bound of a cell count, reported as :attr:`state_high` for observation spaces
        (the envs pass the number of rays of a scan); default ``inf``.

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
        max_count: float | None = None,
    ) -> None:
        self.state_shape = validate_state_shape(state_shape)
        lo, hi = (float(v) for v in z_band)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise PerceptionConfigError(
                f"z_band must be (low, high) with low < high, got {z_band!r}."
            )
        self.z_band = (lo, hi)
        self.mount_height = check_mount_height(mount_height)
        if max_count is not None and not float(max_count) > 0:
            raise PerceptionConfigError(f"max_count must be > 0, got {max_count!r}.")
        self.max_count = None if max_count is None else float(max_count)
        # the band in this mount's own sensor frame: the points are compared unshifted
        shift = self.mount_height - REFERENCE_MOUNT_HEIGHT
        self._sensor_band = (lo - shift, hi - shift)

    @property
    def state_high(self) -> float:
        """Upper bound of a cell count: ``max_count`` when given, else ``inf``."""
        return float("inf") if self.max_count is None else self.max_count

    def __call__(self, points: ArrayLike) -> NDArray[np.float32]:
        """Band points per cell, float32 of ``state_shape`` (no plotting image is built)."""
        return count_grid(self._band_points(clean_points(points)), self.state_shape)

    def _band_points(self, raw: NDArray[np.float32]) -> NDArray[np.float32]:
        z = raw[:, 2]
        return raw[(z >= self._sensor_band[0]) & (z <= self._sensor_band[1])]

    def process(self, points: ArrayLike) -> PerceptionResult:
        """Count band points per cell.

        Returns
        -------
        PerceptionResult
            ``images["band_hits"]``: band points per 5 cm pixel (80 × 40), for plotting.
        """
        raw = clean_points(points)
        band = self._band_points(raw)
        # count_grid crops with inclusive bounds, like the envs' crop (robotics.sensors.lidar)
        state = count_grid(band, self.state_shape)
        pts = crop(raw)
        if self.mount_height != REFERENCE_MOUNT_HEIGHT and len(pts):
            pts = pts.copy()
            pts[:, 2] += np.float32(self.mount_height - REFERENCE_MOUNT_HEIGHT)
        cfg = BirdsEyeConfig()
        hits = np.zeros(cfg.shape, dtype=np.float32)
        band = crop(band)
        if len(band):
            r, c, inside = pixel_index(band, cfg)
            np.add.at(hits, (r[inside], c[inside]), 1.0)
        return PerceptionResult(state=state, points=pts, images={"band_hits": hits})
