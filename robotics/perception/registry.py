"""Perceptions by name: ``make_perception("fcn_grid", state_shape=(8, 8))``.

Names registered here: ``"height_band"``, ``"grid_gradient"``, ``"fcn_grid"``,
``"fcn_laplacian"``. A name can be registered once; unknown names get a spelling hint.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from typing import Any

from robotics.perception.base import Perception
from robotics.perception.errors import PerceptionConfigError, UnknownPerceptionError

__all__ = ["make_perception", "perception_names", "register_perception"]

PerceptionFactory = Callable[..., Perception]
_REGISTRY: dict[str, PerceptionFactory] = {}


def register_perception(name: str, factory: PerceptionFactory) -> None:
    """Register a perception factory under ``name``.

    Parameters
    ----------
    name : str
        Registry key (lowercase letters, digits and ``_``).
    factory : callable
        Called with keyword arguments, returns a :class:`~robotics.perception.base.Perception`.

    Raises
    ------
    PerceptionConfigError
        When ``name`` is already registered or is not a valid identifier.
    """
    if not name.isidentifier() or name != name.lower():
        raise PerceptionConfigError(
            f"perception name must be a lowercase identifier, got {name!r}."
        )
    if name in _REGISTRY:
        raise PerceptionConfigError(f"perception {name!r} is already registered.")
    _REGISTRY[name] = factory


def perception_names() -> list[str]:
    """Sorted names of the registered perceptions."""
    return sorted(_REGISTRY)


def make_perception(name: str, **kwargs: Any) -> Perception:
    """Build a registered perception.

    Parameters
    ----------
    name : str
        One of :func:`perception_names`.
    **kwargs
        Passed to the factory (e.g. ``state_shape=(8, 8)``, ``model_path=...``).

    Returns
    -------
    Perception

    Raises
    ------
    UnknownPerceptionError
        For an unknown name, with the closest registered names.
    """
    try:
        factory = _REGISTRY[name]
    except KeyError:
        close = difflib.get_close_matches(str(name), _REGISTRY, n=2)
        hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        raise UnknownPerceptionError(
            f"{name!r} is not a known perception.{hint} Known: {', '.join(perception_names())}."
        ) from None
    return factory(**kwargs)


def _fcn_grid(**kwargs: Any) -> Perception:
    from robotics.perception.fcn_perception import FCNPerception

    return FCNPerception(edge_method="grid", **kwargs)


def _fcn_laplacian(**kwargs: Any) -> Perception:
    from robotics.perception.fcn_perception import FCNPerception

    return FCNPerception(edge_method="laplacian", **kwargs)


def _height_band(**kwargs: Any) -> Perception:
    from robotics.perception.height_band import HeightBandPerception

    return HeightBandPerception(**kwargs)


def _grid_gradient(**kwargs: Any) -> Perception:
    from robotics.perception.grid_gradient import GridGradientPerception

    return GridGradientPerception(**kwargs)


register_perception("height_band", _height_band)
register_perception("grid_gradient", _grid_gradient)
register_perception("fcn_grid", _fcn_grid)
register_perception("fcn_laplacian", _fcn_laplacian)
