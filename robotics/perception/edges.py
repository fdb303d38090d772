"""Edge extraction from a drivable-area mask and pooling to the state (thesis §3.1.2 c).

* **Grid**: per image row, the first and the last drivable column are edge pixels.
* **Laplacian**: Gaussian blur, 4-neighbour Laplacian, absolute value, threshold (the thesis
  used OpenCV's ``GaussianBlur``/``Laplacian``/``convertScaleAbs``/``threshold``; here
  ``scipy.ndimage``).

Only the lower (near) part of the edge image feeds the state (thesis: the lower half), summed
into ``(rows, cols)`` cells.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from robotics.perception.base import pool_sum, validate_state_shape
from robotics.perception.errors import PerceptionConfigError

__all__ = ["EDGE_METHODS", "extract_edges", "grid_edges", "laplacian_edges", "pool_lower"]

EDGE_METHODS = ("grid", "laplacian")
_LAPLACE_4 = np.array([[0.0, 1.0, 0.0], [1.0, -4.0, 1.0], [0.0, 1.0, 0.0]], dtype=np.float32)


def grid_edges(mask: NDArray[np.generic]) -> NDArray[np.float32]:
    """Mark the first and last drivable column of every image row.

    Parameters
    ----------
    mask : ndarray, shape (H, W)
        Drivable area (nonzero = drivable).

    Returns
    -------
    ndarray of float32, shape (H, W)
        1 at each row's leftmost and rightmost drivable pixel (one pixel when they
        coincide), 0 elsewhere; rows without drivable pixels stay 0. Where the drivable area
        runs off the side of the image the border column is the edge (as in the thesis).

    Examples
    --------
    >>> import numpy as np
    >>> m = np.zeros((2, 6)); m[0, 1:4] = 1
    >>> grid_edges(m)[0].tolist()
    [0.0, 1.0, 0.0, 1.0, 0.0, 0.0]
    """
    m = np.asarray(mask) > 0
    h, w = m.shape
    out = np.zeros((h, w), dtype=np.float32)
    rows = np.flatnonzero(m.any(axis=1))
    if rows.size == 0:
        return out
    first = m[rows].argmax(axis=1)
    last = w - 1 - m[rows, ::-1].argmax(axis=1)
    out[rows, first] = 1.0
    out[rows, last] = 1.0
    return out


def laplacian_edges(
    mask: NDArray[np.generic], sigma: float = 1.0, threshold: float = 0.15
) -> NDArray[np.float32]:
    """Blur, Laplacian, absolute value and threshold of a mask.

    Parameters
    ----------
    mask : ndarray, shape (H, W)
        Drivable area as 0/1 (or a probability in ``[0, 1]``).
    sigma : float, default 1.0
        Gaussian blur standard deviation (pixels); 0 disables the blur.
    threshold : float, default 0.15
        Edge where ``|Laplacian| > threshold`` (mask units per pixel²). For a blurred step
        with ``sigma = 1`` the peak is about 0.24, one pixel either side of the border, so
        the default marks about one pixel on each side (a 2 px wide edge).

    Returns
    -------
    ndarray of float32, shape (H, W)
        0/1 edge image. Image borders are extended by replication, so a drivable area that
        reaches the border gives no edge there.
    """
    if not (np.isfinite(sigma) and sigma >= 0):
        raise PerceptionConfigError(f"sigma must be >= 0 pixels, got {sigma!r}.")
    if not (np.isfinite(threshold) and threshold > 0):
        raise PerceptionConfigError(f"threshold must be > 0, got {threshold!r}.")
    img = np.asarray(mask, dtype=np.float32)
    if sigma > 0:
        img = ndimage.gaussian_filter(img, sigma=sigma, mode="nearest", truncate=2.0)
    lap = ndimage.convolve(img, _LAPLACE_4, mode="nearest")
    return (np.abs(lap) > threshold).astype(np.float32)


def extract_edges(
    mask: NDArray[np.generic],
    method: Literal["grid", "laplacian"] = "grid",
    *,
    sigma: float = 1.0,
    threshold: float = 0.15,
) -> NDArray[np.float32]:
    """Dispatch to :func:`grid_edges` or :func:`laplacian_edges` by name.

    Raises
    ------
    PerceptionConfigError
        For a method other than ``"grid"`` or ``"laplacian"``.
    """
    if method == "grid":
        return grid_edges(mask)
    if method == "laplacian":
        return laplacian_edges(mask, sigma=sigma, threshold=threshold)
    raise PerceptionConfigError(f"edge method must be one of {EDGE_METHODS}, got {method!r}.")


def pool_lower(
    edges: NDArray[np.generic], state_shape: tuple[int, int], fraction: float = 0.5
) -> NDArray[np.float32]:
    """Sum the lower (near) ``fraction`` of an edge image into the state grid.

    Parameters
    ----------
    edges : ndarray, shape (H, W)
        Edge image, rows far → near.
    state_shape : tuple of int
        ``(rows, cols)`` of the state, each side 4..8.
    fraction : float, default 0.5
        Share of the image rows, counted from the bottom (near the robot), that feed the
        state (thesis: the lower half, i.e. the first 2 m of the 4 m crop).

    Returns
    -------
    ndarray of float32, shape ``state_shape``
        Edge pixels per cell.
    """
    shape = validate_state_shape(state_shape)
    if not (0.0 < fraction <= 1.0):
        raise PerceptionConfigError(f"fraction must be in (0, 1], got {fraction!r}.")
    e = np.asarray(edges, dtype=np.float32)
    n = max(1, round(e.shape[0] * fraction))
    return pool_sum(e[-n:], shape)
