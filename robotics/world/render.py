"""Pictures of what the robot did: top-view plots (matplotlib) and bird's-eye renders.

* :func:`plot_top_view` draws a track (lane centre, lane edges) and a driven trajectory
  coloured by the distance error, from the track model alone.
* :func:`overhead_camera_image` renders the PyBullet world from above around the robot
  (TinyRenderer, works in DIRECT mode); :func:`save_gif` writes a list of frames to a GIF.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotics._extras import needs_extra
from robotics.world.tracks import Track

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from robotics.world.scene import World

__all__ = ["overhead_camera_image", "plot_top_view", "save_gif", "save_top_view"]


def plot_top_view(
    track: Track,
    xy: ArrayLike | None = None,
    errors: ArrayLike | None = None,
    *,
    direction: int = 1,
    ax: Axes | None = None,
    vmax: float | None = None,
    title: str | None = None,
) -> Axes:
    """Top view of a track with an optional trajectory coloured by ``|error|``.

    Parameters
    ----------
    track : Track
        Scenario geometry.
    xy : array_like, shape (T, 2), optional
        Driven positions (m).
    errors : array_like, shape (T,), optional
        Signed distance to the lane centre at each position (m); colours the trajectory by
        its absolute value.
    direction : int
        Which lane centre to draw (matters for ``"right_lane"``).
    ax : matplotlib Axes, optional
        Where to draw; a new figure when omitted.
    vmax : float, optional
        Upper end of the colour scale (m); default the largest ``|error|``.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    with needs_extra(__name__):
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    from robotics.world.scene import curb_centre_lines

    half = 0.5 * track.lane_width
    for pts, _, closed in curb_centre_lines(track):
        if closed:
            pts = np.concatenate([pts, pts[:1]])
        ax.plot(pts[:, 0], pts[:, 1], color="0.3", lw=1.5)
    centre, _ = track.path(direction).sample(0.05)
    ax.plot(centre[:, 0], centre[:, 1], color="0.6", lw=0.8, ls=":", label="lane centre")
    x0, y0, yaw0 = track.start_pose(direction)
    ax.annotate(
        "",
        xy=(x0 + 0.6 * math.cos(yaw0), y0 + 0.6 * math.sin(yaw0)),
        xytext=(x0, y0),
        arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 2},
    )
    if xy is not None:
        pts = np.asarray(xy, dtype=np.float64)
        if errors is None:
            ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=1.2, label="trajectory")
        else:
            err = np.abs(np.asarray(errors, dtype=np.float64))
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            top = float(vmax) if vmax is not None else max(float(err.max(initial=0.0)), 1e-3)
            lc = LineCollection(segs, cmap="viridis", norm=plt.Normalize(0.0, top), lw=2.0)
            lc.set_array(0.5 * (err[:-1] + err[1:]))
            ax.add_collection(lc)
            ax.figure.colorbar(lc, ax=ax, shrink=0.8, label="|distance to lane centre| (m)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{track.name} (lane {track.lane_width} m, ±{half} m)")
    ax.autoscale_view()
    return ax


def save_top_view(path: str, track: Track, xy: ArrayLike, errors: ArrayLike, **kwargs: Any) -> str:
    """Draw :func:`plot_top_view` into a new figure and save it (PNG, PDF, ...); return path."""
    with needs_extra(__name__):
        import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 6))
    plot_top_view(track, xy, errors, ax=ax, **kwargs)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def overhead_camera_image(
    world: World,
    pose: Sequence[float],
    *,
    size: int = 256,
    extent: float = 5.0,
) -> NDArray[np.uint8]:
    """Render the world from above, centred 1.5 m ahead of the robot.

    Parameters
    ----------
    world : World
        The PyBullet world.
    pose : sequence of float
        Robot ``(x, y, yaw)`` (m, m, rad); the image is rotated so the robot drives up.
    size : int
        Image side (pixels).
    extent : float
        Side of the square ground area shown (m).

    Returns
    -------
    ndarray of uint8, shape (size, size, 3)
    """
    with needs_extra(__name__):
        import pybullet as p

    x, y, yaw = (float(v) for v in pose)
    cx, cy = x + 1.5 * math.cos(yaw), y + 1.5 * math.sin(yaw)
    height = 10.0
    fov = math.degrees(2.0 * math.atan(0.5 * extent / height))
    view = p.computeViewMatrix(
        cameraEyePosition=[cx, cy, height],
        cameraTargetPosition=[cx, cy, 0.0],
        cameraUpVector=[math.cos(yaw), math.sin(yaw), 0.0],
        physicsClientId=world.client,
    )
    proj = p.computeProjectionMatrixFOV(fov, 1.0, 1.0, 20.0, physicsClientId=world.client)
    _, _, rgba, _, _ = p.getCameraImage(
        size, size, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=world.client
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3].copy()


def save_gif(frames: Sequence[NDArray[np.uint8]], path: str, fps: float = 10.0) -> str:
    """Write RGB frames (H, W, 3) uint8 to an animated GIF (pillow); return the path."""
    with needs_extra(__name__):
        from PIL import Image

    if not frames:
        raise ValueError("save_gif needs at least one frame")
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=max(1, round(1000.0 / fps)), loop=0
    )
    return path
