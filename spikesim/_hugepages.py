"""Building a network without transparent huge pages.

numpy advises Linux to back every array of 4 MiB or more with transparent huge pages
(``madvise(MADV_HUGEPAGE)``). Where the first touch of a fresh huge page is slow, as on the
virtual machines spikesim is measured on (docs/engine.md, "Storage and compiled code"), that
costs more than the pages save: Brunel's network at N = 12 500 took 1.1-2.2 s to connect
instead of 0.6 s and its first ``Prepare`` 0.6-2.8 s instead of 0.5-0.7 s, while the
simulation loop, which reads the connection tables in order, ran as fast without them. So
``Connect``, the merge of the connection tables in ``Prepare`` and loading a snapshot allocate
with numpy's advice switched off and give the caller's setting back afterwards (the buffers
that the loop reads at random, made later in ``Prepare``, keep numpy's own setting, as does
everything else).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

try:
    from numpy._core import multiarray
except ImportError:  # numpy 1.x
    from numpy.core import multiarray  # type: ignore[no-redef]

#: numpy's switch (returns the previous setting); None where numpy has none
_set_advice: Callable[[bool], bool] | None = getattr(multiarray, "_set_madvise_hugepage", None)

F = TypeVar("F", bound=Callable[..., Any])


@contextmanager
def small_pages() -> Iterator[None]:
    """Within the block, numpy allocates without asking for transparent huge pages."""
    if _set_advice is None:
        yield
        return
    before = _set_advice(False)
    try:
        yield
    finally:
        _set_advice(before)


def with_small_pages(func: F) -> F:
    """``func`` runs inside :func:`small_pages`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with small_pages():
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
