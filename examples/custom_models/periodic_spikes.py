"""``periodic_spike_generator``: a regular spike train; a spike generator written outside
spikesim, in one file.

The generator sends a spike at origin + ``first_spike`` and then every ``interval`` ms
(both on the time grid), each of multiplicity ``multiplicity``, while it is active
(origin + start < t ≤ origin + stop), to all its targets; a target gets the connection's
weight × multiplicity after the connection's delay, as from a ``spike_generator`` with the
same spike times. Changing the parameters during a simulation goes on from the last spike
sent.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.kernel.jit import nrt_free_inline
from spikesim.models.base import SpikeGeneratorKind
from spikesim.models.device import STIMULATOR_PARAMS, WINDOW_PARAMS, check_stimulator, window_steps
from spikesim.params import Param, param

PeriodicArrays = namedtuple("PeriodicArrays", ["gid", "t_min", "t_max", "cursor", "first_stamp",
                                               "period", "multiplicity"])


class PeriodicSpikeGenerator(SpikeGeneratorKind):
    """Storage and parameters of ``periodic_spike_generator`` nodes."""

    nest_name = "periodic_spike_generator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "first_spike": param(1.0, "ms", "Time of the first spike, relative to origin", gt=0.0),
        "interval": param(10.0, "ms", "Time between two spikes", gt=0.0),
        "multiplicity": param(1, "", "Multiplicity of every spike", kind="int", ge=1),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }
    #: the stamp of the last spike sent (0: none yet)
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {"cursor": (np.int64, 0)}

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Window rule (start ≤ stop); first_spike and interval on the time grid."""
        check_stimulator(self, idx, new, model)
        for key in ("first_spike", "interval"):
            for ms in np.broadcast_to(self.current(idx, key, new), idx.shape):
                self.grid.time_steps(float(ms))  # raises BadProperty off the grid

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Activity window, stamp of the first spike and period, in steps."""
        t_min, t_max = window_steps(self, grid)
        c = self.cols
        first = [grid.time_steps(float(o)) + grid.time_steps(float(t))
                 for o, t in zip(c["origin"], c["first_spike"], strict=True)]
        period = [grid.time_steps(float(t)) for t in c["interval"]]
        return {"t_min": t_min, "t_max": t_max, "first_stamp": np.array(first, np.int64),
                "period": np.array(period, np.int64)}

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> PeriodicArrays:
        """Node ids, window, cursor, first stamp, period and multiplicity."""
        return PeriodicArrays(self.gids, derived["t_min"], derived["t_max"], self.cols["cursor"],
                              derived["first_stamp"], derived["period"],
                              self.cols["multiplicity"])


@nrt_free_inline
def next_spike(a: Any, g: int, cursor: int, first: int,
               last: int) -> tuple[int, int, int, float]:
    """The first spike of the train after both ``first`` and the last spike sent
    (``cursor``), if its stamp is at most ``last``."""
    after = max(first, cursor)
    s0 = a.first_stamp[g]
    p = a.period[g]
    stamp = s0 if after < s0 else s0 + ((after - s0) // p + 1) * p
    if stamp > last:
        return cursor, 0, 0, 0.0
    return stamp, stamp, a.multiplicity[g], 1.0
