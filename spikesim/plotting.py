"""NEST's plotting helpers ``raster_plot.from_device`` and ``voltage_trace.from_device``.

matplotlib is imported lazily; install it with ``pip install "spikesim[plot]"``.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from spikesim.errors import BadParameter, DependencyNotInstalled


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise DependencyNotInstalled(
            "matplotlib is not installed; run pip install \"spikesim[plot]\"."
        ) from exc
    return plt


def raster_from_device(detec: Any, hist: bool = False, hist_binwidth: float = 5.0,
                       title: str | None = None, ax: Any = None, **kwargs: Any) -> Any:
    """Raster plot (and optional histogram) of a spike_recorder's events; returns the axes."""
    if detec.get("model") != "spike_recorder":
        raise BadParameter("raster_plot.from_device needs a spike_recorder.")
    ev = detec.get("events")
    if len(ev["times"]) == 0:
        raise BadParameter("No events recorded; nothing to plot.")
    plt = _pyplot()
    if hist:
        _, (ax, axh) = plt.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
        t = np.asarray(ev["times"])
        bins = np.arange(t.min(), t.max() + hist_binwidth, hist_binwidth)
        axh.hist(t, bins=bins)
        axh.set_xlabel("time (ms)")
        axh.set_ylabel("count")
    elif ax is None:
        _, ax = plt.subplots()
    ax.plot(ev["times"], ev["senders"], ".", markersize=2, **kwargs)
    ax.set_ylabel("neuron id")
    if not hist:
        ax.set_xlabel("time (ms)")
    ax.set_title(title or "raster plot")
    return ax


def voltage_from_device(detec: Any, title: str | None = None, ax: Any = None,
                        **kwargs: Any) -> Any:
    """Membrane potential traces of a voltmeter/multimeter recording ``V_m``; returns axes."""
    ev = detec.get("events")
    if "V_m" not in ev:
        raise BadParameter("voltage_trace.from_device needs a device recording 'V_m'.")
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots()
    senders = np.asarray(ev["senders"])
    for s in np.unique(senders):
        sel = senders == s
        ax.plot(np.asarray(ev["times"])[sel], np.asarray(ev["V_m"])[sel], label=f"neuron {s}",
                **kwargs)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("membrane potential (mV)")
    ax.set_title(title or "membrane potential")
    return ax


raster_plot = SimpleNamespace(from_device=raster_from_device)
voltage_trace = SimpleNamespace(from_device=voltage_from_device)
