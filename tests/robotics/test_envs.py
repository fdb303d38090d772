"""Gymnasium envs: check_env, determinism, episodes, perceptions, bad input."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import robotics
from robotics.control.scripted import GeometricController
from robotics.envs import ENV_IDS
from robotics.perception import (
    PerceptionContext,
    make_perception,
    perception_names,
    register_perception,
)

pytestmark = pytest.mark.robotics

FAST = {"horizontal_resolution": 2.0}  # 10× fewer rays for tests that drive long


def make(env_id: str, **kwargs):
    return gym.make(env_id, **kwargs).unwrapped


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_check_env_gymnasium_and_sb3(env_id: str) -> None:
    assert env_id in gym.registry
    env = make(env_id, range_noise=0.005, dropout=0.05)
    try:
        with warnings.catch_warnings():
            # the SB3 checker recommends [-1, 1] action boxes; ours are wheel speeds in rad/s
            warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
            warnings.filterwarnings("ignore", message=".*unconventional shape.*")
            check_env(env, skip_render_check=True)
            sb3_check_env(env, warn=True)
    finally:
        env.close()


def test_registered_on_import_robotics() -> None:
    assert robotics.envs.ENV_IDS is ENV_IDS
    env = gym.make("spikesim/LaneKeepingSNN-v0", scenario="scenario3", **FAST)
    try:
        obs, _info = env.reset(seed=0)
        assert obs.shape == (4, 4) and obs.dtype == np.float32
        assert env.observation_space.contains(obs)
    finally:
        env.close()


def _rollout(env_id: str, seed: int, n: int, **kwargs):
    env = make(env_id, range_noise=0.01, dropout=0.1, start_noise=(0.05, 0.1), **kwargs)
    rng = np.random.default_rng(123)
    out = []
    try:
        obs, info = env.reset(seed=seed)
        out.append((obs, info["distance"]))
        for _ in range(n):
            if env_id.endswith("DQN-v0"):
                action = int(rng.integers(3))
            else:
                action = rng.uniform(1.0, 2.0, size=2).astype(np.float32)
            obs, r, term, trunc, info = env.step(action)
            out.append((obs, r, info["distance"], info["points"].copy()))
            if term or trunc:
                obs, info = env.reset()
                out.append((obs, info["distance"]))
    finally:
        env.close()
    return out


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_seeded_rollouts_are_deterministic(env_id: str) -> None:
    a = _rollout(env_id, 5, 25)
    b = _rollout(env_id, 5, 25)
    c = _rollout(env_id, 6, 25)
    for ra, rb in zip(a, b, strict=True):
        for xa, xb in zip(ra, rb, strict=True):
            np.testing.assert_array_equal(xa, xb)
    assert any(not np.array_equal(ra[0], rc[0]) for ra, rc in zip(a, c, strict=False))


def test_directions_alternate_and_seed_restarts() -> None:
    env = make("spikesim/LaneKeepingSNN-v0", **FAST)
    try:
        dirs = [env.reset(seed=1 if i == 0 else None)[1]["direction"] for i in range(4)]
        assert dirs == [1, -1, 1, -1]
        assert env.reset(seed=2)[1]["direction"] == 1
        _, info = env.reset(options={"direction": -1})
        assert info["direction"] == -1
        assert info["pose"] == pytest.approx((9.5, 7.5, -math.pi / 2))
    finally:
        env.close()
    one_way = make("spikesim/LaneKeepingSNN-v0", scenario="scenario2", **FAST)
    try:
        assert [one_way.reset()[1]["direction"] for _ in range(3)] == [1, 1, 1]
    finally:
        one_way.close()


def test_reward_is_signed_distance_and_reset_distance_terminates() -> None:
    env = make("spikesim/LaneKeepingSNN-v0", **FAST)
    try:
        env.reset(seed=0, options={"pose": (3.0, 0.4, 0.0)})  # 0.1 m right of centre
        _, reward, term, trunc, info = env.step(np.array([1.5, 1.5], np.float32))
        assert reward == pytest.approx(0.1) and info["distance"] == reward
        assert not term and not trunc
        # steer right until the robot passes 0.25 m right of the centre
        for _ in range(400):
            _obs, reward, term, trunc, info = env.step(np.array([2.0, 1.0], np.float32))
            if term:
                break
        assert term and info["off_track"] and not info["lap_completed"]
        assert reward > 0.25
    finally:
        env.close()


def test_lap_completion_terminates_snn_env() -> None:
    env = make(
        "spikesim/LaneKeepingSNN-v0",
        scenario="scenario2",
        info_points=False,
        episode_steps=5000,
        **FAST,
    )
    ctl = GeometricController()
    try:
        env.reset(seed=0)
        steps = 0
        while True:
            _obs, _reward, term, trunc, info = env.step(np.float32(ctl(env.lane_state)))
            steps += 1
            if term or trunc:
                break
        assert term and not trunc and info["lap_completed"] and not info["off_track"]
        assert info["progress"] == pytest.approx(env.track.lap_length(), abs=0.01)
        assert steps == info["step"]
    finally:
        env.close()


def test_truncation_by_step_cap() -> None:
    env = make("spikesim/LaneKeepingDQN-v0", episode_steps=3, **FAST)
    try:
        env.reset(seed=0)
        results = [env.step(1) for _ in range(3)]
        assert [r[3] for r in results] == [False, False, True]
        assert not any(r[2] for r in results)
    finally:
        env.close()


def test_dqn_actions_and_reward() -> None:
    env = make("spikesim/LaneKeepingDQN-v0", **FAST)
    try:
        obs, info = env.reset(seed=0)
        assert obs.shape == (512,) and set(np.unique(obs)) <= {0.0, 1.0}
        x0, _y0, _ = info["pose"]
        obs, reward, *_, info = env.step(1)  # straight: 1.0 rad/s for 0.5 s
        assert info["pose"][0] - x0 == pytest.approx(1.0 * 0.0975 * 0.5)
        assert reward == pytest.approx(math.exp(-0.5 * (info["distance"] / 0.15) ** 2))
        _, _, *_, info_left = env.step(0)
        assert info_left["pose"][2] > 0  # left turns counter-clockwise
        with pytest.raises(
            ValueError,
            match=r"action 3 is not allowed; use 0 \(left\), "
            r"1 \(straight\) or 2 \(right\)",
        ):
            env.step(3)
    finally:
        env.close()


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (
            [math.nan, 1.0],
            r"wheel commands \[nan, 1.0\] rad/s are not allowed; each must be "
            r"finite and within \[-4.0, 4.0\] rad/s",
        ),
        ([1.0, 50.0], r"wheel commands \[1.0, 50.0\] rad/s are not allowed"),
        ([1.0], r"action must be 2 wheel speeds \(left, right\) in rad/s, got shape \(1,\)"),
    ],
)
def test_bad_wheel_commands_in_env(action, message) -> None:
    env = make("spikesim/LaneKeepingSNN-v0", **FAST)
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match=message):
            env.step(np.array(action, dtype=np.float32))
    finally:
        env.close()


def test_bad_env_arguments() -> None:
    with pytest.raises(ValueError, match=r"unknown scenario 'oval'; allowed: right_lane, "):
        gym.make("spikesim/LaneKeepingSNN-v0", scenario="oval")
    with pytest.raises(
        ValueError,
        match=r"'height_bnd' is not a known perception. Did you mean "
        r"'height_band'\?",
    ):
        gym.make("spikesim/LaneKeepingSNN-v0", perception="height_bnd")
    with pytest.raises(
        ValueError,
        match=r"render_mode 'movie' is not supported; allowed: None, "
        r"human, rgb_array",
    ):
        gym.make("spikesim/LaneKeepingDQN-v0", render_mode="movie")
    with pytest.raises(ValueError, match=r"unknown LiDAR mount 'roof'"):
        gym.make("spikesim/LaneKeepingDQN-v0", mount="roof")
    with pytest.raises(ValueError, match=r"LidarConfig.vertical_fov must be in"):
        gym.make("spikesim/LaneKeepingSNN-v0", vertical_fov=120.0)
    with pytest.raises(TypeError, match=r"a perception needs a 'state_shape' attribute"):
        gym.make("spikesim/LaneKeepingSNN-v0", perception=lambda pts: pts)


class _CountAll:
    """A user perception: total point count in 1×1."""

    state_shape = (1, 1)
    state_high = 1e6

    def __call__(self, points: np.ndarray) -> np.ndarray:
        return np.array([[len(points)]], dtype=np.float32)


def test_pluggable_perception_object_and_registry() -> None:
    env = make("spikesim/LaneKeepingSNN-v0", perception=_CountAll(), **FAST)
    try:
        obs, info = env.reset(seed=0)
        assert obs.shape == (1, 1) and obs[0, 0] == len(info["points"]) == len(env.crop_points())
    finally:
        env.close()

    name = "test_count_all"
    if name not in perception_names():
        register_perception(name, lambda ctx, **kw: _CountAll())
    with pytest.raises(ValueError, match=r"perception 'test_count_all' is already registered"):
        register_perception(name, lambda ctx, **kw: _CountAll())
    assert name in perception_names()
    env = make("spikesim/LaneKeepingSNN-v0", perception=name, **FAST)
    try:
        assert env.observation_space.shape == (1, 1)
    finally:
        env.close()


def test_height_band_counts_curb_hits() -> None:
    ctx = PerceptionContext(sensor_height=0.30)
    hb = make_perception("height_band", ctx)
    pts = np.array(
        [
            [3.9, 0.9, -0.24],  # far left, curb height -> row 0, col 0
            [0.1, -0.9, -0.24],  # near right -> row 3, col 3
            [0.1, -0.9, -0.30],  # ground: not counted
            [0.1, -0.9, -0.10],  # above the band: not counted
        ],
        dtype=np.float32,
    )
    state = hb(pts)
    expected = np.zeros((4, 4), np.float32)
    expected[0, 0] = expected[3, 3] = 1
    np.testing.assert_array_equal(state, expected)
    low = make_perception("height_band", PerceptionContext(sensor_height=0.12))
    assert low(np.array([[1.0, 0.0, -0.06]], np.float32)).sum() == 1  # 6 cm above the ground
    occ = make_perception("occupancy", ctx)
    assert occ(pts).shape == (32, 16) and occ(pts).sum() == 2


def test_env_height_band_is_the_perception_package_one() -> None:
    from robotics.perception import HeightBandPerception, count_grid, occupancy
    from robotics.perception import height_band as pkg_hb

    assert occupancy.count_grid is count_grid and pkg_hb.count_grid is count_grid
    hb = make_perception("height_band", PerceptionContext(sensor_height=0.12, max_points=900))
    assert type(hb) is HeightBandPerception
    assert hb.state_shape == (4, 4) and hb.z_band == (-0.26, -0.22)
    assert hb.mount_height == 0.12 and hb.state_high == 900.0
    # the crop bounds are inclusive, as in robotics.sensors.lidar.crop_points
    edges = np.array([[4.0, 0.0, -0.24], [0.0, -1.0, -0.24]], np.float32)
    expected = np.zeros((4, 4), np.float32)
    expected[0, 2] = expected[3, 3] = 1
    np.testing.assert_array_equal(make_perception("height_band")(edges), expected)
    np.testing.assert_array_equal(HeightBandPerception()(edges), expected)


def test_render_rgb_array() -> None:
    env = make("spikesim/LaneKeepingSNN-v0", render_mode="rgb_array", **FAST)
    try:
        env.reset(seed=0)
        img = env.render()
        assert img.shape == (256, 256, 3) and img.dtype == np.uint8
        assert img.std() > 1.0  # not a blank image
    finally:
        env.close()


def test_get_state_set_state_continues_exactly() -> None:
    """A second env set to the first one's state (noise and dropout on) steps identically."""
    kwargs = {"range_noise": 0.005, "dropout": 0.05, **FAST}
    a = make("spikesim/LaneKeepingSNN-v0", **kwargs)
    b = make("spikesim/LaneKeepingSNN-v0", **kwargs)
    try:
        a.reset(seed=3)
        for _ in range(30):
            a.step(np.float32([1.6, 1.4]))
        state = a.get_state()
        b.set_state(state)
        assert b.get_state() == state
        for _ in range(30):
            obs_a, r_a, *_ = a.step(np.float32([1.3, 1.7]))
            obs_b, r_b, *_ = b.step(np.float32([1.3, 1.7]))
            np.testing.assert_array_equal(obs_a, obs_b)
            assert r_a == r_b
    finally:
        a.close()
        b.close()
    dyn = make("spikesim/LaneKeepingSNN-v0", mode="dynamic", **FAST)
    try:
        dyn.reset(seed=0)
        with pytest.raises(ValueError, match="get_state needs mode='kinematic'"):
            dyn.get_state()
    finally:
        dyn.close()


def test_dqn_occupancy_counts_lane_points_by_default() -> None:
    """The DQN's grid marks curb (height band) cells only; ``z_band=None`` marks every crop
    point, ground included, as the raw grid did."""
    env = make("spikesim/LaneKeepingDQN-v0")
    raw = make("spikesim/LaneKeepingDQN-v0", perception_kwargs={"z_band": None})
    try:
        lane, _ = env.reset(seed=0)
        every, _ = raw.reset(seed=0)
        assert 10 < lane.sum() < 60 < 120 < every.sum()
        assert np.all(every >= lane)  # a lane cell is also a crop-point cell
    finally:
        env.close()
        raw.close()
    with pytest.raises(ValueError, match="z_band"):
        make_perception("occupancy", z_band=(0.1, -0.1))
