"""Gymnasium lane-keeping environments: a P3-DX-sized robot with a VLP-16 in a lane world.

Two environments share one implementation (:class:`LaneKeepingBase`):

``spikesim/LaneKeepingSNN-v0`` → :class:`LaneKeepingSNNEnv`
    50 ms steps, continuous wheel commands, observation from a pluggable perception,
    reward = signed distance to the lane centre (for the R-STDP controller; docs/study.md,
    "The R-STDP controller").
``spikesim/LaneKeepingDQN-v0`` → :class:`LaneKeepingDQNEnv`
    0.5 s steps, ``Discrete(3)`` left/straight/right, Gaussian reward of the distance,
    binarised 32×16 count grid of the crop's lane points (the DQN baseline; docs/study.md,
    "The DQN baseline").
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import gymnasium as gym
    from gymnasium import spaces

from robotics.perception.registry import PerceptionContext, PerceptionLike, make_perception
from robotics.sensors.lidar import Lidar, LidarConfig
from robotics.world.robot import CONTROL_DT, MAX_WHEEL_SPEED, MOUNTS, DiffDriveRobot, Mount
from robotics.world.scene import World
from robotics.world.tracks import LaneState, LaneTracker, Track, make_track

__all__ = ["LaneKeepingBase", "LaneKeepingDQNEnv", "LaneKeepingSNNEnv"]

_TIMING_KEYS = ("physics", "lidar", "perception", "track")


class LaneKeepingBase(gym.Env):
    """Shared world, robot, LiDAR, lane tracking, episodes and rendering.

    Parameters
    ----------
    scenario : str or Track
        ``"scenario1"``, ``"scenario2"``, ``"scenario3"``, ``"right_lane"`` or a track.
    mode : {"kinematic", "dynamic"}
        Robot integration (see :mod:`robotics.world.robot`); kinematic is the training default.
    mount : str or Mount, optional
        LiDAR mount; default ``"low"`` for ``"right_lane"`` and ``"top"`` otherwise.
    vertical_fov : float
        Half vertical field of view (deg), 15 (default) or 30.
    horizontal_resolution : float
        Azimuth step (deg), 0.2 (default) or 0.4.
    range_noise : float
        Gaussian range noise (m), drawn from ``self.np_random``.
    dropout : float
        Probability of losing a return, drawn from ``self.np_random``.
    lidar_backend : {"numba", "pybullet"}
        Ray caster of the LiDAR (see :mod:`robotics.sensors.lidar`): the Numba kernel, or
        PyBullet's ``rayTestBatch`` where bodies are added to the world.
    fast_path : bool
        Cast only the rays that can land in the crop (same observation, ~5× faster).
    curb_height : float
        Curb height (m).
    reset_distance : float, optional
        ``|distance|`` to the lane centre that ends an episode (m); default from the scenario
        (0.25, right lane 0.15).
    episode_steps : int, optional
        Step cap (truncation); default per env and scenario.
    start_noise : tuple of float
        Half-widths of uniform random start offsets: lateral (m) and heading (rad);
        default no randomisation.
    info_points : bool
        Put the raw crop points into ``info["points"]`` every step.
    render_mode : {None, "human", "rgb_array"}
        ``"human"`` opens PyBullet's GUI; ``"rgb_array"`` renders a bird's-eye image.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 20}
    control_steps_per_action = 1
    default_episode_steps: int | None = None

    def __init__(
        self,
        scenario: str | Track = "scenario1",
        *,
        mode: str = "kinematic",
        mount: str | Mount | None = None,
        vertical_fov: float = 15.0,
        horizontal_resolution: float = 0.2,
        range_noise: float = 0.0,
        dropout: float = 0.0,
        lidar_backend: str = "numba",
        fast_path: bool = True,
        curb_height: float = 0.06,
        reset_distance: float | None = None,
        episode_steps: int | None = None,
        start_noise: tuple[float, float] = (0.0, 0.0),
        info_points: bool = True,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; allowed: None, "
                f"{', '.join(self.metadata['render_modes'])}"
            )
        self.track = scenario if isinstance(scenario, Track) else make_track(scenario)
        if mount is None:
            mount = "low" if self.track.name == "right_lane" else "top"
        if isinstance(mount, str) and mount not in MOUNTS:
            raise ValueError(
                f"unknown LiDAR mount {mount!r}; allowed: {', '.join(MOUNTS)} or a Mount"
            )
        self.reset_distance = float(
            self.track.reset_distance if reset_distance is None else reset_distance
        )
        if not (math.isfinite(self.reset_distance) and 0 < self.reset_distance <= 2.0):
            raise ValueError(f"reset_distance must be in (0, 2] m, got {reset_distance!r}")
        cap = episode_steps
        if cap is None:
            cap = self.default_episode_steps or self.track.episode_steps
        if int(cap) != cap or cap < 1:
            raise ValueError(f"episode_steps must be a positive integer, got {cap!r}")
        self.episode_steps = int(cap)
        self.start_noise = (float(start_noise[0]), float(start_noise[1]))
        if not all(math.isfinite(v) and v >= 0 for v in self.start_noise):
            raise ValueError(f"start_noise must be two finite values >= 0, got {start_noise!r}")
        self.render_mode = render_mode
        self.info_points = info_points
        self.fast_path = fast_path
        self.world = World(self.track, curb_height=curb_height, gui=render_mode == "human")
        try:
            self.robot = DiffDriveRobot(
                self.world,
                mode=mode,
                mount=mount,
                pose=self.track.start_pose(self.track.directions[0]),
            )
            self.lidar = Lidar(
                LidarConfig(
                    vertical_fov=vertical_fov,
                    horizontal_resolution=horizontal_resolution,
                    range_noise=range_noise,
                    dropout=dropout,
                    backend=lidar_backend,
                )
            )
        except Exception:
            self.world.close()
            raise
        self.perception_context = PerceptionContext(
            sensor_height=self.robot.mount.z,
            crop=self.lidar.crop,
            max_points=self.lidar.n_rays,
            curb_height=curb_height,
            scenario=self.track.name,
            vertical_fov=vertical_fov,
        )
        self.timings = dict.fromkeys(_TIMING_KEYS, 0.0)
        self._episode = 0
        self._steps = 0
        self.direction = self.track.directions[0]
        self._tracker: LaneTracker | None = None
        self._lane: LaneState | None = None
        self.last_points = np.zeros((0, 3), dtype=np.float32)

    # -- perception hooks ---------------------------------------------------------------
    def _set_perception(self, perception: PerceptionLike) -> None:
        self.perception = perception
        low = getattr(perception, "state_low", 0.0)
        high = getattr(perception, "state_high", np.inf)
        self._state_low = np.broadcast_to(np.asarray(low, np.float32), perception.state_shape)
        self._state_high = np.broadcast_to(np.asarray(high, np.float32), perception.state_shape)
        self.observation_space = spaces.Box(
            low=self._state_low.copy(), high=self._state_high.copy(), dtype=np.float32
        )

    def _observe(self) -> NDArray[np.float32]:
        t0 = time.perf_counter()
        origin, rot = self.robot.sensor_pose()
        tilt = 0.0 if self.robot.mode == "kinematic" else math.radians(3.0)
        self.last_points = self.lidar.scan_crop(
            self.world,
            origin,
            rot,
            max_obstacle_height=self.world.max_obstacle_height,
            rng=self.np_random,
            fast=self.fast_path,
            sensor_height=self.robot.mount.z if self.robot.mode == "kinematic" else None,
            tilt_margin=tilt,
        )
        t1 = time.perf_counter()
        obs = np.asarray(self.perception(self.last_points), dtype=np.float32)
        obs = np.clip(obs, self._state_low, self._state_high)
        self.timings["lidar"] += t1 - t0
        self.timings["perception"] += time.perf_counter() - t1
        return obs

    def crop_points(self) -> NDArray[np.float32]:
        """Sensor-frame crop points (M, 3) float32 (m) of the latest observation."""
        return self.last_points

    # -- episodes -------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode; the driving direction alternates between resets.

        Parameters
        ----------
        seed : int, optional
            Seeds ``self.np_random`` and restarts the direction alternation, so a seeded
            run repeats exactly.
        options : dict, optional
            ``"direction"``: +1 or -1 to force the direction; ``"pose"``: ``(x, y, yaw)``
            (m, m, rad) to start elsewhere than the start pose.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        if seed is not None:
            self._episode = 0
        dirs = self.track.directions
        direction = options.pop("direction", dirs[self._episode % len(dirs)])
        pose = options.pop("pose", None)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; allowed: direction, pose")
        path = self.track.path(int(direction))
        self.direction = int(direction)
        self._episode += 1
        if pose is None:
            x, y, yaw = path.start_pose
            lat_w, yaw_w = self.start_noise
            if lat_w > 0 or yaw_w > 0:
                off = float(self.np_random.uniform(-lat_w, lat_w)) if lat_w > 0 else 0.0
                dyaw = float(self.np_random.uniform(-yaw_w, yaw_w)) if yaw_w > 0 else 0.0
                x, y = x + off * math.sin(yaw), y - off * math.cos(yaw)
                yaw += dyaw
        else:
            x, y, yaw = (float(v) for v in pose)
        self.robot.reset(x, y, yaw)
        self._tracker = LaneTracker(path, x, y)
        self._lane = self._tracker.update(x, y, yaw)
        self._steps = 0
        obs = self._observe()
        if getattr(self, "flatten", False):
            obs = obs.ravel()
        return obs, self._info(off_track=False)

    def _drive(self, omega_left: float, omega_right: float) -> tuple[bool, bool]:
        """Drive ``control_steps_per_action`` steps; return (off_track, lap_completed)."""
        assert self._tracker is not None, "call reset() before step()"
        off = lap = False
        for _ in range(self.control_steps_per_action):
            t0 = time.perf_counter()
            x, y, yaw = self.robot.step(omega_left, omega_right)
            t1 = time.perf_counter()
            self._lane = self._tracker.update(x, y, yaw)
            self.timings["physics"] += t1 - t0
            self.timings["track"] += time.perf_counter() - t1
            off = abs(self._lane.lateral) > self.reset_distance
            lap = self._lane.lap_completed
            if off or lap:
                break
        self._steps += 1
        return off, lap

    def _info(self, off_track: bool) -> dict[str, Any]:
        lane = self._lane
        assert lane is not None
        info: dict[str, Any] = {
            "distance": lane.lateral,
            "heading_error": lane.heading_error,
            "progress": lane.progress,
            "lap_completed": lane.lap_completed,
            "off_track": off_track,
            "direction": self.direction,
            "pose": self.robot.pose,
            "step": self._steps,
        }
        if self.info_points:
            info["points"] = self.last_points
        return info

    # -- checkpoints ----------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Everything a later :meth:`set_state` needs to continue this episode exactly.

        A JSON-serialisable dict: the random generator's state, the episode and step
        counters, the driving direction, the robot pose and the lane tracker's latch.

        Raises
        ------
        ValueError
            In ``"dynamic"`` mode, whose PyBullet contact state cannot be saved exactly.
        """
        if self.robot.mode != "kinematic":
            raise ValueError(
                "get_state needs mode='kinematic': the dynamic mode's PyBullet contact state "
                "cannot be saved exactly"
            )
        if self._tracker is None or self._lane is None:
            raise ValueError("get_state needs a started episode; call reset() first")
        tracker = self._tracker
        return {
            "np_random": self.np_random.bit_generator.state,
            "episode": self._episode,
            "steps": self._steps,
            "direction": self.direction,
            "pose": list(self.robot.pose),
            "tracker": [tracker._segment, tracker._s, tracker._progress],
            "lane": dataclasses.asdict(self._lane),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Continue from a :meth:`get_state` dict (same scenario and settings)."""
        if self.robot.mode != "kinematic":
            raise ValueError("set_state needs mode='kinematic' (see get_state)")
        direction = int(state["direction"])
        if direction not in self.track.directions:
            raise ValueError(
                f"state direction {direction!r} is not a direction of {self.track.name}"
            )
        self.reset(options={"direction": direction})
        self.np_random.bit_generator.state = state["np_random"]
        self._episode = int(state["episode"])
        self._steps = int(state["steps"])
        x, y, yaw = (float(v) for v in state["pose"])
        self.robot.reset(x, y, yaw)
        self.robot._pose = (x, y, yaw)  # exactly the saved floats (reset wraps the yaw)
        segment, s, progress = state["tracker"]
        tracker = self._tracker
        assert tracker is not None
        tracker._segment, tracker._s, tracker._progress = int(segment), float(s), float(progress)
        self._lane = LaneState(**state["lane"])

    @property
    def lane_state(self) -> LaneState | None:
        """Latest :class:`~robotics.world.tracks.LaneState` (distance, heading error, progress)."""
        return self._lane

    def reset_timings(self) -> None:
        """Zero the accumulated wall-clock times per phase (``self.timings``, seconds)."""
        self.timings = dict.fromkeys(_TIMING_KEYS, 0.0)

    # -- rendering ------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | None:
        """Bird's-eye RGB image (``"rgb_array"``); the GUI draws itself in ``"human"`` mode."""
        if self.render_mode == "rgb_array":
            from robotics.world.render import overhead_camera_image

            return overhead_camera_image(self.world, self.robot.pose)
        return None

    def close(self) -> None:
        """Release the PyBullet client."""
        world = getattr(self, "world", None)
        if world is not None:
            world.close()


