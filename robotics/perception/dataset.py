"""Training data for the FCN: bird's-eye LiDAR images with drivable-area masks from the tracks.

The generator drives poses along every scenario (docs/study.md, "Perceptions"): for each
sample it picks a scenario, a driving direction, a point along the lane, a lateral offset
(default ±0.2 m) and a heading
error (default ±25°), a curb height (default 0.04–0.08 m), a vertical field of view (±15° or
±30°), range noise and dropout; it scans the PyBullet world with the simulated VLP-16 and
rasterises the crop (:func:`robotics.perception.birdseye.birdseye_image`). The mask marks the
pixels whose centre lies within half a lane width of the lane centre
(:meth:`robotics.world.tracks.Track.in_drivable_area`), for the right-hand-lane road only the right
lane of the driving direction.

On disk (``<out>/``)::

    manifest.json   format, version, seed, generator settings, per-scenario counts, timing
    data.npz        images uint8 (N, 2, H, W): height 0..255 and has-a-return 0 or 255
                    (training divides both by 255, matching the run-time [0, 1] image);
                    masks uint8 (N, H, W) (1 = drivable); per-sample metadata arrays
    png/            (optional) image/mask pairs as PNG for looking at

Everything is drawn from one ``numpy.random.Generator`` seeded by ``seed``: the same settings
and seed give the same data set.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra
from robotics.perception.base import REFERENCE_MOUNT_HEIGHT, clean_points, crop
from robotics.perception.birdseye import BirdsEyeConfig, birdseye_image, pixel_centres, to_uint8
from robotics.perception.errors import PerceptionConfigError

__all__ = [
    "DATASET_FORMAT",
    "DATASET_VERSION",
    "DatasetConfig",
    "PerceptionDataset",
    "generate_dataset",
    "load_dataset",
    "mask_for_pose",
    "sample_poses",
]

DATASET_FORMAT = "spikesim-perception-dataset"
DATASET_VERSION = 2  # 2: the has-a-return channel is stored as 0/255 like the height
_META_KEYS = (
    "scenario",
    "direction",
    "s",
    "lateral",
    "heading_error",
    "x",
    "y",
    "yaw",
    "curb_height",
    "fov_deg",
    "range_noise",
    "dropout",
    "mount_height",
    "n_points",
)


@dataclass(frozen=True)
class DatasetConfig:
    """Settings of the data-set generator.

    Parameters
    ----------
    samples_per_scenario : dict of str to int
        How many images per scenario (keys: ``scenario1``, ``scenario2``, ``scenario3``,
        ``right_lane``).
    pixel_size : float
        Bird's-eye pixel size (m); 0.05 → 80 × 40.
    max_lateral : float
        Lateral offsets are uniform in ``±max_lateral`` (m).
    max_heading_error : float
        Heading errors are uniform in ``±max_heading_error`` (deg).
    curb_heights : tuple of float
        Curb heights are uniform in this range (m); the world is rebuilt per block of samples.
    fovs : tuple of float
        Vertical half fields of view to draw from (deg), 15 and 30 for the VLP-16.
    range_noise : tuple of float
        Standard deviation of the Gaussian range noise, uniform in this range (m).
    dropout : tuple of float
        Ray dropout probability, uniform in this range.
    horizontal_resolution : float
        Azimuth step of the scan (deg).
    mount_heights : dict of str to float
        LiDAR height per scenario (m); scenarios not listed use 0.30. The right-hand-lane road
        uses the low mount of the study. Images are made with z shifted to the 0.30 m
        reference, as the FCN perception does at run time.
    block : int
        Samples per world (curb height) before the curbs are rebuilt.
    """

    samples_per_scenario: dict[str, int] = field(
        default_factory=lambda: {
            "scenario1": 400,
            "scenario2": 250,
            "right_lane": 250,
            "scenario3": 200,
        }
    )
    pixel_size: float = 0.05
    max_lateral: float = 0.2
    max_heading_error: float = 25.0
    curb_heights: tuple[float, float] = (0.04, 0.08)
    fovs: tuple[float, ...] = (15.0, 30.0)
    range_noise: tuple[float, float] = (0.0, 0.01)
    dropout: tuple[float, float] = (0.0, 0.1)
    horizontal_resolution: float = 0.2
    mount_heights: dict[str, float] = field(default_factory=dict)
    block: int = 25

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form for the manifest."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


@dataclass
class PerceptionDataset:
    """An in-memory data set (see the module docstring for the layout).

    Attributes
    ----------
    images : ndarray of uint8, shape (N, 2, H, W)
    masks : ndarray of uint8, shape (N, H, W)
    meta : dict of str to ndarray
        Per-sample metadata (``scenario``, ``direction``, ``lateral`` m, ``heading_error``
        rad, ``curb_height`` m, ``fov_deg``, ``range_noise`` m, ``dropout``, ...).
    manifest : dict
    path : Path or None
    """

    images: NDArray[np.uint8]
    masks: NDArray[np.uint8]
    meta: dict[str, NDArray[Any]]
    manifest: dict[str, Any]
    path: Path | None = None

    def __len__(self) -> int:
        return len(self.images)


def sample_poses(
    track: Any,
    n: int,
    rng: np.random.Generator,
    *,
    max_lateral: float = 0.2,
    max_heading_error_deg: float = 25.0,
) -> list[dict[str, float]]:
    """Random robot poses near the lane centre of a track, both directions where allowed.

    Parameters
    ----------
    track : robotics.world.tracks.Track
    n : int
        Number of poses.
    rng : numpy.random.Generator
    max_lateral : float
        Offsets uniform in ``±max_lateral`` (m, positive right of the driving direction).
    max_heading_error_deg : float
        Heading errors uniform in ``±max_heading_error_deg`` (deg).

    Returns
    -------
    list of dict
        ``direction``, ``s`` (m along the lane), ``lateral`` (m), ``heading_error`` (rad),
        ``x``, ``y`` (m), ``yaw`` (rad) per pose.
    """
    poses = []
    paths = {d: track.path(d) for d in track.directions}
    for _ in range(n):
        direction = int(rng.choice(track.directions))
        path = paths[direction]
        s = float(rng.uniform(0.0, path.length))
        d = float(rng.uniform(-max_lateral, max_lateral))
        he = math.radians(float(rng.uniform(-max_heading_error_deg, max_heading_error_deg)))
        cx, cy, h = path.pose_at(s)
        x = cx + d * math.sin(h)  # right of the driving direction is (sin h, -cos h)
        y = cy - d * math.cos(h)
        poses.append(
            {
                "direction": direction,
                "s": s,
                "lateral": d,
                "heading_error": he,
                "x": x,
                "y": y,
                "yaw": h + he,
            }
        )
    return poses


def mask_for_pose(
    track: Any,
    sensor_x: float,
    sensor_y: float,
    sensor_yaw: float,
    direction: int = 1,
    cfg: BirdsEyeConfig | None = None,
) -> NDArray[np.uint8]:
    """Ground-truth drivable mask of the bird's-eye image seen from a sensor pose.

    Parameters
    ----------
    track : robotics.world.tracks.Track
    sensor_x, sensor_y : float
        Sensor position in the world (m).
    sensor_yaw : float
        Sensor heading (rad); the sensor is assumed level.
    direction : int
        Driving direction (selects the lane of the right-hand-lane road).
    cfg : BirdsEyeConfig, optional

    Returns
    -------
    ndarray of uint8, shape (H, W)
        1 where the pixel centre lies within half a lane width of the lane centre.
    """
    c = pixel_centres(cfg)
    cs, sn = math.cos(sensor_yaw), math.sin(sensor_yaw)
    wx = sensor_x + cs * c[..., 0] - sn * c[..., 1]
    wy = sensor_y + sn * c[..., 0] + cs * c[..., 1]
    inside = track.in_drivable_area(np.stack([wx, wy], axis=-1), direction)
    return np.asarray(inside, dtype=np.uint8)


def _write(ds: PerceptionDataset, out: Path, png: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    arrays = {"images": ds.images, "masks": ds.masks}
    arrays.update({f"meta_{k}": v for k, v in ds.meta.items()})
    tmp = out / "data.tmp.npz"
    np.savez_compressed(tmp, **arrays)
    tmp.replace(out / "data.npz")
    (out / "manifest.json").write_text(json.dumps(ds.manifest, indent=2) + "\n")
    if png:
        with needs_extra(__name__):
            from PIL import Image

        pdir = out / "png"
        pdir.mkdir(exist_ok=True)
        for i in range(len(ds)):
            Image.fromarray(ds.images[i, 0]).save(pdir / f"{i:05d}_height.png")
            Image.fromarray(ds.images[i, 1]).save(pdir / f"{i:05d}_hit.png")
            Image.fromarray(ds.masks[i] * 255).save(pdir / f"{i:05d}_mask.png")


#: LiDAR mount per scenario (names of :data:`robotics.world.robot.MOUNTS`): the right-hand-lane road
#: uses the low mount of the study so that the right edge stays visible.
DEFAULT_MOUNTS = {"right_lane": "low"}


def generate_dataset(
    out: Path | str | None,
    config: DatasetConfig | None = None,
    *,
    seed: int = 0,
    png: bool = False,
    progress: bool = True,
) -> PerceptionDataset:
    """Scan the scenarios at random poses and write images with their drivable masks.

    Parameters
    ----------
    out : path-like or None
        Output directory (``manifest.json``, ``data.npz``, optional ``png/``); ``None`` keeps
        the data set in memory only.
    config : DatasetConfig, optional
        Generator settings (defaults: 1100 samples over the four scenarios at 5 cm pixels).
    seed : int, default 0
        Seed of the one ``numpy.random.Generator`` that draws every pose, curb height, field
        of view, noise level and the noise itself.
    png : bool, default False
        Also write PNG image/mask pairs.
    progress : bool, default True
        Show a tqdm progress bar.

    Returns
    -------
    PerceptionDataset

    Raises
    ------
    PerceptionConfigError
        For an unknown scenario or an empty configuration.
    """
    from robotics.sensors.lidar import Lidar, LidarConfig, PoseScanner
    from robotics.world.robot import MOUNTS
    from robotics.world.tracks import SCENARIOS, make_track

    cfg = config or DatasetConfig()
    unknown = sorted(set(cfg.samples_per_scenario) - set(SCENARIOS))
    if unknown:
        raise PerceptionConfigError(
            f"unknown scenario(s) {unknown} in samples_per_scenario; allowed: {sorted(SCENARIOS)}."
        )
    total = int(sum(cfg.samples_per_scenario.values()))
    if total <= 0:
        raise PerceptionConfigError("samples_per_scenario asks for no samples.")
    bev = BirdsEyeConfig(pixel_size=cfg.pixel_size)
    h, w = bev.shape
    rng = np.random.default_rng(seed)
    images = np.zeros((total, 2, h, w), dtype=np.uint8)
    masks = np.zeros((total, h, w), dtype=np.uint8)
    meta: dict[str, list[Any]] = {k: [] for k in _META_KEYS}
    bar = None
    if progress:
        with needs_extra(__name__):
            from tqdm.auto import tqdm

        bar = tqdm(total=total, desc="perception data set", unit="img")
    t0 = time.perf_counter()
    i = 0
    for scenario, n in cfg.samples_per_scenario.items():
        if n <= 0:
            continue
        track = make_track(scenario)
        mount_name = DEFAULT_MOUNTS.get(scenario, "top")
        mount = MOUNTS[mount_name]
        if scenario in cfg.mount_heights:
            from robotics.world.robot import Mount

            mount = Mount(mount.x, mount.y, float(cfg.mount_heights[scenario]))
        poses = sample_poses(
            track,
            n,
            rng,
            max_lateral=cfg.max_lateral,
            max_heading_error_deg=cfg.max_heading_error,
        )
        with PoseScanner(track, mount=mount, curb_height=float(np.mean(cfg.curb_heights))) as sc:
            curb = sc.world.curb_height
            for k, pose in enumerate(poses):
                if k % max(1, cfg.block) == 0:
                    curb = float(rng.uniform(*cfg.curb_heights))
                    sc.set_curb_height(curb)
                fov = float(rng.choice(cfg.fovs))
                noise = float(rng.uniform(*cfg.range_noise))
                drop = float(rng.uniform(*cfg.dropout))
                sc.lidar = Lidar(
                    LidarConfig(
                        vertical_fov=fov,
                        horizontal_resolution=cfg.horizontal_resolution,
                        range_noise=noise,
                        dropout=drop,
                    )
                )
                pts = sc.crop_at(pose["x"], pose["y"], pose["yaw"], rng=rng)
                pts = clean_points(pts)
                pts[:, 2] += np.float32(mount.z - REFERENCE_MOUNT_HEIGHT)
                pts = crop(pts)
                img = birdseye_image(pts, bev)
                images[i, 0] = to_uint8(img[0])
                images[i, 1] = to_uint8(img[1])
                origin, _ = sc.sensor_pose(pose["x"], pose["y"], pose["yaw"])
                masks[i] = mask_for_pose(
                    track, float(origin[0]), float(origin[1]), pose["yaw"], pose["direction"], bev
                )
                for key in ("direction", "s", "lateral", "heading_error", "x", "y", "yaw"):
                    meta[key].append(pose[key])
                meta["scenario"].append(scenario)
                meta["curb_height"].append(curb)
                meta["fov_deg"].append(fov)
                meta["range_noise"].append(noise)
                meta["dropout"].append(drop)
                meta["mount_height"].append(mount.z)
                meta["n_points"].append(len(pts))
                i += 1
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    seconds = time.perf_counter() - t0
    arrays = {k: np.asarray(v) for k, v in meta.items()}
    counts = {s: int((arrays["scenario"] == s).sum()) for s in cfg.samples_per_scenario}
    manifest = {
        "format": DATASET_FORMAT,
        "version": DATASET_VERSION,
        "seed": seed,
        "samples": total,
        "counts": counts,
        "birdseye": bev.to_dict(),
        "generator": cfg.to_dict(),
        "mounts": {s: DEFAULT_MOUNTS.get(s, "top") for s in cfg.samples_per_scenario},
        "mask_rule": "pixel centre within half a lane width of the lane centre "
        "(robotics.world.tracks.Track.in_drivable_area)",
        "image_channels": ["height: max z clipped to z_range, 0..255", "has a return: 0 or 255"],
        "drivable_fraction": float(masks.mean()),
        "seconds": round(seconds, 2),
    }
    ds = PerceptionDataset(images, masks, arrays, manifest, Path(out) if out else None)
    if out is not None:
        _write(ds, Path(out), png)
    if masks.mean() < 0.01:  # pragma: no cover - a geometry bug would show up here
        warnings.warn(
            "the generated masks are almost empty; check the track geometry", stacklevel=2
        )
    return ds


def load_dataset(path: Path | str) -> PerceptionDataset:
    """Read a data set written by :func:`generate_dataset`.

    Raises
    ------
    FileNotFoundError
        When ``path`` has no ``manifest.json``/``data.npz`` (the message gives the command).
    PerceptionConfigError
        For another format or version.
    """
    p = Path(path)
    man_p, data_p = p / "manifest.json", p / "data.npz"
    if not man_p.is_file() or not data_p.is_file():
        raise FileNotFoundError(
            f"no perception data set in {p} (need manifest.json and data.npz). Generate one "
            f"with `python -m robotics.perception dataset --out {p}`."
        )
    manifest = json.loads(man_p.read_text())
    if manifest.get("format") != DATASET_FORMAT or manifest.get("version") != DATASET_VERSION:
        raise PerceptionConfigError(
            f"{p} holds format {manifest.get('format')!r} version {manifest.get('version')!r}; "
            f"this code reads {DATASET_FORMAT!r} version {DATASET_VERSION}. Regenerate it."
        )
    with np.load(data_p, allow_pickle=False) as z:
        images, masks = z["images"], z["masks"]
        meta = {k[5:]: z[k] for k in z.files if k.startswith("meta_")}
    return PerceptionDataset(images, masks, meta, manifest, p)
