"""FCN perceptions: bird's-eye image → FCN mask → Grid or Laplacian edges → pooled state.

Registered as ``"fcn_grid"`` and ``"fcn_laplacian"`` (thesis §3.1.2 c, "FCN Grid" and
"FCN OpenCV"). Only the lower half of the edge image (the first 2 m in front of the robot)
feeds the state, as in the thesis.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from robotics._extras import needs_extra
from robotics.perception.base import (
    REFERENCE_MOUNT_HEIGHT,
    Perception,
    PerceptionResult,
    check_mount_height,
    validate_state_shape,
)
from robotics.perception.birdseye import birdseye_image
from robotics.perception.edges import EDGE_METHODS, extract_edges, pool_lower
from robotics.perception.errors import PerceptionConfigError

__all__ = ["FCNPerception"]


class FCNPerception(Perception):
    """Segment the drivable area with an FCN and pool its edges into the state.

    Parameters
    ----------
    edge_method : {"grid", "laplacian"}, default "grid"
        Edge extraction on the predicted mask.
    state_shape : tuple of int, default (8, 8)
        ``(rows, cols)`` of the state, each side 4..8 cells.
    model_path : path-like, optional
        Model file (default: the shipped model for 5 cm pixels, see
        :func:`robotics.perception.fcn.default_model_path`).
    mask_threshold : float, default 0.5
        Probability above which a pixel counts as drivable.
    lower_fraction : float, default 0.5
        Share of the image rows, from the robot outwards, that feed the state.
    laplacian_sigma : float, default 1.0
        Blur of the Laplacian method (pixels).
    laplacian_threshold : float, default 0.15
        Threshold of the Laplacian method.
    mount_height : float, default 0.30
        LiDAR height above the ground (m); the image's height band is shifted with it.
    num_threads : int or None, default 1
        Torch threads for inference (process-wide, see Notes).
    optimize : bool, default True
        Run a frozen, optimised trace of the network
        (:class:`~robotics.perception.fcn.InferenceModel`, ~1.5 ms a frame faster) instead
        of the eager model.

    Raises
    ------
    ModelNotFoundError
        When the model file is missing (the message says how to build it).
    ModelFileError
        When the model file has the wrong format, version or shapes.

    Notes
    -----
    Inference runs on the CPU. ``num_threads`` (default 1) sets torch's thread count for the
    whole process (``torch.set_num_threads``; None leaves it alone): torch's default made one
    frame 75–280 ms instead of 11 ms on a shared 2-core machine. The whole
    chain with the 80 × 40 model takes about 3–4 ms per frame on one core, most of it in the
    network (``benchmarks/bench_perception.py``).
    """

    name = "fcn_grid"

    def __init__(
        self,
        edge_method: Literal["grid", "laplacian"] = "grid",
        state_shape: tuple[int, int] = (8, 8),
        model_path: Path | str | None = None,
        mask_threshold: float = 0.5,
        lower_fraction: float = 0.5,
        laplacian_sigma: float = 1.0,
        laplacian_threshold: float = 0.15,
        mount_height: float = REFERENCE_MOUNT_HEIGHT,
        num_threads: int | None = 1,
        optimize: bool = True,
    ) -> None:
        with needs_extra(__name__):
            import torch

        from robotics.perception.fcn import InferenceModel, load_model, predict_probability

        if num_threads is not None:
            if int(num_threads) != num_threads or num_threads < 1:
                raise PerceptionConfigError(
                    f"num_threads must be a positive integer or None, got {num_threads!r}."
                )
            torch.set_num_threads(int(num_threads))

        if edge_method not in EDGE_METHODS:
            raise PerceptionConfigError(
                f"edge_method must be one of {EDGE_METHODS}, got {edge_method!r}."
            )
        if not (0.0 < float(mask_threshold) < 1.0):
            raise PerceptionConfigError(
                f"mask_threshold must be in (0, 1), got {mask_threshold!r}."
            )
        if not (0.0 < float(lower_fraction) <= 1.0):
            raise PerceptionConfigError(
                f"lower_fraction must be in (0, 1], got {lower_fraction!r}."
            )
        self.edge_method = edge_method
        self.name = f"fcn_{edge_method}"  # type: ignore[misc]
        self.state_shape = validate_state_shape(state_shape)
        self.mask_threshold = float(mask_threshold)
        self.lower_fraction = float(lower_fraction)
        self.laplacian_sigma = float(laplacian_sigma)
        self.laplacian_threshold = float(laplacian_threshold)
        self.mount_height = check_mount_height(mount_height)
        self.model, self.birdseye, self.model_info = load_model(model_path)
        self.optimize = bool(optimize)
        if self.optimize:
            channels = int(self.model.arch["in_channels"])
            self._predict = InferenceModel(self.model, (channels, *self.birdseye.shape))
        else:
            self._predict = lambda image: predict_probability(self.model, image)

    @property
    def state_high(self) -> float:
        """Largest possible cell value: the number of image pixels a state cell covers."""
        h, w = self.birdseye.shape
        rows = max(1, round(h * self.lower_fraction))
        return (rows / self.state_shape[0]) * (w / self.state_shape[1])

    def process(self, points: ArrayLike) -> PerceptionResult:
        """Run the whole chain on one point cloud.

        Returns
        -------
        PerceptionResult
            ``images``: ``"birdseye"`` (2, H, W), ``"probability"`` and ``"mask"`` (H, W),
            ``"edges"`` (H, W, 0/1). With no point in the crop the network is not run: the
            mask, the edges and the state are all zero (no evidence of a lane).
        """
        pts = self._prepare(points)
        image = birdseye_image(pts, self.birdseye)
        h, w = self.birdseye.shape
        prob = np.zeros((h, w), dtype=np.float32) if len(pts) == 0 else self._predict(image)
        mask = (prob > self.mask_threshold).astype(np.float32)
        edges = extract_edges(
            mask,
            self.edge_method,
            sigma=self.laplacian_sigma,
            threshold=self.laplacian_threshold,
        )
        state = pool_lower(edges, self.state_shape, self.lower_fraction)
        return PerceptionResult(
            state=state,
            points=pts,
            images={"birdseye": image, "probability": prob, "mask": mask, "edges": edges},
        )

    def __repr__(self) -> str:
        return (
            f"FCNPerception(edge_method={self.edge_method!r}, state_shape={self.state_shape}, "
            f"model={self.model_info.get('path')!r})"
        )