class LaneKeepingSNNEnv(LaneKeepingBase):
    """Lane keeping for the spiking (R-STDP) controller: 50 ms steps, wheel speeds in rad/s.

    ## Action Space
    ``Box(-max_wheel_command, max_wheel_command, (2,), float32)``: left and right wheel
    angular velocities (rad/s). NaN or out-of-range commands raise ``ValueError``.

    ## Observation Space
    ``Box(float32)`` of the perception's ``state_shape``: the state the perception computes
    from the cropped point cloud (default ``"height_band"``: 4×4 curb-hit counts). The raw
    crop points are in ``info["points"]`` and :meth:`crop_points`.

    ## Rewards
    The signed distance d of the robot to the lane centre (m), positive right of the driving
    direction (docs/study.md, "The R-STDP controller").

    ## Episode End
    Terminated when ``|d|`` > ``reset_distance`` (``info["off_track"]``) or the lap is complete
    (``info["lap_completed"]``); truncated at ``episode_steps`` (10 000; scenario 2 and
    right lane 2 000).

    ## Arguments
    ``perception`` (a name from :func:`robotics.perception.perception_names` or an object
    with ``state_shape`` and ``__call__``), ``perception_kwargs``, ``max_wheel_command``
    (rad/s, default 4) and those of :class:`LaneKeepingBase`.
    """

    def __init__(
        self,
        scenario: str | Track = "scenario1",
        *,
        perception: str | PerceptionLike = "height_band",
        perception_kwargs: dict[str, Any] | None = None,
        max_wheel_command: float = 4.0,
        **kwargs: Any,
    ) -> None:
        if not (math.isfinite(max_wheel_command) and 0 < max_wheel_command <= MAX_WHEEL_SPEED):
            raise ValueError(
                f"max_wheel_command must be in (0, {MAX_WHEEL_SPEED}] rad/s, "
                f"got {max_wheel_command!r}"
            )
        super().__init__(scenario, **kwargs)
        try:
            self._set_perception(
                make_perception(perception, self.perception_context, **(perception_kwargs or {}))
            )
        except Exception:
            self.close()
            raise
        self.max_wheel_command = float(max_wheel_command)
        self.action_space = spaces.Box(
            -self.max_wheel_command, self.max_wheel_command, shape=(2,), dtype=np.float32
        )

    def step(
        self, action: NDArray[np.floating]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Apply wheel speeds (rad/s) for 50 ms; see the class docstring."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,):
            raise ValueError(
                f"action must be 2 wheel speeds (left, right) in rad/s, got shape "
                f"{np.shape(action)}"
            )
        lim = self.max_wheel_command
        if not np.all(np.isfinite(a)) or np.any(np.abs(a) > lim * (1 + 1e-6)):
            raise ValueError(
                f"wheel commands {a.tolist()} rad/s are not allowed; each must be finite and "
                f"within [-{lim}, {lim}] rad/s (the action space)"
            )
        off, lap = self._drive(float(a[0]), float(a[1]))
        obs = self._observe()
        assert self._lane is not None
        reward = float(self._lane.lateral)
        truncated = not (off or lap) and self._steps >= self.episode_steps
        return obs, reward, off or lap, truncated, self._info(off)


class LaneKeepingDQNEnv(LaneKeepingBase):
    """Lane keeping for the DQN baseline: 0.5 s steps, three discrete actions.

    ## Action Space
    ``Discrete(3)``: 0 = left (v - v_t, v + v_t), 1 = straight (v, v), 2 = right
    (v + v_t, v - v_t), with v = 1.0 and v_t = 0.25 rad/s by default; each action is held
    for 10 control steps of 50 ms.

    ## Observation Space
    ``Box(0, 1, (512,), float32)``: the crop's lane points (those in the curb height band)
    binned into a 32×16 count grid and binarised (rows far → near, columns left → right),
    flattened row by row (``flatten=False`` keeps the (32, 16) grid;
    ``perception_kwargs={"z_band": None}`` counts every crop point,
    :class:`~robotics.perception.occupancy.OccupancyGrid`).

    ## Rewards
    ``exp(-d² / (2 reward_sigma²))`` of the signed distance d (m), reward_sigma = 0.15 m.

    ## Episode End
    Terminated when ``|d|`` > ``reset_distance`` (0.25 m) or the lap is complete; truncated at
    ``episode_steps`` (1 000).

    ## Arguments
    ``grid_shape`` (default (32, 16)), ``flatten`` (default True), ``v``, ``v_turn``
    (rad/s), ``reward_sigma`` (m), ``perception`` (to replace the occupancy grid) and those
    of :class:`LaneKeepingBase`.
    """

    control_steps_per_action = 10
    default_episode_steps = 1_000

    def __init__(
        self,
        scenario: str | Track = "scenario1",
        *,
        grid_shape: tuple[int, int] = (32, 16),
        v: float = 1.0,
        v_turn: float = 0.25,
        reward_sigma: float = 0.15,
        perception: str | PerceptionLike = "occupancy",
        perception_kwargs: dict[str, Any] | None = None,
        flatten: bool = True,
        **kwargs: Any,
    ) -> None:
        for name, value in (("v", v), ("v_turn", v_turn)):
            if not (math.isfinite(value) and abs(value) <= MAX_WHEEL_SPEED / 2):
                raise ValueError(
                    f"{name} must be finite with |{name}| <= {MAX_WHEEL_SPEED / 2} rad/s, "
                    f"got {value!r}"
                )
        if not (math.isfinite(reward_sigma) and reward_sigma > 0):
            raise ValueError(f"reward_sigma must be > 0 m, got {reward_sigma!r}")
        super().__init__(scenario, **kwargs)
        pk = dict(perception_kwargs or {})
        if perception == "occupancy":
            pk.setdefault("state_shape", tuple(grid_shape))
        try:
            self._set_perception(make_perception(perception, self.perception_context, **pk))
        except Exception:
            self.close()
            raise
        self.flatten = flatten
        if flatten:
            box = self.observation_space
            self.observation_space = spaces.Box(box.low.ravel(), box.high.ravel(), dtype=np.float32)
        self.wheel_actions = (
            (v - v_turn, v + v_turn),
            (v, v),
            (v + v_turn, v - v_turn),
        )
        self.reward_sigma = float(reward_sigma)
        self.action_space = spaces.Discrete(3)
        self.step_duration = self.control_steps_per_action * CONTROL_DT

    def step(
        self, action: int | np.integer
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Hold one of the three wheel-speed pairs for 0.5 s; see the class docstring."""
        try:
            index = int(action)
            valid = index == action and 0 <= index < 3
        except (TypeError, ValueError):
            valid = False
        if not valid:
            raise ValueError(
                f"action {action!r} is not allowed; use 0 (left), 1 (straight) or 2 (right)"
            )
        off, lap = self._drive(*self.wheel_actions[index])
        obs = self._observe()
        if self.flatten:
            obs = obs.ravel()
        assert self._lane is not None
        d = self._lane.lateral
        reward = float(math.exp(-0.5 * (d / self.reward_sigma) ** 2))
        truncated = not (off or lap) and self._steps >= self.episode_steps
        return obs, reward, off or lap, truncated, self._info(off)
