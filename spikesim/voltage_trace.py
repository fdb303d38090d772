"""Membrane potential traces (PyNEST's ``nest.voltage_trace``): ``from_device`` and
``from_file``. matplotlib is imported when a plot is drawn."""

from __future__ import annotations

from typing import Any

import numpy as np

from spikesim._plot import pyplot, read_ascii
from spikesim.errors import BadParameter

__all__ = ["from_device", "from_file"]


def from_device(detec: Any, neurons: Any = None, title: str | None = None,
                grayscale: bool = False, timeunit: str = "ms", ax: Any = None,
                **kwargs: Any) -> Any:
    """One V_m trace per recorded neuron of a voltmeter or multimeter (``neurons``: only
    those ids); ``timeunit`` ``"ms"`` or ``"s"``. Returns the axes."""
    events = detec.get("events")
    if "V_m" not in events:
        raise BadParameter("voltage_trace.from_device needs a device recording 'V_m'.")
    data = np.column_stack([events["senders"], events["times"], events["V_m"]])
    return _plot(data, neurons, title, grayscale, timeunit, ax, **kwargs)


def from_file(fname: Any, title: str | None = None, grayscale: bool = False,
              **kwargs: Any) -> Any:
    """Traces from ASCII files of a voltmeter (columns ``sender time_ms V_m``)."""
    data = read_ascii(fname)
    if data.shape[1] < 3:
        raise BadParameter("voltage_trace.from_file needs the columns sender, time and V_m.")
    return _plot(data[:, :3], None, title, grayscale, "ms", None, **kwargs)


def _plot(data: np.ndarray, neurons: Any, title: str | None, grayscale: bool,
          timeunit: str, ax: Any, **kwargs: Any) -> Any:
    if timeunit not in ("ms", "s"):
        raise BadParameter(f"voltage_trace: timeunit must be 'ms' or 's', got {timeunit!r}.")
    plt = pyplot()
    if ax is None:
        _, ax = plt.subplots()
    senders = np.unique(data[:, 0]).astype(int)
    if neurons is not None:
        wanted = neurons.tolist() if hasattr(neurons, "tolist") else list(neurons)
        senders = [s for s in senders if s in wanted]
    scale = 1e-3 if timeunit == "s" else 1.0
    for s in senders:
        sel = data[:, 0] == s
        ax.plot(data[sel, 1] * scale, data[sel, 2], label=f"neuron {s}",
                color="black" if grayscale else None, **kwargs)
    ax.set_xlabel(f"time ({timeunit})")
    ax.set_ylabel("membrane potential (mV)")
    ax.set_title(title or "membrane potential")
    return ax
