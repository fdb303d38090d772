"""Scan a scenario at one pose and draw the Fig. 3.9-style picture of every perception."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from robotics.perception.dataset import DEFAULT_MOUNTS, mask_for_pose
from robotics.perception.plots import plot_perception_figure
from robotics.perception.registry import make_perception

__all__ = ["figure_for_pose", "scan_pose"]


def scan_pose(
    scenario: str,
    *,
    s: float = 3.0,
    lateral: float = 0.0,
    heading_error_deg: float = 0.0,
    direction: int = 1,
    fov_deg: float = 15.0,
    curb_height: float = 0.06,
    seed: int = 0,
) -> dict[str, Any]:
    """Place the robot on a lane and scan the crop.

    Parameters
    ----------
    scenario : str
        Track name (``"scenario1"`` ... ``"right_lane"``).
    s : float
        Arc length along the lane from the start pose (m).
    lateral : float
        Offset from the lane centre, positive right (m).
    heading_error_deg : float
        Robot yaw minus lane heading (deg).
    direction : int
        Driving direction (+1 or -1 where allowed).
    fov_deg : float
        Vertical half field of view (deg), 15 or 30.
    curb_height : float
        Curb height (m).
    seed : int
        Seed of the (noise-free) scan; kept for a uniform interface.

    Returns
    -------
    dict
        ``points`` (sensor frame, m), ``truth`` (drivable mask, 80 × 40), ``mount_height``
        (m), ``pose`` (x, y, yaw) and the arguments.
    """
    from robotics.sensors.lidar import LidarConfig, PoseScanner
    from robotics.world.robot import MOUNTS
    from robotics.world.tracks import make_track

    track = make_track(scenario)
    path = track.path(direction)
    cx, cy, h = path.pose_at(s)
    x, y = cx + lateral * math.sin(h), cy - lateral * math.cos(h)
    yaw = h + math.radians(heading_error_deg)
    mount = MOUNTS[DEFAULT_MOUNTS.get(scenario, "top")]
    with PoseScanner(
        track, LidarConfig(vertical_fov=fov_deg), mount=mount, curb_height=curb_height
    ) as sc:
        pts = sc.crop_at(x, y, yaw, rng=np.random.default_rng(seed))
        origin, _ = sc.sensor_pose(x, y, yaw)
    truth = mask_for_pose(track, float(origin[0]), float(origin[1]), yaw, direction)
    return {
        "points": pts,
        "truth": truth,
        "mount_height": mount.z,
        "pose": (x, y, yaw),
        "scenario": scenario,
        "s": s,
        "lateral": lateral,
        "heading_error_deg": heading_error_deg,
        "fov_deg": fov_deg,
    }


def figure_for_pose(
    scenario: str = "scenario1",
    *,
    s: float = 3.0,
    lateral: float = 0.05,
    heading_error_deg: float = 5.0,
    direction: int = 1,
    fov_deg: float = 15.0,
    model_path: Path | str | None = None,
    path: Path | str | None = None,
) -> Any:
    """Scan one pose and draw point cloud, bird's-eye image, mask vs truth, edges and states.

    Parameters are those of :func:`scan_pose`, plus ``model_path`` (FCN model file, default
    the shipped one) and ``path`` (PNG to write).

    Returns
    -------
    matplotlib.figure.Figure
    """
    scan = scan_pose(
        scenario,
        s=s,
        lateral=lateral,
        heading_error_deg=heading_error_deg,
        direction=direction,
        fov_deg=fov_deg,
    )
    mh = float(scan["mount_height"])
    percs = {
        "height_band": make_perception("height_band", state_shape=(4, 4), mount_height=mh),
        "grid_gradient": make_perception("grid_gradient", state_shape=(4, 8), mount_height=mh),
        "fcn_grid": make_perception("fcn_grid", model_path=model_path, mount_height=mh),
        "fcn_laplacian": make_perception("fcn_laplacian", model_path=model_path, mount_height=mh),
    }
    title = (
        f"{scenario}, s = {s:.1f} m, d = {lateral:+.2f} m, heading error "
        f"{heading_error_deg:+.0f}°, ±{fov_deg:.0f}° FOV, mount {mh:.2f} m"
    )
    return plot_perception_figure(
        scan["points"], percs, truth_mask=scan["truth"], title=title, path=path
    )
