"""The one registry of perceptions: a name → a factory that builds the perception.

A perception is any object with

* ``state_shape``: ``tuple[int, ...]``, the shape of the state it returns;
* ``__call__(points: ndarray (N, 3) float32) -> ndarray float32`` of that shape, where the
  points are sensor-frame crop points (m; x forward in [0, 4], y left in [-1, 1], z up);
* optionally ``state_low`` / ``state_high`` (floats or arrays; default 0 and ``+inf``)
  bounding the state for the observation space.

The package's own perceptions derive from :class:`robotics.perception.base.Perception`; the
envs accept any object with the two members above.

A factory is called as ``factory(context, **kwargs)``: ``context`` is a
:class:`PerceptionContext` (what the env knows about its sensor), ``kwargs`` are the user's
``perception_kwargs``::

    from robotics.perception import register_perception

    def make_my_perception(context, *, cells=(8, 8)):
        return MyPerception(context.sensor_height, cells)

    register_perception("my_perception", make_my_perception)
    env = gymnasium.make("spikesim/LaneKeepingSNN-v0", perception="my_perception",
                         perception_kwargs={"cells": (4, 4)})

Names registered here: ``"height_band"``, ``"grid_gradient"``, ``"fcn_grid"``,
``"fcn_laplacian"`` (the SNN states) and ``"occupancy"`` (the DQN's binarised count grid). The
built-in factories pass the context's sensor height as ``mount_height``, so a low mount sees
the same bands above the ground; the height band also gets the rays of a scan as its count
bound.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from robotics.perception.base import CROP_X, CROP_Y
from robotics.perception.errors import PerceptionConfigError, UnknownPerceptionError

__all__ = [
    "PerceptionContext",
    "PerceptionLike",
    "make_perception",
    "perception_names",
    "register_perception",
]


@runtime_checkable
class PerceptionLike(Protocol):
    """What the envs need from a perception (see the module docstring)."""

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
    crop: tuple[float, float, float, float] = (*CROP_X, *CROP_Y)
    max_points: int = 28_800
    curb_height: float = 0.06
    scenario: str = "scenario1"
    vertical_fov: float = 15.0


PerceptionFactory = Callable[..., PerceptionLike]
_REGISTRY: dict[str, PerceptionFactory] = {}


def register_perception(name: str, factory: PerceptionFactory) -> None:
    """Register ``factory(context, **kwargs) -> perception`` under ``name``.

    Parameters
    ----------
    name : str
        Registry key (a lowercase identifier).
    factory : callable
        Called with a :class:`PerceptionContext` and keyword arguments.

    Raises
    ------
    PerceptionConfigError
        When ``name`` is taken (registries refuse duplicates), is not a lowercase
        identifier, or ``factory`` is not callable.
    """
    if not isinstance(name, str) or not name.isidentifier() or name != name.lower():
        raise PerceptionConfigError(
            f"perception name must be a lowercase identifier, got {name!r}."
        )
    if name in _REGISTRY:
        raise PerceptionConfigError(f"perception {name!r} is already registered.")
    if not callable(factory):
        raise PerceptionConfigError(
            f"the factory for perception {name!r} must be callable, got {type(factory).__name__}."
        )
    _REGISTRY[name] = factory


def perception_names() -> list[str]:
    """Sorted names of the registered perceptions."""
    return sorted(_REGISTRY)


def make_perception(
    spec: str | PerceptionLike, context: PerceptionContext | None = None, **kwargs: Any
) -> PerceptionLike:
    """Build a registered perception by name, or check and pass an object through.

    Parameters
    ----------
    spec : str or perception
        One of :func:`perception_names`, or an object with ``state_shape`` and ``__call__``.
    context : PerceptionContext, optional
        What the sensor looks like; default: the 0.30 m top mount at ±15°.
    **kwargs
        Passed to the factory (e.g. ``state_shape=(8, 8)``, ``model_path=...``); only with
        a name.

    Raises
    ------
    UnknownPerceptionError
        For an unknown name, with the closest registered names.
    TypeError
        For keyword arguments given with an object, or an object without ``state_shape``
        (a tuple of positive ints) or ``__call__``.
    """
    context = context or PerceptionContext()
    if isinstance(spec, str):
        try:
            factory = _REGISTRY[spec]
        except KeyError:
            close = difflib.get_close_matches(spec, _REGISTRY, n=2)
            hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            raise UnknownPerceptionError(
                f"{spec!r} is not a known perception.{hint} "
                f"Known: {', '.join(perception_names())}."
            ) from None
        obj = factory(context, **kwargs)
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


def _check_standard_crop(name: str, context: PerceptionContext) -> None:
    if tuple(context.crop) != (*CROP_X, *CROP_Y):
        raise PerceptionConfigError(
            f"perception {name!r} works on the crop {(*CROP_X, *CROP_Y)}, "
            f"got crop={context.crop!r}."
        )


def _height_band(context: PerceptionContext, **kwargs: Any) -> PerceptionLike:
    from robotics.perception.height_band import HeightBandPerception

    _check_standard_crop("height_band", context)
    kwargs.setdefault("mount_height", context.sensor_height)
    kwargs.setdefault("max_count", context.max_points)
    return HeightBandPerception(**kwargs)


def _grid_gradient(context: PerceptionContext, **kwargs: Any) -> PerceptionLike:
    from robotics.perception.grid_gradient import GridGradientPerception

    _check_standard_crop("grid_gradient", context)
    kwargs.setdefault("mount_height", context.sensor_height)
    return GridGradientPerception(**kwargs)


def _fcn(edge_method: str) -> PerceptionFactory:
    def factory(context: PerceptionContext, **kwargs: Any) -> PerceptionLike:
        from robotics.perception.fcn_perception import FCNPerception

        _check_standard_crop(f"fcn_{edge_method}", context)
        kwargs.setdefault("mount_height", context.sensor_height)
        return FCNPerception(edge_method=edge_method, **kwargs)

    return factory


def _occupancy(context: PerceptionContext, **kwargs: Any) -> PerceptionLike:
    from robotics.perception.occupancy import OccupancyGrid

    kwargs.setdefault("mount_height", context.sensor_height)
    return OccupancyGrid(crop=context.crop, **kwargs)


register_perception("height_band", _height_band)
register_perception("grid_gradient", _grid_gradient)
register_perception("fcn_grid", _fcn("grid"))
register_perception("fcn_laplacian", _fcn("laplacian"))
register_perception("occupancy", _occupancy)
