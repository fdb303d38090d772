"""Analytic lane tracks built from ordered line and arc segments.

The track model is the single source of geometry for the robotics study: the curb meshes of the
PyBullet world, the signed distance of the robot to the lane centre (the reward), the progress
along the lap, start poses, ground-truth drivable masks and plots are all computed from it.

Conventions
-----------
* World frame: x east, y north, z up, metres; headings in radians, counter-clockwise from +x.
* A :class:`TrackPath` is a closed centre curve traversed in one driving direction. Its signed
  lateral distance is **positive to the right** of the driving direction (the reward sign of the
  R-STDP controller).
* Curvature is positive for left (counter-clockwise) turns.

Scenarios
---------
(docs/study.md, "World")

``"scenario1"``
    Standard loop, one 0.5 m lane, lap 10 + 6.5π ≈ 30.42 m, both directions.
``"scenario2"``
    Figure eight with a crossing at (4.5, 4.5), one 1.0 m lane, lap 8 + 6π ≈ 26.85 m,
    one direction.
``"scenario3"``
    Square with rounded corners, one 0.5 m lane, lap 20 + 4π ≈ 32.57 m, both directions.
``"right_lane"``
    Scenario 1 as a road of two 0.5 m lanes with a dashed centre line; the lane centre is the
    middle of the right-hand lane of the driving direction; reset distance 0.15 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "SCENARIOS",
    "LaneState",
    "LaneTracker",
    "Segment",
    "Track",
    "TrackPath",
    "make_track",
    "wrap_angle",
]

TWO_PI = 2.0 * math.pi
_LAP_TOL = 1e-9  # m, rounding slack of the lap-completed test


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64] | float:
    """Wrap an angle (rad) to [-π, π).

    Parameters
    ----------
    angle : float or array_like
        Angle(s) in radians.

    Returns
    -------
    float or ndarray
        The wrapped angle(s), same shape as the input.
    """
    wrapped = (np.asarray(angle, dtype=np.float64) + math.pi) % TWO_PI - math.pi
    return float(wrapped) if wrapped.ndim == 0 else wrapped


@dataclass(frozen=True)
class Segment:
    """One piece of a centre curve: a straight line (``curvature == 0``) or a circular arc.

    Parameters
    ----------
    x0, y0 : float
        Start point (m).
    heading0 : float
        Driving direction at the start (rad).
    length : float
        Arc length (m), > 0.
    curvature : float
        Signed curvature (1/m): positive turns left, 0 is a straight line.
    s0 : float
        Arc length of the start point along the owning path (m).
    """

    x0: float
    y0: float
    heading0: float
    length: float
    curvature: float
    s0: float = 0.0

    @property
    def is_line(self) -> bool:
        """True for a straight line."""
        return self.curvature == 0.0

    @property
    def radius(self) -> float:
        """Radius of an arc (m); ``inf`` for a line."""
        return math.inf if self.is_line else 1.0 / abs(self.curvature)

    @property
    def centre(self) -> tuple[float, float]:
        """Centre of an arc (m); raises for a line."""
        if self.is_line:
            raise ValueError("a straight segment has no centre")
        r = 1.0 / self.curvature
        return (self.x0 - r * math.sin(self.heading0), self.y0 + r * math.cos(self.heading0))

    def pose(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray]:
        """Point and heading at local arc length ``s`` (m, 0..length).

        Returns
        -------
        x, y, heading : ndarray
            Coordinates (m) and driving direction (rad, unwrapped).
        """
        s = np.asarray(s, dtype=np.float64)
        heading = self.heading0 + self.curvature * s
        if self.is_line:
            x = self.x0 + s * math.cos(self.heading0)
            y = self.y0 + s * math.sin(self.heading0)
        else:
            r = 1.0 / self.curvature
            x = self.x0 + r * (np.sin(heading) - math.sin(self.heading0))
            y = self.y0 - r * (np.cos(heading) - math.cos(self.heading0))
        return x, y, heading

    @property
    def end(self) -> tuple[float, float, float]:
        """End pose ``(x, y, heading)`` (m, m, rad)."""
        x, y, h = self.pose(self.length)
        return float(x), float(y), float(h)

    def project(
        self, x: NDArray[np.float64], y: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Project points onto the segment.

        Parameters
        ----------
        x, y : ndarray
            Point coordinates (m), same shape.

        Returns
        -------
        t : ndarray
            Unclamped local arc length of the foot point (m); for an arc the points in the
            missing part of the circle are split between "before the start" and "after the end".
        lateral : ndarray
            Signed distance to the (extended) curve, positive to the right of the driving
            direction (m).
        dist : ndarray
            Euclidean distance to the segment itself, end points included (m).
        """
        if self.is_line:
            ux, uy = math.cos(self.heading0), math.sin(self.heading0)
            dx, dy = x - self.x0, y - self.y0
            t = dx * ux + dy * uy
            lateral = -(ux * dy - uy * dx)
            tc = np.clip(t, 0.0, self.length)
            dist = np.hypot(dx - tc * ux, dy - tc * uy)
            return t, lateral, dist
        cx, cy = self.centre
        k = self.curvature
        radius = 1.0 / abs(k)
        sign = 1.0 if k > 0 else -1.0
        rho = np.hypot(x - cx, y - cy)
        phi = np.arctan2(y - cy, x - cx)
        phi0 = math.atan2(self.y0 - cy, self.x0 - cx)
        sweep = abs(k) * self.length
        u = ((phi - phi0) * sign) % TWO_PI
        gap = TWO_PI - sweep
        u = np.where(u > sweep + 0.5 * gap, u - TWO_PI, u)
        t = u * radius
        lateral = sign * (rho - radius)
        inside = (u >= 0.0) & (u <= sweep)
        x1, y1, _ = self.end
        d_start = np.hypot(x - self.x0, y - self.y0)
        d_end = np.hypot(x - x1, y - y1)
        dist = np.where(inside, np.abs(rho - radius), np.minimum(d_start, d_end))
        return t, lateral, dist

    def reversed(self) -> Segment:
        """The same piece driven the other way (start at the old end, curvature negated)."""
        x1, y1, h1 = self.end
        return Segment(x1, y1, float(wrap_angle(h1 + math.pi)), self.length, -self.curvature)

    def offset(self, d: float) -> Segment:
        """The parallel piece ``d`` metres to the right of this one (``d < 0``: to the left)."""
        scale = 1.0 + self.curvature * d
        if scale <= 0.0:
            raise ValueError(
                f"offset {d} m is larger than the turn radius {self.radius} m of a segment"
            )
        x = self.x0 + d * math.sin(self.heading0)
        y = self.y0 - d * math.cos(self.heading0)
        return Segment(x, y, self.heading0, self.length * scale, self.curvature / scale)


