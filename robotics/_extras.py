"""Import guard for the optional packages: a missing one names the extra that installs it.

The base install (``pip install spikesim``) has numpy, numba and scipy; the lane-keeping study
needs PyBullet and Gymnasium (the ``robotics`` extra), its FCN perceptions also torch
(``fcn``), its DQN baseline also stable-baselines3 (``dqn``), plots matplotlib (``plot``).
A module that needs one imports it inside :func:`needs_extra`::

    with needs_extra(__name__):
        import pybullet as p

and without PyBullet the import fails with ``ModuleNotFoundError: robotics.world.scene needs
pybullet, which is not installed: pip install "spikesim[robotics]"``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["EXTRA_OF", "TORCH_CPU", "needs_extra"]

EXTRA_OF = {
    "pybullet": "robotics",
    "gymnasium": "robotics",
    "torch": "fcn",
    "stable_baselines3": "dqn",
    "PIL": "robotics",
    "tqdm": "progress",
    "matplotlib": "plot",
    "ray": "ray",
}  # top-level module -> the extra of pyproject.toml that installs it
_HINT = "pip install"
TORCH_CPU = "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu"


@contextmanager
def needs_extra(user: str) -> Iterator[None]:
    """Turn a missing optional package into an error that names the extra to install.

    Parameters
    ----------
    user : str
        The importing module's name (``__name__``), quoted in the message.
    """
    try:
        yield
    except ModuleNotFoundError as exc:
        top = (exc.name or "").split(".")[0]
        if top not in EXTRA_OF or _HINT in str(exc):
            raise  # not an optional package, or already explained by a deeper import
        message = f'{user} needs {top}, which is not installed: {_HINT} "spikesim[{EXTRA_OF[top]}]"'
        if top == "torch":  # PyPI's default torch wheel is a multi-GB CUDA build
            message += f" (for the small CPU build of torch run first: {TORCH_CPU})"
        raise ModuleNotFoundError(message, name=exc.name) from exc
