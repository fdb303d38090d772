"""The perception interface: LiDAR crop points in, a small ``float32`` state grid out.

Conventions (shared by every perception in this package)
--------------------------------------------------------
* Points are ``(N, 3)`` arrays in the **sensor frame**: ``x`` forward, ``y`` left, ``z`` up,
  in metres. With the default 0.30 m mount the ground lies at ``z ≈ -0.30 m``.
* The crop is forward ``x ∈ [0, 4] m`` × lateral ``y ∈ [-1, 1] m`` (:data:`CROP_X`,
  :data:`CROP_Y`). Every perception crops again, so passing a full scan is allowed.
* Rows of every image and state grid run from **far to near** (row 0 is the far edge,
  ``x = 4 m``; the last row is next to the robot) and columns from **left to right** (column 0
  is ``y = +1 m``), as in a picture taken from above with the robot at the bottom.
* Non-finite points (NaN or inf in any coordinate) are dropped; an empty cloud gives an
  all-zero state.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotics.perception.errors import PerceptionConfigError

__all__ = [
    "CROP_X",
    "CROP_Y",
    "MAX_STATE_SIDE",
    "MIN_STATE_SIDE",
    "Perception",
    "PerceptionResult",
    "clean_points",
    "count_grid",
    "crop",
    "overlap_matrix",
    "pool_sum",
    "validate_state_shape",
]

#: Forward extent of the crop in the sensor frame (m).
CROP_X: tuple[float, float] = (0.0, 4.0)
#: Lateral extent of the crop in the sensor frame (m); positive is left.
CROP_Y: tuple[float, float] = (-1.0, 1.0)
#: Smallest allowed state side (cells).
MIN_STATE_SIDE = 4
#: Largest allowed state side (cells).
MAX_STATE_SIDE = 8
#: Mount height the default z bands refer to (m).
REFERENCE_MOUNT_HEIGHT = 0.30


def validate_state_shape(
    shape: tuple[int, int] | list[int],
    *,
    lo: int = MIN_STATE_SIDE,
    hi: int = MAX_STATE_SIDE,
    what: str = "state_shape",
) -> tuple[int, int]:
    """Check a ``(rows, cols)`` state resolution.

    Parameters
    ----------
    shape : tuple of int
        ``(rows, cols)``: rows along the forward axis, columns along the lateral axis.
    lo, hi : int
        Allowed range of each side (cells), inclusive.
    what : str
        Name used in the error message.

    Returns
    -------
    tuple of int
        The validated shape.

    Raises
    ------
    PerceptionConfigError
        When the shape is not two integers in ``[lo, hi]``.
    """
    try:
        rows, cols = (int(s) for s in shape)
        ok = all(float(s) == int(s) for s in shape)
    except (TypeError, ValueError):
        raise PerceptionConfigError(
            f"{what} must be two integers (rows, cols), got {shape!r}."
        ) from None
    if not ok or not (lo <= rows <= hi and lo <= cols <= hi):
        raise PerceptionConfigError(
            f"{what} must be (rows, cols) with each side in [{lo}, {hi}] cells, got {shape!r}."
        )
    return rows, cols


def clean_points(points: ArrayLike) -> NDArray[np.float32]:
    """Return the finite rows of a point cloud as a contiguous ``(N, 3)`` ``float32`` array.

    Parameters
    ----------
    points : array_like, shape (N, 3) or (N, >3)
        Sensor-frame points (m). Extra columns (e.g. intensity) are dropped.

    Returns
    -------
    ndarray of float32, shape (M, 3)
        The points with no NaN or inf coordinate, ``M <= N``.

    Raises
    ------
    PerceptionConfigError
        When ``points`` is not two-dimensional with at least three columns.
    """
    arr = np.asarray(points, dtype=np.float32)
    if arr.size == 0:
        return np.zeros((0, 3), dtype=np.float32)
    if arr.ndim != 2 or arr.shape[1] < 3:
        raise PerceptionConfigError(
            f"points must be an (N, 3) array of sensor-frame x, y, z in metres, "
            f"got shape {arr.shape}."
        )
    arr = arr[:, :3]
    finite = np.isfinite(arr).all(axis=1)
    return np.ascontiguousarray(arr[finite])


def crop(
    points: NDArray[np.float32],
    x_range: tuple[float, float] = CROP_X,
    y_range: tuple[float, float] = CROP_Y,
) -> NDArray[np.float32]:
    """Keep the points inside the forward × lateral crop.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Finite sensor-frame points (m).
    x_range : tuple of float
        Forward limits ``[x_min, x_max)`` (m).
    y_range : tuple of float
        Lateral limits ``(y_min, y_max]`` (m).

    Returns
    -------
    ndarray, shape (M, 3)
        The points with ``x_min <= x < x_max`` and ``y_min < y <= y_max``; the half-open
        sides match the pixel binning of :func:`robotics.perception.birdseye.pixel_index`.
    """
    x, y = points[:, 0], points[:, 1]
    keep = (x >= x_range[0]) & (x < x_range[1]) & (y > y_range[0]) & (y <= y_range[1])
    return points[keep]


def count_grid(
    points: ArrayLike,
    shape: tuple[int, int],
    x_range: tuple[float, float] = CROP_X,
    y_range: tuple[float, float] = CROP_Y,
) -> NDArray[np.float32]:
    """Count points per cell of a ``(rows, cols)`` grid over the crop.

    The one count grid of the package: the height band's state and the DQN env's occupancy
    grid (:class:`robotics.perception.occupancy.OccupancyGrid`) are both built on it.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Sensor-frame points (m); only x and y are used. Points outside the crop are ignored;
        the bounds are inclusive (a point at ``x = x_max`` falls in row 0, one at
        ``y = y_min`` in the last column), as in :func:`robotics.sensors.lidar.crop_points`.
    shape : tuple of int
        ``(rows, cols)``; rows far → near (row 0 at ``x = x_max``), columns left → right
        (column 0 at ``y = y_max``).
    x_range, y_range : tuple of float
        Crop extents (m).

    Returns
    -------
    ndarray of float32, shape ``shape``
        Number of points per cell.
    """
    rows, cols = (int(n) for n in shape)
    x0, x1 = (float(v) for v in x_range)
    y0, y1 = (float(v) for v in y_range)
    pts = np.asarray(points)
    counts = np.zeros(rows * cols, dtype=np.float32)
    if len(pts) == 0:
        return counts.reshape(rows, cols)
    # float64 cell arithmetic, so a point's cell does not depend on the input dtype
    x, y = pts[:, 0].astype(np.float64), pts[:, 1].astype(np.float64)
    inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    x, y = x[inside], y[inside]
    r = np.minimum(((x1 - x) / (x1 - x0) * rows).astype(np.int64), rows - 1)
    c = np.minimum(((y1 - y) / (y1 - y0) * cols).astype(np.int64), cols - 1)
    np.add.at(counts, r * cols + c, 1.0)
    return counts.reshape(rows, cols)


def overlap_matrix(n_fine: int, n_coarse: int) -> NDArray[np.float32]:
    """Fraction of each fine cell that falls into each coarse cell along one axis.

    Both grids span the same interval; fine cell ``i`` covers ``[i, i+1) / n_fine`` and coarse
    cell ``j`` covers ``[j, j+1) / n_coarse``. Summing with this matrix conserves the total.

    Parameters
    ----------
    n_fine : int
        Number of fine cells (>= 1).
    n_coarse : int
        Number of coarse cells (>= 1).

    Returns
    -------
    ndarray of float32, shape (n_coarse, n_fine)
        Each column sums to 1.
    """
    f_edges = np.linspace(0.0, 1.0, n_fine + 1)
    c_edges = np.linspace(0.0, 1.0, n_coarse + 1)
    lo = np.maximum(c_edges[:-1, None], f_edges[None, :-1])
    hi = np.minimum(c_edges[1:, None], f_edges[None, 1:])
    frac = np.clip(hi - lo, 0.0, None) * n_fine
    frac[frac < 1e-9] = 0.0
    return frac.astype(np.float32)


def pool_sum(image: NDArray[Any], shape: tuple[int, int]) -> NDArray[np.float32]:
    """Sum an image into a coarser grid, splitting fine cells that straddle a coarse border.

    Parameters
    ----------
    image : ndarray, shape (H, W)
        Fine grid of counts or 0/1 flags.
    shape : tuple of int
        ``(rows, cols)`` of the coarse grid.

    Returns
    -------
    ndarray of float32, shape ``shape``
        Coarse sums; ``result.sum() == image.sum()`` up to rounding. When ``H`` and ``W`` are
        multiples of ``rows`` and ``cols`` this is an exact block sum.
    """
    img = np.asarray(image, dtype=np.float32)
    a = overlap_matrix(img.shape[0], shape[0])
    b = overlap_matrix(img.shape[1], shape[1])
    return (a @ img @ b.T).astype(np.float32)


@dataclass
class PerceptionResult:
    """What a perception computed for one point cloud.

    Attributes
    ----------
    state : ndarray of float32, shape ``state_shape``
        The state grid fed to the controller (counts per cell).
    points : ndarray of float32, shape (M, 3)
        The finite, cropped points the state was computed from (sensor frame, m).
    images : dict of str to ndarray
        Intermediate images for plotting, each with rows far → near and columns
        left → right (e.g. ``"birdseye"``, ``"probability"``, ``"mask"``, ``"edges"``).
    """

    state: NDArray[np.float32]
    points: NDArray[np.float32]
    images: dict[str, NDArray[Any]] = field(default_factory=dict)


class Perception(ABC):
    """Base class: a callable that maps sensor-frame points to a ``float32`` state grid.

    Subclasses set :attr:`name`, :attr:`state_shape` and implement :meth:`process`.
    ``__call__`` returns only the state, which is what environments need.

    Attributes
    ----------
    name : str
        Registry name (e.g. ``"grid_gradient"``).
    state_shape : tuple of int
        ``(rows, cols)`` of the state grid.
    mount_height : float
        LiDAR height above the ground (m); z bands defined for the 0.30 m mount are shifted
        by ``mount_height - 0.30`` so a low mount sees the same bands above the ground.
    state_low, state_high : float
        Bounds of every state cell, for observation spaces.
    """

    name: ClassVar[str] = "perception"
    state_shape: tuple[int, int]
    mount_height: float = REFERENCE_MOUNT_HEIGHT
    #: Lower bound of every state cell (the envs build their observation space from it).
    state_low: float = 0.0

    @property
    def state_high(self) -> float:
        """Upper bound of every state cell (``inf`` unless a subclass knows better)."""
        return float("inf")

    def __call__(self, points: ArrayLike) -> NDArray[np.float32]:
        """Return the state grid for ``points``.

        Parameters
        ----------
        points : array_like, shape (N, 3)
            Sensor-frame points (m).

        Returns
        -------
        ndarray of float32, shape ``state_shape``
        """
        return self.process(points).state

    @abstractmethod
    def process(self, points: ArrayLike) -> PerceptionResult:
        """Compute the state and the intermediate images for one point cloud."""

    def _prepare(self, points: ArrayLike) -> NDArray[np.float32]:
        """Drop non-finite points, shift z to the 0.30 m reference mount and crop."""
        pts = clean_points(points)
        if self.mount_height != REFERENCE_MOUNT_HEIGHT and len(pts):
            pts = pts.copy()
            pts[:, 2] += np.float32(self.mount_height - REFERENCE_MOUNT_HEIGHT)
        return crop(pts)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(state_shape={self.state_shape})"


def check_mount_height(mount_height: float) -> float:
    """Validate a mount height in metres (0.02 m .. 2 m) and return it as ``float``.

    Raises
    ------
    PerceptionConfigError
        When the height is not finite or outside the range.
    """
    h = float(mount_height)
    if not np.isfinite(h) or not (0.02 <= h <= 2.0):
        raise PerceptionConfigError(
            f"mount_height must be between 0.02 m and 2 m, got {mount_height!r}."
        )
    return h
