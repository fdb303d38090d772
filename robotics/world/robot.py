"""A Pioneer P3-DX-sized differential-drive robot in a :class:`~robotics.world.scene.World`.

Wheel commands are wheel **angular velocities in rad/s** (as in the original code; see
docs/study.md, "World"):
1.5 rad/s on both wheels drives at 0.146 m/s. One :meth:`DiffDriveRobot.step` is one 50 ms
control step, in one of two modes:

``"kinematic"`` (training default)
    Exact integration of the unicycle model for the step, then the body is placed with
    ``resetBasePositionAndOrientation``: deterministic, about 0.01 ms.
``"dynamic"``
    PyBullet velocity motors on the wheel joints, 12 physics substeps of 1/240 s, a
    frictionless rear caster: for validation.

The LiDAR mount is given in the base frame: origin at the wheel-axle midpoint, x forward,
y left, z up; the mount height is measured from the ground.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import tempfile
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import pybullet as p

from robotics.world.scene import GROUP_GROUND, GROUP_ROBOT, PHYSICS_DT, World

__all__ = [
    "CONTROL_DT",
    "MAX_WHEEL_SPEED",
    "MOUNTS",
    "SUBSTEPS",
    "URDF_PATH",
    "WHEEL_RADIUS",
    "WHEEL_TRACK",
    "DiffDriveRobot",
    "Mount",
    "unicycle_step",
]

WHEEL_RADIUS = 0.0975  # m
WHEEL_TRACK = 0.331  # m, distance between the wheel contact points
CHASSIS_SIZE = (0.455, 0.26, 0.18)  # m, box between the wheels (0.38 m wide with wheels)
CONTROL_DT = 0.05  # s
SUBSTEPS = round(CONTROL_DT / PHYSICS_DT)  # 12 physics steps of 1/240 s
MAX_WHEEL_SPEED = 12.0  # rad/s (1.17 m/s, about the P3-DX's top speed)
MOTOR_FORCE = 20.0  # N m, wheel motor torque limit in dynamic mode
URDF_PATH = os.path.join(os.path.dirname(__file__), "assets", "p3dx.urdf")
_AXLE_HEIGHT = WHEEL_RADIUS  # m, base link origin above the ground
MODES = ("kinematic", "dynamic")


@lru_cache(maxsize=1)
def _visual_only_urdf() -> str:
    """Path of a copy of the robot URDF without collision shapes (for kinematic mode)."""
    with open(URDF_PATH, encoding="utf-8") as fh:
        text = re.sub(r"<collision>.*?</collision>", "", fh.read(), flags=re.S)
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    path = os.path.join(tempfile.gettempdir(), f"spikesim_p3dx_visual_{digest}.urdf")
    if not os.path.exists(path):
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    return path


@dataclass(frozen=True)
class Mount:
    """LiDAR mount position in the base frame.

    Parameters
    ----------
    x : float
        Forward offset from the wheel axle (m), ``|x|`` <= 0.5.
    y : float
        Left offset (m), ``|y|`` <= 0.5.
    z : float
        Height of the sensor origin above the ground (m), 0.02 <= z <= 2.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.30

    def __post_init__(self) -> None:
        """Reject impossible mount poses."""
        for name, value, lo, hi in (
            ("x", self.x, -0.5, 0.5),
            ("y", self.y, -0.5, 0.5),
            ("z", self.z, 0.02, 2.0),
        ):
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(
                    f"impossible LiDAR mount: {name} = {value!r} m; allowed {lo} <= {name} <= "
                    f"{hi} m ({name} = forward/left offset from the axle, z = height above "
                    "the ground)"
                )


MOUNTS = {
    "top": Mount(0.0, 0.0, 0.30),  # on top of the chassis (thesis default)
    "low": Mount(0.20, 0.0, 0.12),  # at the front bumper, under the chassis top (right lane)
}


def unicycle_step(
    x: float, y: float, yaw: float, omega_left: float, omega_right: float, dt: float
) -> tuple[float, float, float]:
    """Exact pose after ``dt`` seconds of constant wheel speeds (rad/s).

    Returns
    -------
    x, y, yaw : float
        New pose (m, m, rad; yaw wrapped to [-π, π)).
    """
    v = 0.5 * WHEEL_RADIUS * (omega_left + omega_right)
    w = WHEEL_RADIUS * (omega_right - omega_left) / WHEEL_TRACK
    dyaw = w * dt
    if abs(dyaw) < 1e-9:
        x += v * dt * math.cos(yaw + 0.5 * dyaw)
        y += v * dt * math.sin(yaw + 0.5 * dyaw)
    else:
        x += v / w * (math.sin(yaw + dyaw) - math.sin(yaw))
        y -= v / w * (math.cos(yaw + dyaw) - math.cos(yaw))
    yaw = (yaw + dyaw + math.pi) % (2.0 * math.pi) - math.pi
    return x, y, yaw


