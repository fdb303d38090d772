"""Velodyne VLP-16 model: rays cast into the study's world, returned as sensor-frame points.

Points are returned in the **sensor frame**: x forward, y left, z up, metres; with the 0.30 m
top mount the ground lies at z ≈ -0.30. Rays hit the ground and the curbs, never the robot's
own body. Two backends cast them and agree to rounding (a test checks every ray):

- ``"numba"`` (default): :class:`robotics.sensors.raycast.RayMesh`, one Numba kernel over the
  world's ground plane and curb mesh, about ten times faster than PyBullet for a full scan;
- ``"pybullet"``: PyBullet's ``p.rayTestBatch`` in chunks of at most 16 383 rays (its limit
  per call), with the collision mask of :mod:`robotics.world.scene`. Use it when bodies other
  than the ground and the curbs are added to the PyBullet world.

The **fast path** casts only the rays that can land in the crop: a ray can only hit something
at a height between the ground and the tallest obstacle, which bounds its range from below;
if the crop box cannot be reached beyond that range the ray is skipped. The set is a superset
of the rays that produce crop points, so the cropped fast scan equals the cropped full scan
(a test checks this). With ±15° at 0.30 m and 6 cm curbs it casts about 3 000 of 28 800 rays.

Range noise is Gaussian, clipped at ±4σ (so the fast path can stay exact), and dropout drops
each return with a fixed probability; both are drawn from a caller's ``np.random.Generator``.

Examples
--------
>>> from robotics.sensors.lidar import LidarConfig, PoseScanner  # doctest: +SKIP
>>> scanner = PoseScanner("scenario1", LidarConfig(vertical_fov=30.0))  # doctest: +SKIP
>>> pts = scanner.crop_at(5.0, 0.55, 0.1, rng=np.random.default_rng(0))  # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import pybullet as p

from robotics.world.scene import RAY_MASK, World

__all__ = [
    "BACKENDS",
    "CROP",
    "MAX_RAYS_PER_BATCH",
    "MAX_RAYS_PER_SCAN",
    "Lidar",
    "LidarConfig",
    "PoseScanner",
    "crop_points",
]

BACKENDS = ("numba", "pybullet")  # ray casters, see the module docstring
MAX_RAYS_PER_BATCH = 16_383  # pybullet's limit on results of one rayTestBatch call
MAX_RAYS_PER_SCAN = 500_000  # guard against absurd resolutions (0.01° × 16 ch = 576 000)
CROP = (0.0, 4.0, -1.0, 1.0)  # m: x_min, x_max (forward), y_min, y_max (lateral, left +)
NOISE_CLIP = 4.0  # range noise is clipped at ± NOISE_CLIP standard deviations
_EPS = 1e-6  # m, slack of the fast-path test (it only needs to be a superset)


@dataclass(frozen=True)
class LidarConfig:
    """Parameters of the simulated VLP-16.

    Parameters
    ----------
    channels : int
        Number of laser channels, evenly spread over ``[-vertical_fov, +vertical_fov]``.
    vertical_fov : float
        Half vertical field of view (deg): 15 for the real sensor, 30 for the thesis option.
    horizontal_resolution : float
        Azimuth step (deg): 0.2 or 0.4 on the real sensor.
    max_range : float
        Ray length (m).
    range_noise : float
        Standard deviation of Gaussian range noise (m), 0 for none.
    dropout : float
        Probability that a return is lost, in [0, 1).
    backend : {"numba", "pybullet"}
        Ray caster (see the module docstring); both give the same points to rounding.
    chunk_size : int
        Rays per ``rayTestBatch`` call, 1..16383 (``"pybullet"`` backend).
    num_threads : int
        Threads for ``rayTestBatch`` (1 = single core, 0 = let Bullet decide; ``"pybullet"``
        backend).
    """

    channels: int = 16
    vertical_fov: float = 15.0
    horizontal_resolution: float = 0.2
    max_range: float = 5.0
    range_noise: float = 0.0
    dropout: float = 0.0
    backend: str = "numba"
    chunk_size: int = MAX_RAYS_PER_BATCH
    num_threads: int = 1

    def __post_init__(self) -> None:
        """Validate the configuration; messages name the value and what is allowed."""
        checks = [
            ("channels", self.channels, 1, 128),
            ("vertical_fov", self.vertical_fov, 0.0, 89.0),
            ("horizontal_resolution", self.horizontal_resolution, 0.01, 10.0),
            ("max_range", self.max_range, 0.1, 100.0),
            ("range_noise", self.range_noise, 0.0, 0.5),
            ("dropout", self.dropout, 0.0, 0.999),
            ("num_threads", self.num_threads, 0, 64),
        ]
        for name, value, lo, hi in checks:
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"LidarConfig.{name} must be in [{lo}, {hi}], got {value!r}")
        if self.backend not in BACKENDS:
            raise ValueError(
                f"LidarConfig.backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}"
            )
        if not 1 <= self.chunk_size <= MAX_RAYS_PER_BATCH:
            raise ValueError(
                f"LidarConfig.chunk_size {self.chunk_size!r} exceeds pybullet's ray limit: "
                f"rayTestBatch returns at most {MAX_RAYS_PER_BATCH} results per call, so use "
                f"1..{MAX_RAYS_PER_BATCH} (scans are split into chunks of that size)"
            )
        if self.n_rays > MAX_RAYS_PER_SCAN:
            raise ValueError(
                f"LidarConfig gives {self.n_rays} rays per scan ({self.channels} channels × "
                f"{self.n_azimuths} azimuths at {self.horizontal_resolution}°), over the limit "
                f"of {MAX_RAYS_PER_SCAN}; use a coarser horizontal_resolution or fewer channels"
            )

    @property
    def n_azimuths(self) -> int:
        """Azimuth steps per revolution."""
        return round(360.0 / self.horizontal_resolution)

    @property
    def n_rays(self) -> int:
        """Rays in a full 360° scan."""
        return self.channels * self.n_azimuths

    @property
    def elevations_deg(self) -> NDArray[np.float64]:
        """Channel elevation angles (deg), lowest first."""
        if self.channels == 1:
            return np.zeros(1)
        return np.linspace(-self.vertical_fov, self.vertical_fov, self.channels)


def crop_points(
    points: NDArray[np.floating], crop: tuple[float, float, float, float] = CROP
) -> NDArray[np.floating]:
    """Keep the sensor-frame points inside the crop box (bounds inclusive).

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Sensor-frame points (m).
    crop : tuple of float
        ``(x_min, x_max, y_min, y_max)`` (m); default forward [0, 4] × lateral [-1, 1].

    Returns
    -------
    ndarray, shape (M, 3)
        The points inside, in their original order and dtype.
    """
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    x, y = points[:, 0], points[:, 1]
    keep = (x >= crop[0]) & (x <= crop[1]) & (y >= crop[2]) & (y <= crop[3])
    return points[keep]


@lru_cache(maxsize=16)
def _ray_table(
    channels: int, vertical_fov: float, horizontal_resolution: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Unit ray directions (N, 3), elevations (N,) and azimuths (N,) in rad, azimuth-major."""
    cfg = LidarConfig(channels, vertical_fov, horizontal_resolution)
    elev = np.radians(cfg.elevations_deg)
    az = np.radians(np.linspace(-180.0, 180.0, cfg.n_azimuths, endpoint=False))
    az_g, el_g = np.meshgrid(az, elev, indexing="ij")
    az_g, el_g = az_g.ravel(), el_g.ravel()
    dirs = np.stack(
        [np.cos(el_g) * np.cos(az_g), np.cos(el_g) * np.sin(az_g), np.sin(el_g)], axis=1
    )
    for a in (dirs, el_g, az_g):
        a.setflags(write=False)
    return dirs, el_g, az_g


