"""PyBullet world of a scenario: a ground plane and one static curb triangle mesh.

Collision groups keep the robot off the curbs (a 0.38 m wide robot in a 0.5 m lane would hit
them after 6 cm; docs/study.md, "World") while LiDAR rays still hit them:

=========  =====  =====================  ====================
body       group  collides with          hit by LiDAR rays
=========  =====  =====================  ====================
ground     1      everything             yes
curbs      4      ground only (static)   yes
robot      2      ground only            no (rays ignore it)
=========  =====  =====================  ====================
"""

from __future__ import annotations

import contextlib
import math
import os

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import pybullet as p

from robotics.sensors.raycast import RayMesh
from robotics.world.tracks import Track, TrackPath

__all__ = [
    "GROUP_CURB",
    "GROUP_GROUND",
    "GROUP_ROBOT",
    "PHYSICS_DT",
    "RAY_MASK",
    "World",
    "curb_centre_lines",
    "curb_mesh",
]

GROUP_GROUND = 1
GROUP_ROBOT = 2
GROUP_CURB = 4
RAY_MASK = GROUP_GROUND | GROUP_CURB
PHYSICS_DT = 1.0 / 240.0  # s, PyBullet's default step; 12 substeps make one 50 ms control step

_MAX_CURB_HEIGHT = 0.5  # m
_ARC_STEP = math.radians(2.0)  # rad between curb samples on arcs (chord error 0.3 mm at 2 m)
_LINE_STEP = 0.25  # m between curb samples on straights
_GROUND_HALF_SIZE = 50.0  # m, half side of the visible ground (the collision plane is infinite)


def _clip_line(
    x0: float, y0: float, ux: float, uy: float, length: float, box: tuple[float, ...]
) -> tuple[float, float] | None:
    """Parameter interval (m) of the line ``p0 + t u, t in [0, length]`` inside ``box``."""
    t_lo, t_hi = 0.0, length
    for p0, u, lo, hi in ((x0, ux, box[0], box[1]), (y0, uy, box[2], box[3])):
        if abs(u) < 1e-12:
            if not lo <= p0 <= hi:
                return None
            continue
        a, b = (lo - p0) / u, (hi - p0) / u
        t_lo, t_hi = max(t_lo, min(a, b)), min(t_hi, max(a, b))
    return (t_lo, t_hi) if t_hi > t_lo else None


def _strip_samples(
    path: TrackPath, boxes: tuple[tuple[float, ...], ...]
) -> list[tuple[NDArray[np.float64], NDArray[np.float64], bool]]:
    """Sample a closed curb centre line; split it where it runs through ``boxes``.

    Returns a list of ``(xy (M, 2), heading (M,), closed)`` runs.
    """
    xs, ys, hs = [], [], []
    for seg in path.segments:
        if seg.is_line:
            ts = set(np.linspace(0.0, seg.length, max(2, math.ceil(seg.length / _LINE_STEP) + 1)))
            ux, uy = math.cos(seg.heading0), math.sin(seg.heading0)
            for box in boxes:
                span = _clip_line(seg.x0, seg.y0, ux, uy, seg.length, box)
                if span is not None:
                    ts.update(span)
            t = np.array(sorted(ts))[:-1]
        else:
            n = max(2, math.ceil(abs(seg.curvature) * seg.length / _ARC_STEP) + 1)
            t = np.linspace(0.0, seg.length, n)[:-1]
        x, y, h = seg.pose(t)
        xs.append(x)
        ys.append(y)
        hs.append(h)
    xy = np.stack([np.concatenate(xs), np.concatenate(ys)], axis=1)
    heading = np.concatenate(hs)
    if not boxes:
        return [(xy, heading, True)]
    inside = np.zeros(len(xy), dtype=bool)
    eps = 1e-9
    for box in boxes:
        inside |= (
            (xy[:, 0] > box[0] + eps)
            & (xy[:, 0] < box[1] - eps)
            & (xy[:, 1] > box[2] + eps)
            & (xy[:, 1] < box[3] - eps)
        )
    if not inside.any():
        return [(xy, heading, True)]
    # rotate so that the loop starts inside a box, then split into runs of kept samples
    first_in = int(np.argmax(inside))
    xy, heading, inside = (np.roll(a, -first_in, axis=0) for a in (xy, heading, inside))
    runs = []
    start = None
    for i, flag in enumerate([*inside.tolist(), True]):
        if not flag and start is None:
            start = i
        elif flag and start is not None:
            if i - start >= 2:
                runs.append((xy[start:i], heading[start:i], False))
            start = None
    return runs


