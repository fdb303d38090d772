"""Bird's-eye images of the LiDAR crop (thesis §3.1.2 "Data Processing").

Two channels per pixel:

* ``height``: the highest return in the pixel, ``z`` clipped to ``z_range`` (default
  ``[-0.30, -0.20] m`` in the sensor frame of the 0.30 m mount) and scaled to ``[0, 1]``
  (the thesis scales to 0..255; :func:`to_uint8` gives that);
* ``hit``: 1 where the pixel holds at least one return, else 0, since ground pixels and empty
  pixels both read 0 in the height channel.

Image rows run far → near (row 0 at ``x = 4 m``), columns left → right (column 0 at
``y = +1 m``). With the default 5 cm pixels the image is 80 × 40; with 2.5 cm it is 160 × 80.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics.perception.base import CROP_X, CROP_Y
from robotics.perception.errors import PerceptionConfigError

__all__ = ["BirdsEyeConfig", "birdseye_image", "pixel_centres", "pixel_index", "to_uint8"]


@dataclass(frozen=True)
class BirdsEyeConfig:
    """Geometry of a bird's-eye image.

    Parameters
    ----------
    pixel_size : float
        Pixel side (m); 0.05 gives 80 × 40, 0.025 gives 160 × 80. Must divide the crop.
    z_range : tuple of float
        Heights mapped to 0 and 1 in the height channel (m, sensor frame).
    x_range, y_range : tuple of float
        Crop extents (m): forward and lateral.
    """

    pixel_size: float = 0.05
    z_range: tuple[float, float] = (-0.30, -0.20)
    x_range: tuple[float, float] = CROP_X
    y_range: tuple[float, float] = CROP_Y

    def __post_init__(self) -> None:
        p = float(self.pixel_size)
        if not np.isfinite(p) or not (0.005 <= p <= 0.5):
            raise PerceptionConfigError(
                f"pixel_size must be between 0.005 m and 0.5 m, got {self.pixel_size!r}."
            )
        for name, (lo, hi) in (("x_range", self.x_range), ("y_range", self.y_range)):
            n = (hi - lo) / p
            if hi <= lo or abs(n - round(n)) > 1e-6:
                raise PerceptionConfigError(
                    f"{name} {(lo, hi)} m must be increasing and a whole number of {p} m pixels."
                )
        if not self.z_range[1] > self.z_range[0]:
            raise PerceptionConfigError(f"z_range must be increasing, got {self.z_range!r}.")

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the image: forward × lateral pixel counts."""
        p = self.pixel_size
        return (
            round((self.x_range[1] - self.x_range[0]) / p),
            round((self.y_range[1] - self.y_range[0]) / p),
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form for manifests and model files."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> BirdsEyeConfig:
        """Inverse of :meth:`to_dict`."""
        return cls(
            pixel_size=float(d["pixel_size"]),
            z_range=tuple(d["z_range"]),  # type: ignore[arg-type]
            x_range=tuple(d.get("x_range", CROP_X)),  # type: ignore[arg-type]
            y_range=tuple(d.get("y_range", CROP_Y)),  # type: ignore[arg-type]
        )


def pixel_index(
    points: NDArray[np.float32], cfg: BirdsEyeConfig
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]:
    """Row and column of each point's pixel.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Sensor-frame points (m).
    cfg : BirdsEyeConfig
        Image geometry.

    Returns
    -------
    rows, cols : ndarray of intp, shape (N,)
        Pixel indices (row 0 far, column 0 left); only meaningful where ``inside``.
    inside : ndarray of bool, shape (N,)
        Whether the point falls inside the image.
    """
    h, w = cfg.shape
    p = cfg.pixel_size
    r = np.floor((cfg.x_range[1] - points[:, 0]) / p).astype(np.intp)
    c = np.floor((cfg.y_range[1] - points[:, 1]) / p).astype(np.intp)
    inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
    return r, c, inside


def birdseye_image(
    points: NDArray[np.float32], cfg: BirdsEyeConfig | None = None
) -> NDArray[np.float32]:
    """Rasterise sensor-frame points into a two-channel bird's-eye image.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Finite sensor-frame points (m); points outside the crop are ignored.
    cfg : BirdsEyeConfig, optional
        Image geometry (default: 5 cm pixels, 80 × 40).

    Returns
    -------
    ndarray of float32, shape (2, H, W)
        Channel 0: highest ``z`` per pixel clipped to ``cfg.z_range`` and scaled to
        ``[0, 1]`` (0 where empty); channel 1: 1 where the pixel has a return.

    Examples
    --------
    >>> import numpy as np
    >>> img = birdseye_image(np.array([[2.0, 0.0, -0.25]], dtype=np.float32))
    >>> img.shape, float(img[0].max()), float(img[1].sum())
    ((2, 80, 40), 0.5, 1.0)
    """
    cfg = cfg or BirdsEyeConfig()
    h, w = cfg.shape
    out = np.zeros((2, h, w), dtype=np.float32)
    if len(points) == 0:
        return out
    r, c, inside = pixel_index(points, cfg)
    if not inside.any():
        return out
    flat = r[inside] * w + c[inside]
    z0, z1 = cfg.z_range
    scaled = np.clip((points[inside, 2] - z0) / (z1 - z0), 0.0, 1.0)
    height = np.zeros(h * w, dtype=np.float32)
    np.maximum.at(height, flat, scaled.astype(np.float32))
    hit = np.zeros(h * w, dtype=np.float32)
    hit[flat] = 1.0
    out[0] = height.reshape(h, w)
    out[1] = hit.reshape(h, w)
    return out


def pixel_centres(cfg: BirdsEyeConfig | None = None) -> NDArray[np.float64]:
    """Sensor-frame ``(x, y)`` of every pixel centre.

    Parameters
    ----------
    cfg : BirdsEyeConfig, optional
        Image geometry.

    Returns
    -------
    ndarray of float64, shape (H, W, 2)
        ``[..., 0]`` forward ``x`` (m), ``[..., 1]`` lateral ``y`` (m).
    """
    cfg = cfg or BirdsEyeConfig()
    h, w = cfg.shape
    p = cfg.pixel_size
    x = cfg.x_range[1] - (np.arange(h) + 0.5) * p
    y = cfg.y_range[1] - (np.arange(w) + 0.5) * p
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return np.stack([xx, yy], axis=-1)


def to_uint8(image: NDArray[np.float32]) -> NDArray[np.uint8]:
    """Scale a ``[0, 1]`` image to ``0..255`` ``uint8`` (the thesis's PNG encoding)."""
    return np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)