def _chain(x: float, y: float, heading: float, pieces: list[tuple[float, float]]) -> list[Segment]:
    """Build tangent-continuous segments from ``(length, curvature)`` pieces (m, 1/m)."""
    segments = []
    s0 = 0.0
    for length, curvature in pieces:
        seg = Segment(x, y, heading, length, curvature, s0)
        segments.append(seg)
        x, y, heading = seg.end
        s0 += length
    return segments


@dataclass(frozen=True)
class TrackPath:
    """A closed centre curve traversed in one driving direction.

    Parameters
    ----------
    segments : tuple of Segment
        Tangent-continuous pieces in driving order; the path starts at the first one.
    """

    segments: tuple[Segment, ...]
    length: float = field(init=False)

    def __post_init__(self) -> None:
        """Renumber the segments' ``s0`` and check that the path is closed."""
        s0 = 0.0
        renum = []
        for seg in self.segments:
            renum.append(Segment(seg.x0, seg.y0, seg.heading0, seg.length, seg.curvature, s0))
            s0 += seg.length
        object.__setattr__(self, "segments", tuple(renum))
        object.__setattr__(self, "length", s0)
        x1, y1, h1 = renum[-1].end
        first = renum[0]
        gap = math.hypot(x1 - first.x0, y1 - first.y0)
        if gap > 1e-9 or abs(wrap_angle(h1 - first.heading0)) > 1e-9:
            raise ValueError(f"track path is not closed: end misses the start by {gap:.3g} m")

    @classmethod
    def from_pieces(
        cls, x: float, y: float, heading: float, pieces: list[tuple[float, float]]
    ) -> TrackPath:
        """Build a path from a start pose and ``(length m, curvature 1/m)`` pieces."""
        return cls(tuple(_chain(x, y, heading, pieces)))

    @property
    def start_pose(self) -> tuple[float, float, float]:
        """Start pose ``(x, y, yaw)`` (m, m, rad)."""
        seg = self.segments[0]
        return seg.x0, seg.y0, seg.heading0

    def reversed(self) -> TrackPath:
        """The path driven the other way, starting at the same point."""
        return TrackPath(tuple(seg.reversed() for seg in reversed(self.segments)))

    def rotated(self, index: int) -> TrackPath:
        """The same loop starting at segment ``index``."""
        n = len(self.segments)
        return TrackPath(tuple(self.segments[(index + i) % n] for i in range(n)))

    def offset(self, d: float) -> TrackPath:
        """The parallel path ``d`` metres to the right (``d < 0``: left)."""
        return TrackPath(tuple(seg.offset(d) for seg in self.segments))

    def segment_at(self, s: float) -> int:
        """Index of the segment containing arc length ``s`` (m, wrapped to the lap)."""
        s = s % self.length
        for i, seg in enumerate(self.segments):
            if s < seg.s0 + seg.length:
                return i
        return len(self.segments) - 1

    def pose_at(self, s: float) -> tuple[float, float, float]:
        """Pose ``(x, y, heading)`` on the centre curve at arc length ``s`` (m)."""
        s = s % self.length
        seg = self.segments[self.segment_at(s)]
        x, y, h = seg.pose(s - seg.s0)
        return float(x), float(y), float(wrap_angle(h))

    def curvature_at(self, s: float) -> float:
        """Signed curvature (1/m) at arc length ``s`` (m)."""
        return self.segments[self.segment_at(s)].curvature

    def sample(self, ds: float = 0.05) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Points along the curve every ``ds`` metres or less, segment ends included.

        Returns
        -------
        xy : ndarray, shape (M, 2)
            Points (m); the last one equals the first (closed loop).
        s : ndarray, shape (M,)
            Their arc length (m).
        """
        xs, ys, ss = [], [], []
        for seg in self.segments:
            n = max(2, math.ceil(seg.length / ds) + 1)
            t = np.linspace(0.0, seg.length, n)[:-1]
            x, y, _ = seg.pose(t)
            xs.append(x)
            ys.append(y)
            ss.append(seg.s0 + t)
        x0, y0, _ = self.start_pose
        xy = np.concatenate([np.stack([np.concatenate(xs), np.concatenate(ys)], 1), [[x0, y0]]])
        return xy, np.concatenate([*ss, [self.length]])

    def project(self, xy: ArrayLike) -> dict[str, NDArray]:
        """Nearest-segment projection of many points (no latching; see :class:`LaneTracker`).

        Parameters
        ----------
        xy : array_like, shape (..., 2)
            World points (m).

        Returns
        -------
        dict
            ``"segment"`` (int index), ``"s"`` (arc length of the foot point, m),
            ``"lateral"`` (signed distance, positive right, m) and ``"dist"`` (unsigned
            distance to the curve, m), each of shape ``xy.shape[:-1]``.
        """
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape[-1] != 2:
            raise ValueError(f"points must have shape (..., 2), got {xy.shape}")
        x, y = xy[..., 0], xy[..., 1]
        best = np.full(x.shape, np.inf)
        seg_idx = np.zeros(x.shape, dtype=np.int64)
        s = np.zeros(x.shape)
        lateral = np.zeros(x.shape)
        for i, seg in enumerate(self.segments):
            t, lat, dist = seg.project(x, y)
            better = dist < best
            best = np.where(better, dist, best)
            seg_idx = np.where(better, i, seg_idx)
            s = np.where(better, seg.s0 + np.clip(t, 0.0, seg.length), s)
            lateral = np.where(better, lat, lateral)
        return {"segment": seg_idx, "s": s, "lateral": lateral, "dist": best}

    def distance(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Unsigned distance (m) of world points (..., 2) to the centre curve."""
        return self.project(xy)["dist"]


