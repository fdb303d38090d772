"""NEST's verbosity levels (``nest.verbosity``, ``set_verbosity``); spikesim prints little."""

from __future__ import annotations

import enum
from typing import Any

from spikesim.errors import BadParameter


class VerbosityLevel(enum.IntEnum):
    """PyNEST 3.10 verbosity levels."""

    ALL = 0
    DEBUG = 5
    STATUS = 7
    INFO = 10
    PROGRESS = 15
    DEPRECATED = 18
    WARNING = 20
    ERROR = 30
    FATAL = 40
    QUIET = 100


_level = [VerbosityLevel.INFO]


def set_verbosity(level: Any) -> None:
    """Accept a VerbosityLevel, an int or a name such as ``"M_ERROR"``."""
    if isinstance(level, str):
        name = level.removeprefix("M_")
        if name not in VerbosityLevel.__members__:
            raise BadParameter(
                f"unknown verbosity '{level}'; use one of "
                f"{', '.join('M_' + m for m in VerbosityLevel.__members__)}."
            )
        _level[0] = VerbosityLevel[name]
        return
    try:
        _level[0] = VerbosityLevel(int(level))
    except ValueError:
        raise BadParameter(f"unknown verbosity level {level!r}.") from None


def get_verbosity() -> VerbosityLevel:
    """Current verbosity level."""
    return _level[0]
