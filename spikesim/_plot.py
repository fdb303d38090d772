"""What the plotting modules share: matplotlib's pyplot, imported when a plot is drawn."""

from __future__ import annotations

from typing import Any

from spikesim.errors import DependencyNotInstalled


def pyplot() -> Any:
    """``matplotlib.pyplot``, or an error naming the extra that installs it."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise DependencyNotInstalled(
            "matplotlib is not installed; run pip install \"spikesim[plot]\"."
        ) from exc
    return plt


def read_ascii(fname: Any) -> Any:
    """The rows of one or several ASCII recordings (NEST's format: ``#`` header lines and a
    line of column names, then whitespace-separated numbers), stacked; a recording without
    events gives no rows (as many columns as its line of names)."""
    import numpy as np

    names = [fname] if isinstance(fname, str) else list(fname)
    parts = []
    for name in names:
        with open(name) as fh:
            rows = [line.split() for line in fh
                    if line.strip() and not line.startswith("#")]
        numeric = [r for r in rows if _is_number(r[0])]
        width = max((len(r) for r in rows if not _is_number(r[0])), default=2)
        parts.append(np.array(numeric, dtype=np.float64).reshape(len(numeric), -1) if numeric
                     else np.zeros((0, width)))
    return np.vstack(parts) if parts else np.zeros((0, 2))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