@dataclass(frozen=True)
class LaneState:
    """Where the robot is relative to its lane.

    Attributes
    ----------
    lateral : float
        Signed distance to the lane centre, positive right of the driving direction (m).
    heading_error : float
        Robot yaw minus lane heading, wrapped to [-π, π) (rad; positive: turned left).
    s : float
        Arc length of the foot point along the lap (m, 0..lap length).
    progress : float
        Distance driven along the lane since the tracker was reset (m; negative if backwards).
    lap_completed : bool
        ``progress >= lap length`` (within 1 nm of rounding).
    segment : int
        Index of the latched segment.
    curvature : float
        Curvature of the lane at the foot point (1/m, positive left).
    """

    lateral: float
    heading_error: float
    s: float
    progress: float
    lap_completed: bool
    segment: int
    curvature: float


class LaneTracker:
    """Latched lane-relative state of one robot along a :class:`TrackPath`.

    The tracker only considers the current segment and its two neighbours, so at the
    figure-eight crossing the distance keeps referring to the branch being driven.

    Parameters
    ----------
    path : TrackPath
        Lane centre in the driving direction.
    x, y : float
        Initial position (m); the nearest segment is latched (the first one on ties).
    """

    def __init__(self, path: TrackPath, x: float, y: float) -> None:
        self.path = path
        proj = path.project(np.array([x, y]))
        self._segment = int(proj["segment"])
        self._s = float(proj["s"])
        self._progress = 0.0

    def update(self, x: float, y: float, yaw: float) -> LaneState:
        """Advance the latch to the new pose and return the lane-relative state.

        Parameters
        ----------
        x, y : float
            Robot position (m).
        yaw : float
            Robot heading (rad).
        """
        segs = self.path.segments
        n = len(segs)
        px, py = np.array([x]), np.array([y])
        best = None
        for offset in (0, 1, -1):
            i = (self._segment + offset) % n
            seg = segs[i]
            t, lat, dist = seg.project(px, py)
            cand = (float(dist[0]), i, float(np.clip(t[0], 0.0, seg.length)), float(lat[0]))
            if best is None or cand[0] < best[0] - 1e-12:
                best = cand
        assert best is not None
        _, i, t, lateral = best
        seg = segs[i]
        s = seg.s0 + t
        length = self.path.length
        delta = (s - self._s + 0.5 * length) % length - 0.5 * length
        self._progress += delta
        self._s = s
        self._segment = i
        _, _, lane_heading = seg.pose(t)
        return LaneState(
            lateral=lateral,
            heading_error=float(wrap_angle(yaw - float(lane_heading))),
            s=s,
            progress=self._progress,
            lap_completed=self._progress >= length - _LAP_TOL,
            segment=i,
            curvature=seg.curvature,
        )


