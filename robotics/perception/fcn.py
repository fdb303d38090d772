"""An FCN-8s-style segmentation network for bird's-eye LiDAR images, and its model files.

Architecture (Long et al. 2015, scaled down; thesis Fig. 3.6): four VGG-like blocks of two
3 × 3 convolutions (+ batch norm, ReLU) each followed by 2 × 2 max pooling, so the features sit
at 1/2, 1/4, 1/8 and 1/16 of the input; a convolutional "fc" head at 1/16; 1 × 1 **score
layers at 1/16, 1/8 and 1/4**; **transposed-convolution upsampling with skip sums**
(1/16 → 1/8, + score at 1/8, → 1/4, + score at 1/4, → 1/1). The output is one logit per pixel
(drivable or not). Inputs whose sides are not multiples of 16 (80 × 40 has a 40 px side) are
padded by replication and the output cropped back.

Model files (``torch.save`` of a plain dict, loaded with ``weights_only=True``)::

    {"format": "spikesim-fcn8s", "version": 1, "arch": {...}, "birdseye": {...},
     "state_dict": {...}, "train": {...}, "metrics": {...}}
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics._extras import needs_extra

with needs_extra(__name__):
    import torch
    from torch import nn
    from torch.nn import functional as F

from robotics.perception.birdseye import BirdsEyeConfig
from robotics.perception.errors import ModelFileError, ModelNotFoundError, PerceptionConfigError

__all__ = [
    "FORMAT",
    "MODEL_DIR",
    "VERSION",
    "FCN8s",
    "InferenceModel",
    "build_hint",
    "default_model_path",
    "load_model",
    "predict_probability",
    "save_model",
]

FORMAT = "spikesim-fcn8s"
VERSION = 1
#: Directory of the models that ship with the package.
MODEL_DIR = Path(__file__).resolve().parent / "models"
_STRIDE = 16


def default_model_path(pixel_size: float = 0.05) -> Path:
    """Path of the shipped model for a pixel size (``fcn8s_80x40.pt`` for 5 cm).

    The environment variable ``SPIKESIM_FCN_MODEL`` overrides it.
    """
    env = os.environ.get("SPIKESIM_FCN_MODEL")
    if env:
        return Path(env)
    h, w = BirdsEyeConfig(pixel_size=pixel_size).shape
    return MODEL_DIR / f"fcn8s_{h}x{w}.pt"


def build_hint(path: Path | str) -> str:
    """The command that builds a model file at ``path`` (for error messages)."""
    return (
        "Build it with `python -m robotics.perception build-model --out "
        f"{path}` (data set + training, a few minutes on 2 cores), or pass model_path= "
        "a trained file."
    )


def _block(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, padding=1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
        nn.Conv2d(c_out, c_out, 3, padding=1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
        nn.MaxPool2d(2),
    )


class FCN8s(nn.Module):
    """FCN-8s-style network: VGG-like encoder, score layers at 1/16, 1/8, 1/4, skip sums.

    Parameters
    ----------
    in_channels : int, default 2
        Input channels (height, has-a-return).
    widths : tuple of int, default (16, 32, 48, 64)
        Channels of the four conv blocks (outputs at 1/2, 1/4, 1/8, 1/16).
    head : int, default 128
        Channels of the convolutional "fc6/fc7" head at 1/16.
    dropout : float, default 0.1
        Dropout in the head during training.
    coords : bool, default True
        Append two constant coordinate planes (row: 0 far .. 1 near; column: -1 left .. 1
        right) to the input inside the network ("CoordConv"), so that it can tell the blind
        band in front of the robot from the rest of the image and extrapolate the lane into
        it. The input stays the two-channel bird's-eye image.

    Notes
    -----
    ``forward`` takes ``(B, C, H, W)`` float tensors and returns ``(B, 1, H, W)`` logits.
    """

    def __init__(
        self,
        in_channels: int = 2,
        widths: tuple[int, int, int, int] = (16, 32, 48, 64),
        head: int = 128,
        dropout: float = 0.1,
        coords: bool = True,
    ) -> None:
        super().__init__()
        if len(widths) != 4 or min(widths) < 1 or head < 1 or in_channels < 1:
            raise PerceptionConfigError(
                f"FCN8s needs 4 positive block widths, a positive head and in_channels; "
                f"got widths={widths!r}, head={head!r}, in_channels={in_channels!r}."
            )
        w1, w2, w3, w4 = (int(w) for w in widths)
        self.arch: dict[str, Any] = {
            "in_channels": int(in_channels),
            "widths": [w1, w2, w3, w4],
            "head": int(head),
            "dropout": float(dropout),
            "coords": bool(coords),
        }
        self.coords = bool(coords)
        self.block1 = _block(in_channels + (2 if coords else 0), w1)  # 1/2
        self.block2 = _block(w1, w2)  # 1/4
        self.block3 = _block(w2, w3)  # 1/8
        self.block4 = _block(w3, w4)  # 1/16
        self.fc = nn.Sequential(  # fc6/fc7 as convolutions
            nn.Conv2d(w4, head, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Dropout2d(dropout),
            nn.Conv2d(head, head, 1),
            nn.ReLU(inplace=True),
            nn.Dropout2d(dropout),
        )
        self.score16 = nn.Conv2d(head, 1, 1)
        self.score8 = nn.Conv2d(w3, 1, 1)
        self.score4 = nn.Conv2d(w2, 1, 1)
        self.up16to8 = nn.ConvTranspose2d(1, 1, 4, stride=2, padding=1, bias=False)
        self.up8to4 = nn.ConvTranspose2d(1, 1, 4, stride=2, padding=1, bias=False)
        self.up4to1 = nn.ConvTranspose2d(1, 1, 8, stride=4, padding=2, bias=False)
        for up in (self.up16to8, self.up8to4, self.up4to1):
            _bilinear_init(up)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Return per-pixel logits of shape ``(B, 1, H, W)``."""
        h, w = x.shape[-2:]
        if self.coords:
            b = x.shape[0]
            rows = torch.linspace(0.0, 1.0, h, dtype=x.dtype, device=x.device)
            cols = torch.linspace(-1.0, 1.0, w, dtype=x.dtype, device=x.device)
            grid = torch.stack(torch.meshgrid(rows, cols, indexing="ij"))
            x = torch.cat([x, grid.expand(b, 2, h, w)], dim=1)
        ph = (-h) % _STRIDE
        pw = (-w) % _STRIDE
        if ph or pw:
            x = F.pad(x, (pw // 2, pw - pw // 2, ph // 2, ph - ph // 2), mode="replicate")
        f4 = self.block2(self.block1(x))
        f8 = self.block3(f4)
        f16 = self.block4(f8)
        s = self.score16(self.fc(f16))
        s = self.up16to8(s) + self.score8(f8)
        s = self.up8to4(s) + self.score4(f4)
        s = self.up4to1(s)
        if ph or pw:
            s = s[..., ph // 2 : ph // 2 + h, pw // 2 : pw // 2 + w]
        return s

    def n_parameters(self) -> int:
        """Number of trainable parameters."""
        return sum(p.numel() for p in self.parameters() if p.requires_grad)


def _bilinear_init(layer: nn.ConvTranspose2d) -> None:
    """Initialise a 1-channel transposed convolution as bilinear upsampling (as FCN does)."""
    k = layer.kernel_size[0]
    factor = (k + 1) // 2
    centre = factor - 1 if k % 2 == 1 else factor - 0.5
    og = np.arange(k)
    filt = (1 - np.abs(og - centre) / factor)[:, None] * (1 - np.abs(og - centre) / factor)[None]
    with torch.no_grad():
        layer.weight.copy_(torch.from_numpy(filt.astype(np.float32))[None, None])


def save_model(
    path: Path | str,
    model: FCN8s,
    birdseye: BirdsEyeConfig,
    *,
    train: dict[str, Any] | None = None,
    metrics: dict[str, Any] | None = None,
) -> Path:
    """Write a model file (format ``spikesim-fcn8s`` version 1).

    Parameters
    ----------
    path : path-like
        Destination ``.pt`` file; parent directories are created.
    model : FCN8s
        The network (its weights are stored as float32 on the CPU).
    birdseye : BirdsEyeConfig
        Image geometry the network was trained on.
    train, metrics : dict, optional
        Training settings and measured metrics (plain Python values), kept for provenance.

    Returns
    -------
    Path
        The written path.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    blob = {
        "format": FORMAT,
        "version": VERSION,
        "arch": dict(model.arch),
        "birdseye": birdseye.to_dict(),
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "train": dict(train or {}),
        "metrics": dict(metrics or {}),
    }
    tmp = p.with_suffix(p.suffix + ".tmp")
    torch.save(blob, tmp)
    os.replace(tmp, p)
    return p


def load_model(path: Path | str | None = None) -> tuple[FCN8s, BirdsEyeConfig, dict[str, Any]]:
    """Load a model file written by :func:`save_model`.

    Parameters
    ----------
    path : path-like, optional
        Model file; default :func:`default_model_path` for 5 cm pixels.

    Returns
    -------
    model : FCN8s
        The network in eval mode on the CPU.
    birdseye : BirdsEyeConfig
        Its image geometry.
    info : dict
        The file's ``train`` and ``metrics`` entries and ``path``.

    Raises
    ------
    ModelNotFoundError
        When the file does not exist (the message gives the build command).
    ModelFileError
        When it is not a model file, has another format version, or its tensors do not fit
        the architecture it declares.
    """
    p = Path(path) if path is not None else default_model_path()
    if not p.is_file():
        raise ModelNotFoundError(f"FCN model file {p} does not exist. {build_hint(p)}")
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise ModelFileError(
            f"{p} is not a readable FCN model file ({type(exc).__name__}: {exc}). {build_hint(p)}"
        ) from exc
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        got = blob.get("format") if isinstance(blob, dict) else type(blob).__name__
        raise ModelFileError(
            f"{p} is not a {FORMAT!r} model file (format {got!r}). {build_hint(p)}"
        )
    if blob.get("version") != VERSION:
        raise ModelFileError(
            f"{p} has model-file version {blob.get('version')!r}; this code reads version "
            f"{VERSION}. {build_hint(p)}"
        )
    try:
        arch = blob["arch"]
        model = FCN8s(
            in_channels=int(arch["in_channels"]),
            widths=tuple(arch["widths"]),  # type: ignore[arg-type]
            head=int(arch["head"]),
            dropout=float(arch.get("dropout", 0.0)),
            coords=bool(arch.get("coords", False)),
        )
        birdseye = BirdsEyeConfig.from_dict(blob["birdseye"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{p} has a malformed header ({exc}). {build_hint(p)}") from exc
    try:
        model.load_state_dict(blob["state_dict"], strict=True)
    except (RuntimeError, KeyError) as exc:
        first = str(exc).strip().splitlines()
        detail = " ".join(line.strip() for line in first[:3])
        raise ModelFileError(
            f"{p}: weights do not fit the declared architecture {arch}: {detail}. {build_hint(p)}"
        ) from exc
    model.eval()
    info = {"train": blob.get("train", {}), "metrics": blob.get("metrics", {}), "path": str(p)}
    return model, birdseye, info


def predict_probability(model: FCN8s, images: NDArray[np.float32]) -> NDArray[np.float32]:
    """Drivable-area probability for one image ``(C, H, W)`` or a batch ``(B, C, H, W)``.

    Parameters
    ----------
    model : FCN8s
        Network in eval mode.
    images : ndarray of float32
        Bird's-eye images from :func:`robotics.perception.birdseye.birdseye_image`.

    Returns
    -------
    ndarray of float32
        ``(H, W)`` or ``(B, H, W)`` probabilities in ``[0, 1]``.
    """
    arr = np.asarray(images, dtype=np.float32)
    single = arr.ndim == 3
    x = torch.from_numpy(np.ascontiguousarray(arr[None] if single else arr))
    with torch.inference_mode():
        prob = torch.sigmoid(model(x))[:, 0].numpy()
    return prob[0] if single else prob


class InferenceModel:
    """A model frozen for fast one-image inference (TorchScript trace, freeze, optimise).

    ``torch.jit.optimize_for_inference`` folds each batch norm into its convolution and
    runs the convolutions in oneDNN's layout: on one core an 80 × 40 frame takes ~3.1 ms
    against ~4.6 ms eager. The logits agree with the eager model's to ~2e-5 (float32
    rounding), so a pixel whose probability lies within that of the threshold may flip.

    Parameters
    ----------
    model : FCN8s
        Network in eval mode.
    image_shape : tuple of int
        ``(C, H, W)`` of the images it will be called with (the trace fixes it).
    """

    def __init__(self, model: FCN8s, image_shape: tuple[int, int, int]) -> None:
        self.image_shape = tuple(int(n) for n in image_shape)
        example = torch.zeros((1, *self.image_shape), dtype=torch.float32)
        with warnings.catch_warnings():
            # the trace turns the padding arithmetic on the (fixed) shape into constants
            warnings.simplefilter("ignore", torch.jit.TracerWarning)
            # TorchScript is deprecated in recent torch but works in the pinned 2.13.0;
            # torch.compile needs a C++ toolchain and ~30 s per process
            warnings.filterwarnings("ignore", category=DeprecationWarning, module="torch.jit")
            with torch.no_grad():
                traced = torch.jit.trace(model.eval(), example)
                self._module = torch.jit.optimize_for_inference(torch.jit.freeze(traced))

    def __call__(self, image: NDArray[np.float32]) -> NDArray[np.float32]:
        """Drivable-area probability ``(H, W)`` of one image ``(C, H, W)``."""
        arr = np.asarray(image, dtype=np.float32)
        if arr.shape != self.image_shape:
            raise PerceptionConfigError(
                f"image shape {arr.shape} does not match the traced shape {self.image_shape}"
            )
        x = torch.from_numpy(np.ascontiguousarray(arr))[None]
        with torch.inference_mode():
            return torch.sigmoid(self._module(x))[0, 0].numpy()
