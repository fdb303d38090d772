"""Perception for the lane-keeping study: LiDAR crop points → small ``float32`` state grid.

Four methods behind one interface (:class:`Perception`), selectable by name with
:func:`make_perception`: ``"height_band"``, ``"grid_gradient"``, ``"fcn_grid"`` and
``"fcn_laplacian"``, and the DQN's binarised occupancy grid, ``"occupancy"``. See
``robotics/perception/README.md`` for the data set, training and evaluation commands
(``python -m robotics.perception --help``).
"""

from robotics.perception.base import (
    CROP_X,
    CROP_Y,
    Perception,
    PerceptionResult,
    clean_points,
    count_grid,
    crop,
    pool_sum,
)
from robotics.perception.birdseye import BirdsEyeConfig, birdseye_image, pixel_centres
from robotics.perception.edges import extract_edges, grid_edges, laplacian_edges, pool_lower
from robotics.perception.errors import (
    ModelFileError,
    ModelNotFoundError,
    PerceptionConfigError,
    UnknownPerceptionError,
)
from robotics.perception.grid_gradient import GridGradientPerception
from robotics.perception.height_band import HeightBandPerception
from robotics.perception.occupancy import OccupancyGrid
from robotics.perception.registry import (
    PerceptionContext,
    PerceptionLike,
    make_perception,
    perception_names,
    register_perception,
)

__all__ = [
    "CROP_X",
    "CROP_Y",
    "BirdsEyeConfig",
    "GridGradientPerception",
    "HeightBandPerception",
    "ModelFileError",
    "ModelNotFoundError",
    "OccupancyGrid",
    "Perception",
    "PerceptionConfigError",
    "PerceptionContext",
    "PerceptionLike",
    "PerceptionResult",
    "UnknownPerceptionError",
    "birdseye_image",
    "clean_points",
    "count_grid",
    "crop",
    "extract_edges",
    "grid_edges",
    "laplacian_edges",
    "make_perception",
    "perception_names",
    "pixel_centres",
    "pool_lower",
    "pool_sum",
    "register_perception",
]


def __getattr__(name: str) -> object:
    # torch-dependent names load lazily so the numpy perceptions work without torch
    if name == "FCNPerception":
        from robotics.perception.fcn_perception import FCNPerception

        return FCNPerception
    if name in ("FCN8s", "load_model", "save_model", "default_model_path"):
        from robotics.perception import fcn

        return getattr(fcn, name)
    raise AttributeError(f"module 'robotics.perception' has no attribute {name!r}")
