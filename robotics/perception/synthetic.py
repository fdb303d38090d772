"""Analytic point clouds of a straight lane, for tests and quick examples (no simulator).

The lane runs along a line through ``(0, centre_y)`` in the sensor frame at angle ``heading``
to the sensor's forward axis; two curbs of ``curb_width`` × ``curb_height`` sit at
``± lane_width / 2`` from its centre line. Points lie on a regular grid (ground at
``-mount_height``, curb tops at ``-mount_height + curb_height``), optionally only beyond
``min_range`` (the blind band of the ±15° VLP-16 at 0.30 m is about 1.1 m).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from robotics.perception.base import CROP_X, CROP_Y

if TYPE_CHECKING:
    from robotics.perception.dataset import PerceptionDataset

__all__ = ["straight_lane_mask", "straight_lane_points", "synthetic_dataset"]


def _lateral(
    x: NDArray[np.float64], y: NDArray[np.float64], centre_y: float, heading: float
) -> NDArray[np.float64]:
    """Signed distance (m) of sensor-frame points from the lane centre line, positive left."""
    return -np.sin(heading) * x + np.cos(heading) * (y - centre_y)


def straight_lane_points(
    centre_y: float = 0.0,
    heading: float = 0.0,
    lane_width: float = 0.5,
    curb_width: float = 0.05,
    curb_height: float = 0.06,
    mount_height: float = 0.30,
    spacing: float = 0.015,
    min_range: float = 0.0,
) -> NDArray[np.float32]:
    """Grid-sampled points of the ground and the curb tops of a straight lane.

    Parameters
    ----------
    centre_y : float
        Lateral position of the lane centre at ``x = 0`` (m, positive left): a robot 0.1 m
        right of the centre sees ``centre_y = +0.1``.
    heading : float
        Angle of the lane direction to the sensor's x axis (rad, positive counter-clockwise).
    lane_width : float
        Distance between the curb centre lines (m).
    curb_width, curb_height : float
        Curb cross-section (m).
    mount_height : float
        Sensor height above the ground (m); the ground is at ``z = -mount_height``.
    spacing : float
        Grid spacing of the samples (m).
    min_range : float
        Drop points closer than this horizontal distance to the sensor (m).

    Returns
    -------
    ndarray of float32, shape (N, 3)
        Sensor-frame points inside the crop.
    """
    # sample in the lane frame (t along, u across), symmetric about the centre line, so a
    # shifted or rotated lane moves every sample rigidly; with the default 0.015 m spacing no
    # sample falls on a multiple of 0.01 m from the lane centre (no ties at pixel borders)
    reach = float(np.hypot(CROP_X[1] + abs(centre_y), CROP_Y[1]) + abs(centre_y) + spacing)
    half = np.arange(spacing / 2, reach, spacing)
    u_axis = np.concatenate([-half[::-1], half])
    t_axis = np.concatenate([-half[::-1], half])
    tt, uu = np.meshgrid(t_axis, u_axis, indexing="ij")
    tt, uu = tt.ravel(), uu.ravel()
    c, s = np.cos(heading), np.sin(heading)
    xx = tt * c - uu * s
    yy = centre_y + tt * s + uu * c
    on_curb = np.abs(np.abs(uu) - lane_width / 2) <= curb_width / 2
    zz = np.where(on_curb, -mount_height + curb_height, -mount_height)
    keep = (
        (np.hypot(xx, yy) >= min_range)
        & (xx >= CROP_X[0])
        & (xx < CROP_X[1])
        & (yy > CROP_Y[0])
        & (yy <= CROP_Y[1])
    )
    return np.stack([xx[keep], yy[keep], zz[keep]], axis=1).astype(np.float32)


def straight_lane_mask(
    centre_y: float = 0.0,
    heading: float = 0.0,
    lane_width: float = 0.5,
    pixel_size: float = 0.05,
) -> NDArray[np.float32]:
    """Ground-truth drivable mask of :func:`straight_lane_points` on the bird's-eye grid.

    A pixel is drivable when its centre lies within ``lane_width / 2`` of the centre line
    (the rule the data-set generator uses with the track model).

    Returns
    -------
    ndarray of float32, shape (H, W)
        1 = drivable; rows far → near, columns left → right.
    """
    from robotics.perception.birdseye import BirdsEyeConfig, pixel_centres

    c = pixel_centres(BirdsEyeConfig(pixel_size=pixel_size))
    lat = _lateral(c[..., 0], c[..., 1], centre_y, heading)
    return (np.abs(lat) <= lane_width / 2).astype(np.float32)


def synthetic_dataset(
    n: int,
    seed: int = 0,
    *,
    pixel_size: float = 0.05,
    scenario: str = "synthetic",
    min_range: float = 1.1,
    dropout: float = 0.5,
) -> PerceptionDataset:
    """A small data set of straight lanes (for tests and smoke runs, no simulator).

    Each sample has a random lateral offset (±0.2 m), heading (±25°), curb height
    (0.04–0.08 m) and lane width (0.5 or 1.0 m); points closer than ``min_range`` are removed
    (the blind band) and a random share ``dropout`` of the rest.

    Returns
    -------
    PerceptionDataset
        With ``meta["scenario"] == scenario`` for every sample.
    """
    from robotics.perception.birdseye import BirdsEyeConfig, birdseye_image, to_uint8
    from robotics.perception.dataset import DATASET_FORMAT, DATASET_VERSION, PerceptionDataset

    rng = np.random.default_rng(seed)
    cfg = BirdsEyeConfig(pixel_size=pixel_size)
    h, w = cfg.shape
    images = np.zeros((n, 2, h, w), dtype=np.uint8)
    masks = np.zeros((n, h, w), dtype=np.uint8)
    lateral = rng.uniform(-0.2, 0.2, n)
    heading = np.radians(rng.uniform(-25.0, 25.0, n))
    curb = rng.uniform(0.04, 0.08, n)
    width = rng.choice([0.5, 1.0], n)
    for i in range(n):
        pts = straight_lane_points(
            centre_y=lateral[i],
            heading=heading[i],
            lane_width=width[i],
            curb_height=curb[i],
            spacing=0.03,
            min_range=min_range,
        )
        pts = pts[rng.random(len(pts)) >= dropout]
        img = birdseye_image(pts, cfg)
        images[i, 0] = to_uint8(img[0])
        images[i, 1] = to_uint8(img[1])
        masks[i] = straight_lane_mask(lateral[i], heading[i], width[i], pixel_size).astype(np.uint8)
    meta = {
        "scenario": np.array([scenario] * n),
        "lateral": lateral,
        "heading_error": heading,
        "curb_height": curb,
        "fov_deg": np.full(n, 15.0),
    }
    manifest = {
        "format": DATASET_FORMAT,
        "version": DATASET_VERSION,
        "seed": seed,
        "birdseye": cfg.to_dict(),
        "generator": "synthetic straight lanes",
    }
    return PerceptionDataset(images, masks, meta, manifest, None)
