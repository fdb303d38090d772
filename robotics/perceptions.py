"""Registry of perceptions: cropped point cloud → state grid for the lane-keeping envs.

A perception is any object with

* ``state_shape``: ``tuple[int, ...]``, the shape of the state it returns;
* ``__call__(points: ndarray (N, 3) float32) -> ndarray float32`` of that shape, where the
  points are sensor-frame crop points (m; x forward in [0, 4], y left in [-1, 1], z up);
* optionally ``state_low`` / ``state_high`` (floats or arrays; default 0 and ``+inf``)
  bounding the state for the observation space.

A factory builds one from a :class:`PerceptionContext` (what the env knows about the sensor)
plus keyword arguments given by the user::

    from robotics.perceptions import register_perception

    def make_my_perception(context, *, cells=(8, 8)):
        return MyPerception(context.sensor_height, cells)

    register_perception("my_perception", make_my_perception)
    env = gymnasium.make("spikesim/LaneKeepingSNN-v0", perception="my_perception",
                         perception_kwargs={"cells": (4, 4)})

Names registered here by this module: ``"height_band"`` (spec §4, the default:
:class:`robotics.perception.HeightBandPerception`, the perception package's one height band,
built with the env's sensor height as ``mount_height`` and the rays of a scan as the count
bound) and ``"occupancy"`` (the DQN's binarised count grid,
:class:`robotics.height_band.OccupancyGrid`, on the same
:func:`robotics.perception.count_grid`). Names this registry does not know are looked up in
``robotics.perception``'s own registry when that package is installed (e.g.
``"grid_gradient"``, ``"fcn_grid"``), so it can add perceptions without editing the envs.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "PERCEPTIONS",
    "Perception",
    "PerceptionContext",
    "make_perception",
    "perception_names",
    "register_perception",
]


@runtime_checkable
class Perception(Protocol):
    """What the envs need from a perception (see module docstring)."""

    state_shape: tuple[int, ...]

    def __call__(self, points: NDArray[np.float32]) -> NDArray[np.float32]:
        """Map sensor-frame crop points (N, 3) to a float32 state of ``state_shape``."""
        ...


@dataclass(frozen=True)
class PerceptionContext:
    """Facts about the sensor and scenario that a perception factory may use.

    Attributes
    ----------
    sensor_height : float
        Height of the sensor origin above the ground (m); the ground is at
        ``z = -sensor_height`` in the sensor frame.
    crop : tuple of float
        ``(x_min, x_max, y_min, y_max)`` of the crop (m).
    max_points : int
        Upper bound on the number of crop points (rays of a full scan).
    curb_height : float
        Curb height of the world (m).
    scenario : str
        Scenario name.
    vertical_fov : float
        Half vertical field of view of the LiDAR (deg).
    """

    sensor_height: float = 0.30
    crop: tuple[float, float, float, float] = (0.0, 4.0, -1.0, 1.0)
    max_points: int = 28_800
    curb_height: float = 0.06
    scenario: str = "scenario1"
    vertical_fov: float = 15.0


PerceptionFactory = Callable[..., Perception]
PERCEPTIONS: dict[str, PerceptionFactory] = {}


def register_perception(name: str, factory: PerceptionFactory) -> None:
    """Register a perception factory ``factory(context, **kwargs) -> Perception`` by name.

    Raises
    ------
    ValueError
        If the name is taken (registries refuse duplicates) or not a non-empty string.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"perception name must be a non-empty string, got {name!r}")
    if name in PERCEPTIONS:
        raise ValueError(f"perception {name!r} is already registered")
    if not callable(factory):
        raise TypeError(f"factory for {name!r} must be callable, got {type(factory).__name__}")
    PERCEPTIONS[name] = factory


def _external() -> Any | None:
    """The ``robotics.perception`` package's registry module, or None when absent."""
    try:
        return importlib.import_module("robotics.perception.registry")
    except ModuleNotFoundError as exc:
        if exc.name in ("robotics.perception", "robotics.perception.registry"):
            return None
        raise


def perception_names() -> list[str]:
    """Sorted names usable as ``perception=``: this registry's and ``robotics.perception``'s."""
    names = set(PERCEPTIONS)
    ext = _external()
    if ext is not None:
        names.update(ext.perception_names())
    return sorted(names)


def make_perception(
    spec: str | Perception, context: PerceptionContext | None = None, **kwargs: Any
) -> Perception:
    """Resolve a perception name (or pass an object through after checking it).

    Names are looked up here first (factories get ``context``); names registered only in
    ``robotics.perception``'s registry are built there with ``**kwargs``, adding
    ``mount_height=context.sensor_height`` when the sensor is not at 0.30 m and the caller
    did not set it.

    Parameters
    ----------
    spec : str or Perception
        A registered name, or an object with ``state_shape`` and ``__call__``.
    context : PerceptionContext, optional
        Passed to the factory.
    **kwargs
        Passed to the factory (only with a name).

    Raises
    ------
    ValueError
        Unknown name (the message lists the registered ones and a close match).
    TypeError
        An object without ``state_shape`` or ``__call__``.
    """
    context = context or PerceptionContext()
    if isinstance(spec, str):
        if spec in PERCEPTIONS:
            obj = PERCEPTIONS[spec](context, **kwargs)
        else:
            ext = _external()
            if ext is None or spec not in ext.perception_names():
                names = perception_names()
                hint = difflib.get_close_matches(spec, names, n=1)
                extra = f" Did you mean {hint[0]!r}?" if hint else ""
                raise ValueError(
                    f"unknown perception {spec!r}; registered: {', '.join(names)}.{extra}"
                )
            if abs(context.sensor_height - 0.30) > 1e-12:
                kwargs.setdefault("mount_height", context.sensor_height)
            obj = ext.make_perception(spec, **kwargs)
    else:
        if kwargs:
            raise TypeError("perception_kwargs are only used with a perception name")
        obj = spec
    shape = getattr(obj, "state_shape", None)
    if not callable(obj) or shape is None:
        raise TypeError(
            f"a perception needs a 'state_shape' attribute and __call__(points) -> ndarray; "
            f"got {type(obj).__name__}"
        )
    shape = tuple(shape)
    if not (shape and all(isinstance(n, int | np.integer) and n > 0 for n in shape)):
        raise TypeError(f"perception state_shape must be a tuple of positive ints, got {shape!r}")
    return obj


def _register_builtin() -> None:
    from robotics.height_band import OccupancyGrid
    from robotics.perception.base import CROP_X, CROP_Y
    from robotics.perception.height_band import HeightBandPerception

    def height_band(context: PerceptionContext, **kw: Any) -> Perception:
        if tuple(context.crop) != (*CROP_X, *CROP_Y):
            raise ValueError(
                f"perception 'height_band' counts over the crop {(*CROP_X, *CROP_Y)}, "
                f"got crop={context.crop!r}"
            )
        kw.setdefault("mount_height", context.sensor_height)
        kw.setdefault("max_count", context.max_points)
        return HeightBandPerception(**kw)

    def occupancy(context: PerceptionContext, **kw: Any) -> Perception:
        return OccupancyGrid(crop=context.crop, **kw)

    register_perception("height_band", height_band)
    register_perception("occupancy", occupancy)


_register_builtin()
