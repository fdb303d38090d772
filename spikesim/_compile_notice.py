"""Say once, when it starts, that Numba is compiling spikesim's kernels.

The first run on a machine compiles the simulation loop (about 15 s for one neuron model and
devices, more with plastic synapses: the loop is assembled from the models a network uses);
later runs load it from Numba's on-disk cache in well under a second. So that a first run is
not a silent wait, a listener on Numba's ``numba:compile`` event (Numba triggers it only for a real
compilation, never for a load from the cache) prints one line to stderr when the first
kernel of spikesim starts compiling, or at import already when the cache folder of this
version of spikesim holds no compiled kernel at all (a first run: the notice then comes
before the half second that building the kernel's typed containers takes).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from numba.core import event

__all__ = ["NOTICE", "announce_if_cold", "compilations", "install"]

NOTICE = (
    "[spikesim] compiling the Numba kernels for this machine (about 15-60 s, once per set of "
    "models; later runs load them from the cache)"
)


class _Notice(event.Listener):
    """Print :data:`NOTICE` when the first spikesim kernel starts compiling; count them."""

    def __init__(self) -> None:
        self.shown = False
        self.registered = False
        self.count = 0

    def on_start(self, ev: event.Event) -> None:
        dispatcher: Any = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if not module.startswith("spikesim."):
            return
        self.count += 1
        self.show()

    def show(self) -> None:
        """Print :data:`NOTICE`, once per process."""
        if not self.shown:
            self.shown = True
            print(NOTICE, file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        """Nothing to do when a compilation ends."""


_listener = _Notice()


def install() -> None:
    """Register the listener with Numba (idempotent)."""
    if not _listener.registered:
        event.register("numba:compile", _listener)
        _listener.registered = True


def announce_if_cold(cache_dir: str | Path) -> None:
    """Print the notice now if ``cache_dir`` holds no compiled kernel (a first run)."""
    folder = Path(cache_dir)
    if not _listener.shown and not (folder.is_dir() and any(folder.rglob("*.nbi"))):
        _listener.show()


def compilations() -> int:
    """Kernels of spikesim that Numba compiled in this process (0: all came from the cache)."""
    return _listener.count