@dataclass(frozen=True)
class _CurbSpec:
    """One raised line of the world, as an offset of the road centre (m, positive right)."""

    offset: float
    dashed: bool = False


@dataclass(frozen=True)
class Track:
    """A scenario: road geometry, lanes for each driving direction, curbs and defaults.

    Use :func:`make_track` to build one.

    Attributes
    ----------
    name : str
        Scenario name.
    road : TrackPath
        Road centre curve in the forward (+1) direction.
    lane_width : float
        Width of the driven lane (m); the drivable area is within half of it of the lane
        centre.
    lane_offset : float
        Lane centre offset from the road centre to the right of the driving direction (m);
        0.25 for the right-hand lane of the two-way road, else 0.
    directions : tuple of int
        Allowed driving directions: +1 forward (counter-clockwise in scenarios 1 and 3),
        -1 backward.
    reverse_start_segment : int
        Index (in the reversed road) of the segment the backward lap starts on.
    curbs : tuple
        Raised lines (curb centre offsets from the road centre, m) and whether dashed.
    cut_boxes : tuple
        Axis-aligned boxes ``(xmin, xmax, ymin, ymax)`` (m) where curbs are removed (the
        figure-eight crossing).
    reset_distance : float
        Default ``|lateral|`` at which an episode ends (m).
    episode_steps : int
        Default step cap of a 50 ms-step episode.
    """

    name: str
    road: TrackPath
    lane_width: float
    lane_offset: float = 0.0
    directions: tuple[int, ...] = (1, -1)
    reverse_start_segment: int = 0
    curbs: tuple[_CurbSpec, ...] = ()
    cut_boxes: tuple[tuple[float, float, float, float], ...] = ()
    reset_distance: float = 0.25
    episode_steps: int = 10_000
    dash_length: float = 0.25
    dash_gap: float = 0.25

    def _check_direction(self, direction: int) -> None:
        if direction not in self.directions:
            raise ValueError(
                f"{self.name}: driving direction {direction!r} is not allowed; "
                f"allowed: {self.directions}"
            )

    def path(self, direction: int = 1) -> TrackPath:
        """Lane centre in driving order for ``direction`` (+1 or -1), starting at the start pose.

        Raises
        ------
        ValueError
            If the scenario cannot be driven in that direction.
        """
        self._check_direction(direction)
        return _lane_path(self, direction)

    def start_pose(self, direction: int = 1) -> tuple[float, float, float]:
        """Start pose ``(x, y, yaw)`` (m, m, rad) on the lane centre for ``direction``."""
        return self.path(direction).start_pose

    def lap_length(self, direction: int = 1) -> float:
        """Length of one lap of the lane centre (m)."""
        return self.path(direction).length

    def signed_distance(self, xy: ArrayLike, direction: int = 1) -> NDArray[np.float64]:
        """Signed distance of world points to the nearest lane centre, positive right (m).

        Stateless: at the figure-eight crossing this picks the nearer branch; use
        :meth:`tracker` to follow one branch.
        """
        return self.path(direction).project(xy)["lateral"]

    def heading_error(self, x: float, y: float, yaw: float, direction: int = 1) -> float:
        """Robot yaw minus the heading of the nearest lane point, in [-π, π) (rad)."""
        path = self.path(direction)
        s = float(path.project(np.array([x, y]))["s"])
        return float(wrap_angle(yaw - path.pose_at(s)[2]))

    def progress(self, xy: ArrayLike, direction: int = 1) -> NDArray[np.float64]:
        """Arc length of the nearest lane point from the start pose (m, 0..lap length)."""
        return self.path(direction).project(xy)["s"]

    def in_drivable_area(self, xy: ArrayLike, direction: int = 1) -> NDArray[np.bool_]:
        """Whether world points lie within half a lane width of the lane centre.

        Parameters
        ----------
        xy : array_like, shape (..., 2)
            World points (m).
        direction : int
            Driving direction; only matters for ``"right_lane"``, whose drivable area is
            the right-hand lane of that direction.

        Returns
        -------
        ndarray of bool, shape ``xy.shape[:-1]``
        """
        return self.path(direction).distance(xy) <= 0.5 * self.lane_width

    def tracker(self, direction: int = 1, xy: tuple[float, float] | None = None) -> LaneTracker:
        """A latched :class:`LaneTracker`, at the start pose unless ``xy`` (m) is given."""
        path = self.path(direction)
        x, y = path.start_pose[:2] if xy is None else xy
        return LaneTracker(path, x, y)


