"""A scripted geometric lane follower (it knows the track) and a lap driver.

The controller is a reference for the world, not a learner: it reads the lane-relative state
from the track model (signed distance d, heading error e, curvature κ) and commands

    ω = v κ + k_d v d − k_e e

(a linear path follower with curvature feed-forward; d > 0 is right of the lane centre, e > 0
is turned left), converted to wheel angular velocities in rad/s. With the default gains the
error dynamics ``d'' + k_e d' + k_d v² d = 0`` are critically damped at 1 rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import pybullet as p

from robotics.world.robot import WHEEL_RADIUS, WHEEL_TRACK, DiffDriveRobot
from robotics.world.scene import World
from robotics.world.tracks import LaneState, Track, make_track

__all__ = ["GeometricController", "LapResult", "drive_lap"]


@dataclass(frozen=True)
class GeometricController:
    """Path follower with curvature feed-forward.

    Parameters
    ----------
    speed : float
        Forward speed (m/s); 0.146 m/s is 1.5 rad/s on both wheels.
    k_distance : float, optional
        Gain on the distance (1/m²·m/s → rad/s per m per m/s); default ``1 / speed``.
    k_heading : float
        Gain on the heading error (1/s).
    max_wheel_speed : float
        Wheel commands are clipped to ±this (rad/s); 4 is the SNN env's action bound.
    """

    speed: float = 1.5 * WHEEL_RADIUS
    k_distance: float | None = None
    k_heading: float = 2.0
    max_wheel_speed: float = 4.0

    def __call__(self, lane: LaneState) -> tuple[float, float]:
        """Wheel angular velocities ``(left, right)`` (rad/s) for a lane state."""
        v = self.speed
        k_d = self.k_distance if self.k_distance is not None else 1.0 / v
        omega = v * lane.curvature + k_d * v * lane.lateral - self.k_heading * lane.heading_error
        half = 0.5 * WHEEL_TRACK
        lim = self.max_wheel_speed
        left = min(max((v - omega * half) / WHEEL_RADIUS, -lim), lim)
        right = min(max((v + omega * half) / WHEEL_RADIUS, -lim), lim)
        return left, right


@dataclass
class LapResult:
    """Trajectory of one driven lap.

    Attributes
    ----------
    xy : ndarray, shape (T, 2)
        Positions (m), one per 50 ms step, start included.
    distance : ndarray, shape (T,)
        Signed distance to the lane centre (m, positive right).
    lap_completed : bool
        Whether the lap finished within the step cap.
    steps : int
        Control steps driven.
    off_track : bool
        Whether the drive stopped because ``|distance|`` exceeded ``stop_distance``.
    """

    xy: NDArray[np.float64]
    distance: NDArray[np.float64]
    lap_completed: bool
    steps: int
    off_track: bool = False

    @property
    def max_abs_error(self) -> float:
        """Largest ``|distance|`` (m)."""
        return float(np.max(np.abs(self.distance)))

    @property
    def mean_abs_error(self) -> float:
        """Mean ``|distance|`` (m), the thesis's "e"."""
        return float(np.mean(np.abs(self.distance)))

    @property
    def rms_error(self) -> float:
        """RMS of the distance (m), the thesis's "MSE" column."""
        return float(np.sqrt(np.mean(self.distance**2)))


def drive_lap(
    scenario: str | Track,
    direction: int = 1,
    *,
    mode: str = "kinematic",
    controller: GeometricController | None = None,
    max_steps: int | None = None,
    world: World | None = None,
    stop_distance: float = 1.0,
) -> LapResult:
    """Drive one lap of a scenario with the geometric controller (no LiDAR).

    Parameters
    ----------
    scenario : str or Track
        Scenario name or track.
    direction : int
        +1 or -1 (if the scenario allows it).
    mode : {"kinematic", "dynamic"}
        Robot integration.
    controller : GeometricController, optional
        Default gains and 0.146 m/s.
    max_steps : int, optional
        Step cap; default 1.5 × the lap time at the controller's speed.
    world : World, optional
        Reuse a world (its track must be ``scenario``); a private one is made and closed
        otherwise.
    stop_distance : float
        Stop early when ``|distance|`` exceeds this (m).
    """
    track = scenario if isinstance(scenario, Track) else make_track(scenario)
    controller = controller or GeometricController()
    path = track.path(direction)
    if max_steps is None:
        max_steps = math.ceil(1.5 * path.length / controller.speed / 0.05)
    own = world is None
    w = world if world is not None else World(track)
    try:
        robot = DiffDriveRobot(w, mode=mode, pose=path.start_pose)
        tracker = track.tracker(direction)
        lane = tracker.update(*robot.pose)
        xy = [robot.pose[:2]]
        dist = [lane.lateral]
        steps = 0
        off = False
        while not lane.lap_completed and steps < max_steps and not off:
            x, y, yaw = robot.step(*controller(lane))
            lane = tracker.update(x, y, yaw)
            xy.append((x, y))
            dist.append(lane.lateral)
            steps += 1
            off = abs(lane.lateral) > stop_distance
        p.removeBody(robot.body, physicsClientId=w.client)
    finally:
        if own:
            w.close()
    return LapResult(np.asarray(xy), np.asarray(dist), lane.lap_completed, steps, off)
