"""Point Numba's on-disk cache at a folder keyed by a hash of spikesim's sources.

Numba's cache checks only the file of the cached function, not the files of the functions it
calls, so an edit to a model kernel could leave a stale compiled run loop. Keying the cache
folder by the content of every ``.py`` file of the package makes any edit start a fresh
cache. A user-set ``NUMBA_CACHE_DIR`` is respected.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path


@functools.cache
def package_digest() -> str:
    """SHA-1 of the paths and contents of every ``.py`` file of the package."""
    package = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def configure() -> None:
    """Set ``numba.config.CACHE_DIR`` unless the user chose one."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spikesim" / "numba"
    numba.config.CACHE_DIR = str(base / package_digest()[:16])
