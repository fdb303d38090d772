"""VLP-16 model: sensor frame, fast path = crop of the full scan, chunks, noise, bad config."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robotics.sensors.lidar import (
    MAX_RAYS_PER_BATCH,
    Lidar,
    LidarConfig,
    PoseScanner,
    crop_points,
)
from robotics.world.robot import Mount

pytestmark = pytest.mark.robotics


@pytest.fixture(scope="module")
def scanner15():
    with PoseScanner("scenario1", LidarConfig(vertical_fov=15.0)) as sc:
        yield sc


def test_ray_table_vlp16() -> None:
    cfg = LidarConfig()
    assert cfg.elevations_deg == pytest.approx(np.arange(-15.0, 15.1, 2.0))
    assert cfg.n_rays == 16 * 1800
    assert LidarConfig(vertical_fov=30.0).elevations_deg[:2] == pytest.approx([-30.0, -26.0])
    lidar = Lidar(LidarConfig(horizontal_resolution=0.4))
    assert lidar.n_rays == 16 * 900
    assert np.linalg.norm(lidar.directions, axis=1) == pytest.approx(1.0)


def test_points_in_sensor_frame(scanner15: PoseScanner) -> None:
    # robot on the lane centre of straight A, looking along +x
    pts = scanner15.crop_at(3.0, 0.5, 0.0)
    assert len(pts) > 1000 and pts.dtype == np.float32
    ground = pts[np.abs(pts[:, 2] + 0.30) < 1e-4]
    assert len(ground) > 0.8 * len(pts)  # the rest hit the curbs' tops and sides
    assert pts[:, 2].min() > -0.30 - 1e-4 and pts[:, 2].max() < -0.24 + 1e-4
    # curb tops at 6 cm: z = -0.24, lateral about ±0.25 m (centre ±0.225..0.275)
    curb = pts[np.abs(pts[:, 2] + 0.24) < 1e-4]
    assert len(curb) > 20
    assert np.all((np.abs(curb[:, 1]) > 0.22) & (np.abs(curb[:, 1]) < 0.28))
    assert (curb[:, 1] > 0).any() and (curb[:, 1] < 0).any()
    # the ±15° blind band in front: nothing nearer than 0.30 / tan 15° on the ground
    assert np.hypot(ground[:, 0], ground[:, 1]).min() > 0.30 / math.tan(math.radians(15)) - 1e-3
    # turned left by 90°: the curbs run across the view
    turned = scanner15.crop_at(3.0, 0.5, math.pi / 2)
    assert not np.array_equal(turned, pts)


@pytest.mark.parametrize(
    ("scenario", "fov", "mount", "curb_height"),
    [
        ("scenario1", 15.0, "top", 0.06),
        ("scenario1", 30.0, "top", 0.06),
        ("scenario2", 15.0, "top", 0.10),
        ("right_lane", 30.0, "low", 0.06),
        ("scenario3", 15.0, Mount(0.0, 0.0, 0.05), 0.06),  # sensor below the curb tops
    ],
)
def test_fast_path_equals_crop_of_full_scan(scenario, fov, mount, curb_height) -> None:
    rng = np.random.default_rng(7)
    with PoseScanner(
        scenario, LidarConfig(vertical_fov=fov), mount=mount, curb_height=curb_height
    ) as sc:
        path = sc.track.path(1)
        n_fast = len(sc.lidar.fast_ray_indices(sc.mount.z, curb_height))
        assert n_fast < sc.lidar.n_rays
        for _ in range(6):
            s = rng.uniform(0.0, path.length)
            x, y, yaw = path.pose_at(s)
            off = rng.uniform(-0.4, 0.4)
            x, y = x + off * math.sin(yaw), y - off * math.cos(yaw)
            yaw += rng.uniform(-0.6, 0.6)
            origin, rot = sc.sensor_pose(x, y, yaw)
            w = sc.world
            full = crop_points(sc.lidar.scan(w, origin, rot))
            fast = sc.lidar.scan_crop(w, origin, rot, max_obstacle_height=curb_height, fast=True)
            assert len(full) > 100
            np.testing.assert_array_equal(fast, full)


def test_fast_path_ray_count_15deg() -> None:
    idx = Lidar().fast_ray_indices(0.30, 0.06)
    # downward channels only, forward half only
    lidar = Lidar()
    assert np.all(lidar.elevation[idx] < 0)
    assert np.all(np.abs(lidar.azimuth[idx]) <= math.pi / 2 + 1e-9)
    assert 2000 < len(idx) < 6000


def test_chunking_gives_same_points(scanner15: PoseScanner) -> None:
    origin, rot = scanner15.sensor_pose(3.0, 0.5, 0.1)
    w = scanner15.world
    big = Lidar(LidarConfig(backend="pybullet")).scan(w, origin, rot)
    small = Lidar(LidarConfig(backend="pybullet", chunk_size=1000)).scan(w, origin, rot)
    np.testing.assert_array_equal(big, small)
    assert Lidar().n_rays > MAX_RAYS_PER_BATCH  # the default scan needs two chunks


def test_noise_and_dropout_from_rng() -> None:
    cfg = LidarConfig(range_noise=0.01, dropout=0.2)
    with PoseScanner("scenario1", cfg) as sc:
        a = sc.crop_at(3.0, 0.5, 0.0, rng=np.random.default_rng(1))
        b = sc.crop_at(3.0, 0.5, 0.0, rng=np.random.default_rng(1))
        d = sc.crop_at(3.0, 0.5, 0.0, rng=np.random.default_rng(2))
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a, d)
        clean = PoseScanner("scenario1")
        try:
            ref = clean.crop_at(3.0, 0.5, 0.0)
        finally:
            clean.close()
        assert 0.7 * len(ref) < len(a) < 0.9 * len(ref)
        ground = a[(a[:, 2] < -0.28) & (np.abs(a[:, 1]) < 0.15)]
        # range noise of 1 cm along rays at -1..-15°: z spread of a few millimetres
        assert 0.0005 < np.std(ground[:, 2]) < 0.01
        with pytest.raises(ValueError, match=r"range_noise/dropout are enabled: pass rng="):
            sc.crop_at(3.0, 0.5, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"chunk_size": 20000},
            r"chunk_size 20000 exceeds pybullet's ray limit: rayTestBatch "
            r"returns at most 16383 results per call",
        ),
        (
            {"horizontal_resolution": 0.01, "channels": 32},
            r"LidarConfig gives 1152000 rays per scan .* over the limit of 500000",
        ),
        ({"vertical_fov": 95.0}, r"LidarConfig.vertical_fov must be in \[0.0, 89.0\], got 95.0"),
        ({"dropout": 1.0}, r"LidarConfig.dropout must be in \[0.0, 0.999\], got 1.0"),
        ({"range_noise": math.nan}, r"LidarConfig.range_noise must be in \[0.0, 0.5\], got nan"),
    ],
)
def test_bad_lidar_config(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LidarConfig(**kwargs)


def test_crop_points_bounds() -> None:
    pts = np.array(
        [[0.0, 1.0, 0], [4.0, -1.0, 0], [-0.01, 0, 0], [1, 1.01, 0], [4.01, 0, 0]], dtype=np.float32
    )
    assert len(crop_points(pts)) == 2
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\), got \(3,\)"):
        crop_points(np.zeros(3))


def test_fast_path_exact_on_tilting_dynamic_robot() -> None:
    from robotics.world.robot import DiffDriveRobot
    from robotics.world.scene import World
    from robotics.world.tracks import make_track

    track = make_track("scenario1")
    with World(track) as world:
        robot = DiffDriveRobot(world, mode="dynamic", pose=track.start_pose(1))
        lidar = Lidar()
        for k in range(30):
            robot.step(2.5, 1.0 if k < 10 else 3.0)  # hard accelerations rock the chassis
            if k % 10 == 9:
                origin, rot = robot.sensor_pose()
                full = crop_points(lidar.scan(world, origin, rot))
                fast = lidar.scan_crop(
                    world,
                    origin,
                    rot,
                    max_obstacle_height=0.06,
                    tilt_margin=math.radians(3.0),
                )
                np.testing.assert_array_equal(fast, full)


@pytest.mark.parametrize(
    ("scenario", "fov", "curb_height"),
    [("scenario1", 15.0, 0.06), ("scenario2", 30.0, 0.10), ("right_lane", 30.0, 0.06)],
)
def test_numba_backend_matches_pybullet(scenario, fov, curb_height) -> None:
    """Full 360° scans at random poses: the same rays hit, at the same range to rounding."""
    rng = np.random.default_rng(3)
    numba_lidar = Lidar(LidarConfig(vertical_fov=fov))
    bullet_lidar = Lidar(LidarConfig(vertical_fov=fov, backend="pybullet"))
    with PoseScanner(scenario, curb_height=curb_height) as sc:
        path = sc.track.path(1)
        for _ in range(4):
            x, y, yaw = path.pose_at(rng.uniform(0.0, path.length))
            off = rng.uniform(-0.4, 0.4)
            origin, rot = sc.sensor_pose(x + off * math.sin(yaw), y - off * math.cos(yaw), yaw)
            tilt = rng.uniform(-0.05, 0.05)  # a rocking chassis: roll about the x axis
            c, s = math.cos(tilt), math.sin(tilt)
            rot = rot @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
            fast = numba_lidar.scan(sc.world, origin, rot)
            ref = bullet_lidar.scan(sc.world, origin, rot)
            assert len(fast) == len(ref) > 10_000
            z_world = origin[2] + ref.astype(np.float64) @ rot[2]
            assert (z_world > 1e-3).sum() > 100  # the comparison covers curb hits too
            np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-6)


def test_world_ray_mesh_follows_the_curb_height() -> None:
    with PoseScanner("scenario1", LidarConfig(vertical_fov=15.0)) as sc:
        low = sc.crop_at(3.0, 0.5, 0.0)
        sc.set_curb_height(0.10)
        high = sc.crop_at(3.0, 0.5, 0.0)
    assert low[:, 2].max() == pytest.approx(-0.24, abs=1e-4)
    assert high[:, 2].max() == pytest.approx(-0.20, abs=1e-4)


def test_bad_backend() -> None:
    with pytest.raises(ValueError, match=r"LidarConfig.backend must be one of numba, pybullet"):
        LidarConfig(backend="embree")
