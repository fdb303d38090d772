"""Raster plots of spikes (PyNEST's ``nest.raster_plot``): ``from_device``, ``from_file``,
``from_data`` and ``extract_events``. matplotlib is imported when a plot is drawn."""

from __future__ import annotations

from typing import Any

import numpy as np

from spikesim._plot import pyplot, read_ascii
from spikesim.errors import BadParameter

__all__ = ["extract_events", "from_data", "from_device", "from_file", "from_file_numpy",
           "from_file_pandas"]


def extract_events(data: Any, time: tuple[float, float] | None = None,
                   sel: Any = None) -> np.ndarray:
    """Rows (sender, time in ms) of ``data`` within ``time = (t0, t1)`` and from the
    senders in ``sel`` (node ids or a NodeCollection)."""
    data = np.asarray(data, dtype=np.float64).reshape(-1, 2)
    keep = np.ones(len(data), bool)
    if time is not None:
        keep &= (data[:, 1] >= time[0]) & (data[:, 1] <= time[1])
    if sel is not None:
        ids = sel.tolist() if hasattr(sel, "tolist") else list(sel)
        keep &= np.isin(data[:, 0], ids)
    return data[keep]


def from_data(data: Any, sel: Any = None, **kwargs: Any) -> Any:
    """Raster plot of rows (sender, time in ms); keyword arguments as :func:`from_device`."""
    events = extract_events(data, sel=sel)
    if len(events) == 0:
        raise BadParameter("raster_plot: no events to plot.")
    return _plot(events[:, 1], events[:, 0], **kwargs)


def from_file(fname: Any, **kwargs: Any) -> Any:
    """Raster plot of one or several ASCII files of a spike_recorder (``sender time_ms``)."""
    return from_data(read_ascii(fname)[:, :2], **kwargs)


def from_file_numpy(fname: Any, **kwargs: Any) -> Any:
    """:func:`from_file` under PyNEST's name for reading the files with numpy."""
    return from_file(fname, **kwargs)


def from_file_pandas(fname: Any, **kwargs: Any) -> Any:
    """:func:`from_file`, reading the files with pandas (PyNEST's ``from_file_pandas``)."""
    import pandas

    names = [fname] if isinstance(fname, str) else list(fname)
    data = np.concatenate([pandas.read_table(f, header=2, skipinitialspace=True).to_numpy()
                           for f in names])
    return from_data(data[:, :2], **kwargs)


def from_device(detec: Any, **kwargs: Any) -> Any:
    """Raster plot of a spike_recorder's events (memory) or of its files (ascii).

    Keyword arguments: ``hist`` (a histogram below the raster), ``hist_binwidth`` (ms),
    ``title``, ``grayscale``, ``xlabel``. Returns the raster's axes.
    """
    if detec.get("model") != "spike_recorder":
        raise BadParameter("raster_plot.from_device needs a spike_recorder.")
    if detec.get("record_to") == "ascii":
        return from_file(detec.get("filenames"), **kwargs)
    events = detec.get("events")
    if len(events["times"]) == 0:
        raise BadParameter("No events recorded; nothing to plot.")
    return _plot(np.asarray(events["times"]), np.asarray(events["senders"]), **kwargs)


def _plot(times: np.ndarray, senders: np.ndarray, hist: bool = False,
          hist_binwidth: float = 5.0, title: str | None = None, grayscale: bool = False,
          xlabel: str | None = None, ax: Any = None, **kwargs: Any) -> Any:
    plt = pyplot()
    colour = "black" if grayscale else None
    if hist:
        fig = plt.figure()
        ax, axh = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
        bins = np.arange(times.min(), times.max() + hist_binwidth, hist_binwidth)
        axh.hist(times, bins=bins, color=colour or "tab:blue")
        axh.set_xlabel(xlabel or "time (ms)")
        axh.set_ylabel("count")
    elif ax is None:
        _, ax = plt.subplots()
    ax.plot(times, senders, ".", markersize=2, color=colour, **kwargs)
    ax.set_ylabel("neuron id")
    if not hist:
        ax.set_xlabel(xlabel or "time (ms)")
    ax.set_title(title or "raster plot")
    return ax