class Lidar:
    """A VLP-16 that casts rays into a PyBullet client.

    Parameters
    ----------
    config : LidarConfig
        Sensor parameters.
    crop : tuple of float
        Crop box used by :meth:`scan_crop` and the fast path (m).
    """

    def __init__(
        self,
        config: LidarConfig | None = None,
        crop: tuple[float, float, float, float] = CROP,
    ) -> None:
        self.config = config or LidarConfig()
        self.crop = tuple(float(c) for c in crop)
        if not (self.crop[0] < self.crop[1] and self.crop[2] < self.crop[3]):
            raise ValueError(f"crop must be (x_min < x_max, y_min < y_max), got {crop!r}")
        cfg = self.config
        self.directions, self.elevation, self.azimuth = _ray_table(
            cfg.channels, cfg.vertical_fov, cfg.horizontal_resolution
        )
        self._fast_cache: dict[tuple[float, float, float], NDArray[np.int64]] = {}

    @property
    def n_rays(self) -> int:
        """Rays in a full scan."""
        return len(self.directions)

    def fast_ray_indices(
        self, sensor_height: float, max_obstacle_height: float, tilt_margin: float = 0.0
    ) -> NDArray[np.int64]:
        """Indices of the rays that can produce a point inside the crop.

        Parameters
        ----------
        sensor_height : float
            Sensor origin above the ground (m).
        max_obstacle_height : float
            Height of the tallest object in the world (m).
        tilt_margin : float
            Largest roll/pitch of the sensor to allow for (rad), 0 for a level sensor.

        Returns
        -------
        ndarray of int64
            Sorted ray indices (a subset of ``range(n_rays)``).
        """
        key = (round(sensor_height, 9), round(max_obstacle_height, 9), round(tilt_margin, 9))
        cached = self._fast_cache.get(key)
        if cached is not None:
            return cached
        cfg = self.config
        el, az = self.elevation, self.azimuth
        h, top = sensor_height, max_obstacle_height
        noise = NOISE_CLIP * cfg.range_noise
        # smallest range at which the ray can hit anything (ground or an obstacle)
        if h <= top:
            r_lo = np.zeros_like(el)
            possible = np.ones(el.shape, dtype=bool)
        else:
            sz = np.sin(el - tilt_margin)  # steepest downward direction within the tilt margin
            possible = sz < 0.0
            with np.errstate(divide="ignore"):
                r_lo = np.where(possible, (h - top) / np.maximum(-sz, 1e-300), np.inf)
        r_lo = np.maximum(r_lo - noise, 0.0)
        possible &= r_lo <= cfg.max_range
        # horizontal (sensor-frame) distances: where the ray's ground track is inside the crop
        rho_lo = r_lo * np.cos(el)
        rho_hi = (cfg.max_range + noise) * np.cos(el)
        dx, dy = np.cos(az), np.sin(az)
        x0, x1, y0, y1 = self.crop
        enter = np.zeros_like(el)
        leave = np.full_like(el, np.inf)
        for d, lo, hi in ((dx, x0 - _EPS, x1 + _EPS), (dy, y0 - _EPS, y1 + _EPS)):
            flat = np.abs(d) < 1e-12
            with np.errstate(divide="ignore", invalid="ignore"):
                a, b = lo / d, hi / d
            t_min = np.where(
                flat, np.where((lo <= 0) & (hi >= 0), -np.inf, np.inf), np.minimum(a, b)
            )
            t_max = np.where(
                flat, np.where((lo <= 0) & (hi >= 0), np.inf, -np.inf), np.maximum(a, b)
            )
            enter = np.maximum(enter, t_min)
            leave = np.minimum(leave, t_max)
        reach = (leave >= enter) & (leave >= rho_lo - _EPS) & (enter <= rho_hi + _EPS)
        reach &= leave > 2 * _EPS  # backward rays touch the box only at the origin itself
        idx = np.flatnonzero(possible & reach)
        idx.setflags(write=False)
        self._fast_cache[key] = idx
        return idx

    def cast(
        self,
        world: World,
        origin: NDArray[np.float64],
        rotation: NDArray[np.float64],
        indices: NDArray[np.int64] | None = None,
        rng: np.random.Generator | None = None,
    ) -> NDArray[np.float32]:
        """Cast rays and return the returns as sensor-frame points.

        Parameters
        ----------
        world : World
            The world whose ground and curbs the rays hit.
        origin : ndarray, shape (3,)
            Sensor origin in the world (m).
        rotation : ndarray, shape (3, 3)
            Sensor-to-world rotation.
        indices : ndarray of int, optional
            Rays to cast (default: all), in table order.
        rng : numpy.random.Generator, optional
            Source of range noise and dropout; required when either is enabled.

        Returns
        -------
        ndarray of float32, shape (N, 3)
            One point per return, in ray order.
        """
        cfg = self.config
        if (cfg.range_noise > 0 or cfg.dropout > 0) and rng is None:
            raise ValueError(
                "range_noise/dropout are enabled: pass rng=np.random.Generator (e.g. the "
                "env's self.np_random)"
            )
        dirs = self.directions if indices is None else self.directions[indices]
        n = len(dirs)
        if n == 0:
            return np.zeros((0, 3), dtype=np.float32)
        rot = np.asarray(rotation, dtype=np.float64)
        dx, dy, dz = dirs[:, 0], dirs[:, 1], dirs[:, 2]
        ox, oy, oz = (float(v) for v in origin)
        rng_m = cfg.max_range
        # elementwise (not matmul) so a ray's end point does not depend on the batch size
        to = np.empty((n, 3))
        to[:, 0] = ox + rng_m * (rot[0, 0] * dx + rot[0, 1] * dy + rot[0, 2] * dz)
        to[:, 1] = oy + rng_m * (rot[1, 0] * dx + rot[1, 1] * dy + rot[1, 2] * dz)
        to[:, 2] = oz + rng_m * (rot[2, 0] * dx + rot[2, 1] * dy + rot[2, 2] * dz)
        if cfg.backend == "numba":
            fraction, hit = world.ray_mesh.cast(np.array([ox, oy, oz]), to)
        else:
            fraction, hit = self._cast_pybullet(world.client, (ox, oy, oz), to)
        r = fraction * rng_m
        if cfg.range_noise > 0:
            assert rng is not None
            sigma = cfg.range_noise
            r = r + np.clip(rng.normal(0.0, sigma, n), -NOISE_CLIP * sigma, NOISE_CLIP * sigma)
        if cfg.dropout > 0:
            assert rng is not None
            hit &= rng.random(n) >= cfg.dropout
        r = r[hit]
        pts = np.empty((len(r), 3), dtype=np.float32)
        pts[:, 0] = r * dx[hit]
        pts[:, 1] = r * dy[hit]
        pts[:, 2] = r * dz[hit]
        return pts

    def _cast_pybullet(
        self, client: int, origin: tuple[float, float, float], to: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Hit fractions and hit flags of rays origin→to from PyBullet's ``rayTestBatch``."""
        n = len(to)
        frm = np.empty((n, 3))
        frm[:] = origin
        fraction = np.empty(n)
        hit = np.empty(n, dtype=bool)
        chunk = self.config.chunk_size
        for start in range(0, n, chunk):
            res = p.rayTestBatch(
                frm[start : start + chunk],
                to[start : start + chunk],
                numThreads=self.config.num_threads,
                collisionFilterMask=RAY_MASK,
                physicsClientId=client,
            )
            if len(res) != min(chunk, n - start):
                raise RuntimeError(f"rayTestBatch returned {len(res)} results for a chunk")
            stop = start + len(res)
            fraction[start:stop] = [r[2] for r in res]
            hit[start:stop] = [r[0] >= 0 for r in res]
        return fraction, hit

    def scan(
        self,
        world: World,
        origin: NDArray[np.float64],
        rotation: NDArray[np.float64],
        rng: np.random.Generator | None = None,
    ) -> NDArray[np.float32]:
        """Full 360° scan: all returns, sensor frame (N, 3) float32 (m)."""
        return self.cast(world, origin, rotation, None, rng)

    def scan_crop(
        self,
        world: World,
        origin: NDArray[np.float64],
        rotation: NDArray[np.float64],
        *,
        max_obstacle_height: float,
        rng: np.random.Generator | None = None,
        fast: bool = True,
        sensor_height: float | None = None,
        tilt_margin: float = 0.0,
    ) -> NDArray[np.float32]:
        """Points inside the crop box, sensor frame (M, 3) float32 (m).

        Parameters
        ----------
        world, origin, rotation, rng
            As for :meth:`cast`.
        max_obstacle_height : float
            Height of the tallest object in the world (m), e.g. ``world.max_obstacle_height``.
        fast : bool
            Cast only the rays that can land in the crop (same result as the full scan).
        sensor_height : float, optional
            Sensor height above the ground (m); default ``origin[2]``.
        tilt_margin : float
            Largest sensor roll/pitch to allow for in the fast path (rad).
        """
        indices = None
        if fast:
            h = float(origin[2]) if sensor_height is None else sensor_height
            indices = self.fast_ray_indices(h, max_obstacle_height, tilt_margin)
        return crop_points(self.cast(world, origin, rotation, indices, rng), self.crop)


class PoseScanner:
    """Scan the cropped cloud of a scenario at arbitrary robot poses (no robot body needed).

    Meant for data-set generation: place the sensor at ``(x, y, yaw)``, optionally change the
    curb height, and get the cropped points.

    Parameters
    ----------
    scenario : str or Track
        Scenario name (see :func:`robotics.world.tracks.make_track`) or a track.
    config : LidarConfig, optional
        Sensor parameters (FOV, resolution, noise, dropout).
    mount : str or Mount
        ``"top"``, ``"low"`` or a :class:`robotics.world.robot.Mount` (base-frame offsets).
    curb_height : float
        Initial curb height (m).
    fast : bool
        Use the fast path.
    """

    def __init__(
        self,
        scenario: object,
        config: LidarConfig | None = None,
        *,
        mount: object = "top",
        curb_height: float = 0.06,
        fast: bool = True,
    ) -> None:
        from robotics.world.robot import MOUNTS, Mount
        from robotics.world.tracks import Track, make_track

        track = scenario if isinstance(scenario, Track) else make_track(str(scenario))
        if isinstance(mount, str):
            if mount not in MOUNTS:
                raise ValueError(
                    f"unknown LiDAR mount {mount!r}; allowed: {', '.join(MOUNTS)} or a Mount"
                )
            mount = MOUNTS[mount]
        if not isinstance(mount, Mount):
            raise TypeError(f"mount must be a name or a Mount, got {type(mount).__name__}")
        self.track = track
        self.mount = mount
        self.world = World(track, curb_height=curb_height)
        self.lidar = Lidar(config)
        self.fast = fast

    def set_curb_height(self, height: float) -> None:
        """Rebuild the curbs with a new height (m)."""
        self.world.set_curb_height(height)

    def sensor_pose(self, x: float, y: float, yaw: float) -> tuple[NDArray, NDArray]:
        """Sensor origin (3,) and rotation (3, 3) for a robot at ``(x, y, yaw)`` (m, rad)."""
        c, s = math.cos(yaw), math.sin(yaw)
        m = self.mount
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return np.array([x + c * m.x - s * m.y, y + s * m.x + c * m.y, m.z]), rot

    def crop_at(
        self, x: float, y: float, yaw: float, rng: np.random.Generator | None = None
    ) -> NDArray[np.float32]:
        """Cropped sensor-frame points (M, 3) float32 for a robot at ``(x, y, yaw)``."""
        origin, rot = self.sensor_pose(x, y, yaw)
        return self.lidar.scan_crop(
            self.world,
            origin,
            rot,
            max_obstacle_height=self.world.max_obstacle_height,
            rng=rng,
            fast=self.fast,
        )

    def close(self) -> None:
        """Release the PyBullet client."""
        self.world.close()

    def __enter__(self) -> PoseScanner:
        """Context manager closing the client."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the client."""
        self.close()