def _lane_path(track: Track, direction: int) -> TrackPath:
    road = (
        track.road if direction == 1 else track.road.reversed().rotated(track.reverse_start_segment)
    )
    return road.offset(track.lane_offset) if track.lane_offset else road


def _scenario1_road() -> TrackPath:
    # straight A, left B (90°), straight C, left D (180°), right E (90°, r 3 m), left F (180°).
    return TrackPath.from_pieces(
        2.5,
        0.5,
        0.0,
        [
            (5.0, 0.0),
            (0.5 * math.pi * 2.0, 0.5),
            (5.0, 0.0),
            (math.pi * 2.0, 0.5),
            (0.5 * math.pi * 3.0, -1.0 / 3.0),
            (math.pi * 2.0, 0.5),
        ],
    )


def _scenario1() -> Track:
    return Track(
        name="scenario1",
        road=_scenario1_road(),
        lane_width=0.5,
        reverse_start_segment=3,
        curbs=(_CurbSpec(-0.25), _CurbSpec(0.25)),
    )


def _scenario2() -> Track:
    road = TrackPath.from_pieces(
        4.5,
        2.5,
        0.5 * math.pi,
        [(4.0, 0.0), (1.5 * math.pi * 2.0, -0.5), (4.0, 0.0), (1.5 * math.pi * 2.0, 0.5)],
    )
    return Track(
        name="scenario2",
        road=road,
        lane_width=1.0,
        directions=(1,),
        curbs=(_CurbSpec(-0.5), _CurbSpec(0.5)),
        cut_boxes=((4.0, 5.0, 4.0, 5.0),),
        episode_steps=2_000,
    )


def _scenario3() -> Track:
    quarter = (0.5 * math.pi * 2.0, 0.5)
    road = TrackPath.from_pieces(
        2.5,
        0.5,
        0.0,
        [(5.0, 0.0), quarter, (5.0, 0.0), quarter, (5.0, 0.0), quarter, (5.0, 0.0), quarter],
    )
    return Track(
        name="scenario3",
        road=road,
        lane_width=0.5,
        reverse_start_segment=5,
        curbs=(_CurbSpec(-0.25), _CurbSpec(0.25)),
    )


def _right_lane() -> Track:
    return Track(
        name="right_lane",
        road=_scenario1_road(),
        lane_width=0.5,
        lane_offset=0.25,
        reverse_start_segment=3,
        curbs=(_CurbSpec(-0.5), _CurbSpec(0.5), _CurbSpec(0.0, dashed=True)),
        reset_distance=0.15,
        episode_steps=2_000,
    )


SCENARIOS = {
    "scenario1": _scenario1,
    "scenario2": _scenario2,
    "scenario3": _scenario3,
    "right_lane": _right_lane,
}


def make_track(name: str) -> Track:
    """Build a scenario's track by name.

    Parameters
    ----------
    name : str
        One of ``"scenario1"``, ``"scenario2"``, ``"scenario3"``, ``"right_lane"``.

    Returns
    -------
    Track

    Raises
    ------
    ValueError
        If the name is unknown (the message lists the allowed names).

    Examples
    --------
    >>> track = make_track("scenario1")
    >>> round(track.lap_length(), 2)
    30.42
    """
    try:
        factory = SCENARIOS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown scenario {name!r}; allowed: {', '.join(sorted(SCENARIOS))}"
        ) from None
    return factory()
