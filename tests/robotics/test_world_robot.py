"""World, curb mesh and robot: URDF dimensions, kinematics, dynamic mode, bad input."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest

from robotics.world.robot import (
    CHASSIS_SIZE,
    URDF_PATH,
    WHEEL_RADIUS,
    WHEEL_TRACK,
    DiffDriveRobot,
    Mount,
    unicycle_step,
)
from robotics.world.scene import World, curb_mesh
from robotics.world.tracks import make_track

pytestmark = pytest.mark.robotics


@pytest.fixture(scope="module")
def world():
    w = World(make_track("scenario1"))
    yield w
    w.close()


def test_urdf_matches_constants() -> None:
    root = ET.parse(URDF_PATH).getroot()
    wheels = [j for j in root.iter("joint") if j.get("name", "").endswith("wheel_joint")]
    ys = sorted(float(j.find("origin").get("xyz").split()[1]) for j in wheels)
    assert ys[1] - ys[0] == pytest.approx(WHEEL_TRACK)
    radii = {
        float(c.get("radius"))
        for link in root.iter("link")
        if link.get("name", "").endswith("wheel")
        for c in link.iter("cylinder")
    }
    assert radii == {WHEEL_RADIUS}
    box = next(link for link in root.iter("link") if link.get("name") == "chassis")
    size = tuple(float(v) for v in box.find("collision/geometry/box").get("size").split())
    assert size == pytest.approx(CHASSIS_SIZE)
    base = next(link for link in root.iter("link") if link.get("name") == "base_link")
    assert base.find("inertial/origin").get("xyz") == "0 0 0"


def test_curb_mesh_heights_and_crossing_cut() -> None:
    verts, idx = curb_mesh(make_track("scenario2"), height=0.07, width=0.05)
    assert set(np.round(verts[:, 2], 9)) == {0.0, 0.07}
    assert idx.max() < len(verts) and len(idx) % 3 == 0
    # no curb inside the crossing square of the figure eight
    inside = (np.abs(verts[:, 0] - 4.5) < 0.45) & (np.abs(verts[:, 1] - 4.5) < 0.45)
    assert not inside.any()
    # but curbs right next to it
    near = (np.abs(verts[:, 0] - 4.0) < 0.03) & (verts[:, 1] > 3.0) & (verts[:, 1] < 3.96)
    assert near.any()


def test_rays_hit_curbs_but_not_robot(world: World) -> None:
    c = world.client
    robot = DiffDriveRobot(world, mode="dynamic", pose=(5.0, 0.5, 0.0))
    try:
        down = p.rayTestBatch(
            [[5.0, 0.75, 1.0], [5.0, 0.5, 1.0]],
            [[5.0, 0.75, -1.0], [5.0, 0.5, -1.0]],
            collisionFilterMask=5,
            physicsClientId=c,
        )
        assert down[0][0] == world.curb_id
        assert down[0][3][2] == pytest.approx(world.curb_height)
        assert down[1][0] == world.ground_id  # through the robot's chassis onto the ground
    finally:
        p.removeBody(robot.body, physicsClientId=c)


def test_unicycle_step_exact() -> None:
    x, y, yaw = unicycle_step(0.0, 0.0, 0.0, 1.5, 1.5, 2.0)
    assert (x, y, yaw) == pytest.approx((1.5 * WHEEL_RADIUS * 2.0, 0.0, 0.0))
    # a circle of radius R: wheel speeds for R = 1 m, quarter turn
    r_turn = 1.0
    w = 0.2
    om_l = w * (r_turn - WHEEL_TRACK / 2) / WHEEL_RADIUS
    om_r = w * (r_turn + WHEEL_TRACK / 2) / WHEEL_RADIUS
    x, y, yaw = unicycle_step(0.0, 0.0, 0.0, om_l, om_r, math.pi / 2 / w)
    assert (x, y, yaw) == pytest.approx((1.0, 1.0, math.pi / 2), abs=1e-12)


def test_kinematic_steps_compose(world: World) -> None:
    robot = DiffDriveRobot(world, pose=(1.0, 2.0, 0.3))
    try:
        for _ in range(20):
            robot.step(1.2, 1.6)
        expected = (1.0, 2.0, 0.3)
        for _ in range(20):
            expected = unicycle_step(*expected, 1.2, 1.6, 0.05)
        assert robot.pose == pytest.approx(expected, abs=1e-12)
        pos, _ = p.getBasePositionAndOrientation(robot.body, physicsClientId=world.client)
        assert pos[:2] == pytest.approx(expected[:2], abs=1e-9)
        origin, rot = robot.sensor_pose()
        assert origin == pytest.approx([*expected[:2], 0.30])
        assert rot[:2, 0] == pytest.approx([math.cos(expected[2]), math.sin(expected[2])])
    finally:
        p.removeBody(robot.body, physicsClientId=world.client)


def test_dynamic_mode_tracks_kinematic(world: World) -> None:
    robot = DiffDriveRobot(world, mode="dynamic", pose=(1.0, 2.0, 0.0))
    try:
        for _ in range(40):  # 2 s of a gentle left curve
            robot.step(1.3, 1.7)
        kin = (1.0, 2.0, 0.0)
        for _ in range(40):
            kin = unicycle_step(*kin, 1.3, 1.7, 0.05)
        assert math.dist(robot.pose[:2], kin[:2]) < 0.02
        assert abs(math.remainder(robot.pose[2] - kin[2], 2 * math.pi)) < 0.03
        origin, _ = robot.sensor_pose()
        assert origin[2] == pytest.approx(0.30, abs=0.01)
    finally:
        p.removeBody(robot.body, physicsClientId=world.client)


@pytest.mark.parametrize("value", [math.nan, math.inf, 12.5, -100.0])
def test_bad_wheel_commands(world: World, value: float) -> None:
    robot = DiffDriveRobot(world)
    try:
        with pytest.raises(
            ValueError,
            match=r"left wheel command .* rad/s is not allowed; "
            r".*\|omega\| <= 12.0",
        ):
            robot.step(value, 1.0)
    finally:
        p.removeBody(robot.body, physicsClientId=world.client)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"z": -0.1}, r"impossible LiDAR mount: z = -0.1 m; allowed 0.02 <= z <= 2.0 m"),
        ({"z": math.nan}, r"impossible LiDAR mount: z = nan m"),
        ({"x": 3.0}, r"impossible LiDAR mount: x = 3.0 m; allowed -0.5 <= x <= 0.5 m"),
    ],
)
def test_impossible_mount(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Mount(**kwargs)


def test_bad_robot_arguments(world: World) -> None:
    with pytest.raises(
        ValueError,
        match=r"unknown robot mode 'fast'; allowed: kinematic, "
        r"dynamic",
    ):
        DiffDriveRobot(world, mode="fast")
    with pytest.raises(ValueError, match=r"unknown LiDAR mount 'roof'; allowed: top, low"):
        DiffDriveRobot(world, mount="roof")
    with pytest.raises(ValueError, match=r"curb_height must be in \(0, 0.5\] m, got -0.01"):
        World(make_track("scenario1"), curb_height=-0.01)


def test_set_curb_height(world: World) -> None:
    c = world.client
    try:
        world.set_curb_height(0.09)
        hit = p.rayTestBatch([[5.0, 0.75, 1.0]], [[5.0, 0.75, -1.0]], physicsClientId=c)[0]
        assert hit[3][2] == pytest.approx(0.09)
        assert world.max_obstacle_height == pytest.approx(0.09)
    finally:
        world.set_curb_height(0.06)