class DiffDriveRobot:
    """Differential-drive robot with a LiDAR mount.

    Parameters
    ----------
    world : World
        The world to live in.
    mode : {"kinematic", "dynamic"}
        How :meth:`step` moves the robot (see module docstring).
    mount : str or Mount
        ``"top"`` (0.30 m), ``"low"`` (0.12 m, front) or a :class:`Mount`.
    pose : tuple of float
        Initial ``(x, y, yaw)`` (m, m, rad).
    """

    def __init__(
        self,
        world: World,
        *,
        mode: str = "kinematic",
        mount: str | Mount = "top",
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"unknown robot mode {mode!r}; allowed: {', '.join(MODES)}")
        if isinstance(mount, str):
            if mount not in MOUNTS:
                raise ValueError(
                    f"unknown LiDAR mount {mount!r}; allowed: {', '.join(MOUNTS)} or a Mount"
                )
            mount = MOUNTS[mount]
        self.world = world
        self.mode = mode
        self.mount = mount
        c = world.client
        # Kinematic mode needs no collision shapes; without them the LiDAR rays, which start
        # inside the robot's bounding box, cost a third (the ray mask alone does not help).
        urdf = URDF_PATH if mode == "dynamic" else _visual_only_urdf()
        self.body = p.loadURDF(urdf, basePosition=[0, 0, _AXLE_HEIGHT], physicsClientId=c)
        self.wheel_joints: tuple[int, int] = (-1, -1)
        joints = {}
        links = {}
        for j in range(p.getNumJoints(self.body, physicsClientId=c)):
            info = p.getJointInfo(self.body, j, physicsClientId=c)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
        self.wheel_joints = (joints["left_wheel_joint"], joints["right_wheel_joint"])
        for link in [-1, *links.values()]:
            p.setCollisionFilterGroupMask(
                self.body, link, GROUP_ROBOT, GROUP_GROUND, physicsClientId=c
            )
        for j in self.wheel_joints:
            p.changeDynamics(self.body, j, lateralFriction=1.0, physicsClientId=c)
        p.changeDynamics(
            self.body,
            links["caster"],
            lateralFriction=0.0,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=c,
        )
        self._pose = (0.0, 0.0, 0.0)
        self.reset(*pose)

    @property
    def pose(self) -> tuple[float, float, float]:
        """Current ``(x, y, yaw)`` (m, m, rad) of the axle midpoint."""
        return self._pose

    def reset(self, x: float, y: float, yaw: float) -> None:
        """Place the robot at rest at a pose (m, m, rad)."""
        for name, value in (("x", x), ("y", y), ("yaw", yaw)):
            if not math.isfinite(value):
                raise ValueError(f"robot pose {name} must be finite, got {value!r}")
        c = self.world.client
        self._place(x, y, yaw)
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        for j in self.wheel_joints:
            p.resetJointState(self.body, j, 0.0, 0.0, physicsClientId=c)
            p.setJointMotorControl2(
                self.body,
                j,
                p.VELOCITY_CONTROL,
                targetVelocity=0.0,
                force=MOTOR_FORCE,
                physicsClientId=c,
            )

    def _place(self, x: float, y: float, yaw: float) -> None:
        quat = (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))
        p.resetBasePositionAndOrientation(
            self.body, [x, y, _AXLE_HEIGHT], quat, physicsClientId=self.world.client
        )
        self._pose = (float(x), float(y), float((yaw + math.pi) % (2 * math.pi) - math.pi))

    @staticmethod
    def check_command(omega_left: float, omega_right: float) -> None:
        """Raise ``ValueError`` unless both wheel commands are finite and within the limit."""
        for side, value in (("left", omega_left), ("right", omega_right)):
            if not math.isfinite(value) or abs(value) > MAX_WHEEL_SPEED:
                raise ValueError(
                    f"{side} wheel command {value!r} rad/s is not allowed; wheel commands are "
                    f"angular velocities in rad/s with |omega| <= {MAX_WHEEL_SPEED} "
                    "(1.5 rad/s is about 0.15 m/s)"
                )

    def step(self, omega_left: float, omega_right: float) -> tuple[float, float, float]:
        """Drive one 50 ms control step with wheel angular velocities (rad/s).

        Returns
        -------
        x, y, yaw : float
            The new pose (m, m, rad).

        Raises
        ------
        ValueError
            If a command is NaN, infinite or above ``MAX_WHEEL_SPEED``.
        """
        omega_left, omega_right = float(omega_left), float(omega_right)
        self.check_command(omega_left, omega_right)
        if self.mode == "kinematic":
            self._place(*unicycle_step(*self._pose, omega_left, omega_right, CONTROL_DT))
            return self._pose
        c = self.world.client
        p.setJointMotorControlArray(
            self.body,
            list(self.wheel_joints),
            p.VELOCITY_CONTROL,
            targetVelocities=[omega_left, omega_right],
            forces=[MOTOR_FORCE, MOTOR_FORCE],
            physicsClientId=c,
        )
        for _ in range(SUBSTEPS):
            p.stepSimulation(physicsClientId=c)
        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
        yaw = p.getEulerFromQuaternion(quat)[2]
        self._pose = (float(pos[0]), float(pos[1]), float(yaw))
        return self._pose

    def sensor_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World origin (3,) (m) and rotation (3, 3) of the LiDAR frame (x fwd, y left, z up)."""
        m = self.mount
        if self.mode == "kinematic":
            x, y, yaw = self._pose
            cy, sy = math.cos(yaw), math.sin(yaw)
            rot = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
            origin = np.array([x + cy * m.x - sy * m.y, y + sy * m.x + cy * m.y, m.z])
            return origin, rot
        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)
        rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        origin = np.asarray(pos) + rot @ np.array([m.x, m.y, m.z - _AXLE_HEIGHT])
        return origin, rot
