"""Exit status of the command lines: a user's mistake is one ``error:`` line, not a traceback."""

from __future__ import annotations

import sys
from collections.abc import Callable

from robotics._extras import EXTRA_OF

__all__ = ["exit_status"]


def exit_status(command: Callable[[], int]) -> int:
    """Run ``command`` and return its status.

    A bad value, a missing or already existing file, or a missing optional package (whose
    message names the extra to install) is printed as ``error: ...`` on stderr and gives
    status 2; any other exception propagates.
    """
    try:
        return command()
    except (ValueError, FileNotFoundError, FileExistsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        if exc.name is None or exc.name.split(".")[0] not in EXTRA_OF:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