def _dash_samples(
    path: TrackPath, dash: float, gap: float
) -> list[tuple[NDArray[np.float64], NDArray[np.float64], bool]]:
    """Sample the dashes of a dashed centre line (``dash`` m on, ``gap`` m off)."""
    period = dash + gap
    n_dash = int(path.length // period)
    runs = []
    for k in range(n_dash):
        s = np.linspace(k * period, k * period + dash, 4)
        poses = np.array([path.pose_at(float(si)) for si in s])
        runs.append((poses[:, :2], poses[:, 2], False))
    return runs


def _strip_mesh(
    xy: NDArray[np.float64],
    heading: NDArray[np.float64],
    closed: bool,
    width: float,
    height: float,
) -> tuple[NDArray[np.float64], list[int]]:
    """Vertices and triangle indices of a curb strip with a rectangular cross-section."""
    n = len(xy)
    nx, ny = -np.sin(heading), np.cos(heading)  # left normal
    half = 0.5 * width
    left = xy + half * np.stack([nx, ny], 1)
    right = xy - half * np.stack([nx, ny], 1)
    verts = np.zeros((n, 4, 3))
    verts[:, 0, :2] = left  # L0 (ground)
    verts[:, 1, :2] = left  # L1 (top)
    verts[:, 2, :2] = right  # R1 (top)
    verts[:, 3, :2] = right  # R0 (ground)
    verts[:, 1, 2] = height
    verts[:, 2, 2] = height
    idx: list[int] = []

    def quad(a: int, b: int, c: int, d: int) -> None:
        idx.extend((a, b, c, a, c, d))

    n_links = n if closed else n - 1
    for i in range(n_links):
        j = (i + 1) % n
        L0i, L1i, R1i, R0i = 4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3
        L0j, L1j, R1j, R0j = 4 * j, 4 * j + 1, 4 * j + 2, 4 * j + 3
        quad(R1i, R1j, L1j, L1i)  # top
        quad(L0i, L1i, L1j, L0j)  # left side
        quad(R0i, R0j, R1j, R1i)  # right side
    if not closed:
        quad(0, 3, 2, 1)  # start cap
        last = 4 * (n - 1)
        quad(last + 3, last, last + 1, last + 2)  # end cap
    return verts.reshape(-1, 3), idx


def curb_centre_lines(
    track: Track, width: float = 0.05
) -> list[tuple[NDArray[np.float64], NDArray[np.float64], bool]]:
    """Centre lines of all curbs and dashes, cut at the track's crossings.

    Parameters
    ----------
    track : Track
        Scenario geometry.
    width : float
        Curb width (m); the cut boxes grow by half of it.

    Returns
    -------
    list of (xy, heading, closed)
        Sampled runs: points (M, 2) (m), headings (M,) (rad), whether the run is a loop.
    """
    half_w = 0.5 * width
    boxes = tuple(
        (b[0] - half_w, b[1] + half_w, b[2] - half_w, b[3] + half_w) for b in track.cut_boxes
    )
    runs = []
    for curb in track.curbs:
        line = track.road.offset(curb.offset) if curb.offset else track.road
        if curb.dashed:
            runs.extend(_dash_samples(line, track.dash_length, track.dash_gap))
        else:
            runs.extend(_strip_samples(line, boxes))
    return runs


def curb_mesh(
    track: Track, height: float = 0.06, width: float = 0.05
) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """Triangle mesh of all curbs (and dashes) of a track.

    Parameters
    ----------
    track : Track
        Scenario geometry.
    height, width : float
        Curb cross-section (m).

    Returns
    -------
    vertices : ndarray, shape (V, 3)
        World coordinates (m).
    indices : ndarray of int32, shape (3T,)
        Triangle vertex indices.
    """
    all_v, all_i = [], []
    base = 0
    for xy, heading, closed in curb_centre_lines(track, width):
        v, i = _strip_mesh(xy, heading, closed, width, height)
        all_v.append(v)
        all_i.append(np.asarray(i, dtype=np.int32) + base)
        base += len(v)
    return np.concatenate(all_v), np.concatenate(all_i)


class World:
    """PyBullet world of one scenario: ground plane plus a static curb mesh.

    Parameters
    ----------
    track : Track
        Scenario geometry (see :func:`robotics.world.tracks.make_track`).
    curb_height : float
        Curb height (m), 0 < h <= 0.5; about 0.06 in the study.
    curb_width : float
        Curb width (m).
    gui : bool
        Open PyBullet's GUI instead of the default headless DIRECT mode.

    Attributes
    ----------
    client : int
        PyBullet physics client id; pass it as ``physicsClientId`` to PyBullet calls.
    ground_id, curb_id : int
        Body ids.
    ray_mesh : RayMesh
        The ground plane and the curb mesh for the LiDAR's Numba ray caster; rebuilt with the
        curbs.
    """

    def __init__(
        self,
        track: Track,
        *,
        curb_height: float = 0.06,
        curb_width: float = 0.05,
        gui: bool = False,
    ) -> None:
        self.track = track
        self.curb_width = float(curb_width)
        self._check_curb(curb_height, curb_width)
        if gui and not os.environ.get("DISPLAY"):
            raise RuntimeError(
                "gui=True (render_mode='human') needs a display, but DISPLAY is not set; "
                "use the default DIRECT mode or render_mode='rgb_array'"
            )
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to PyBullet (is another GUI window open?)")
        self.gui = gui
        c = self.client
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        p.setTimeStep(PHYSICS_DT, physicsClientId=c)
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
        # an analytic plane: rays against it are cheaper than against plane.urdf's box
        self.ground_id = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c),
            baseVisualShapeIndex=p.createVisualShape(
                p.GEOM_BOX,
                halfExtents=[_GROUND_HALF_SIZE, _GROUND_HALF_SIZE, 0.0005],
                visualFramePosition=[0.0, 0.0, -0.0005],
                rgbaColor=[0.35, 0.37, 0.4, 1.0],
                physicsClientId=c,
            ),
            physicsClientId=c,
        )
        p.setCollisionFilterGroupMask(self.ground_id, -1, GROUP_GROUND, 0xFFFF, physicsClientId=c)
        self.curb_id = -1
        self.curb_height = 0.0
        self.set_curb_height(curb_height)

    @staticmethod
    def _check_curb(height: float, width: float) -> None:
        if not (math.isfinite(height) and 0.0 < height <= _MAX_CURB_HEIGHT):
            raise ValueError(f"curb_height must be in (0, {_MAX_CURB_HEIGHT}] m, got {height!r}")
        if not (math.isfinite(width) and 0.0 < width <= 0.5):
            raise ValueError(f"curb_width must be in (0, 0.5] m, got {width!r}")

    @property
    def max_obstacle_height(self) -> float:
        """Height of the tallest object above the ground (m): rays above it hit nothing."""
        return self.curb_height

    def set_curb_height(self, height: float) -> None:
        """Rebuild the curb mesh with a new height (m), e.g. to randomise a data set."""
        self._check_curb(height, self.curb_width)
        c = self.client
        if self.curb_id >= 0:
            p.removeBody(self.curb_id, physicsClientId=c)
        verts, idx = curb_mesh(self.track, height, self.curb_width)
        vlist, ilist = verts.tolist(), idx.tolist()
        col = p.createCollisionShape(
            p.GEOM_MESH,
            vertices=vlist,
            indices=ilist,
            flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=c,
        )
        vis = p.createVisualShape(
            p.GEOM_MESH,
            vertices=vlist,
            indices=ilist,
            rgbaColor=[0.9, 0.9, 0.9, 1.0],
            physicsClientId=c,
        )
        if col < 0 or vis < 0:
            raise RuntimeError(f"PyBullet could not build the curb mesh ({len(verts)} vertices)")
        self.curb_id = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            physicsClientId=c,
        )
        p.setCollisionFilterGroupMask(self.curb_id, -1, GROUP_CURB, GROUP_GROUND, physicsClientId=c)
        self.ray_mesh = RayMesh(verts, idx)
        self.curb_height = float(height)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self.client >= 0:
            with contextlib.suppress(p.error):
                p.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> World:
        """Use as a context manager that closes the client."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the client."""
        self.close()
