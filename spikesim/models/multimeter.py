"""Reimplements NEST 3.10 ``multimeter`` (and ``voltmeter``, its preset for ``V_m``).

Samples the ``record_from`` recordables of its targets at the multiples of ``interval``
(shifted by ``offset``), excluding t = 0; each sample is the state at the end of the step
ending at that time, kept if origin+start < t ≤ origin+stop. As in NEST the samples of a
min_delay slice are handed over at the start of the next slice, so after ``Simulate(T)`` the
samples of the last slice appear only in the next run. Connect it as the *source*:
``Connect(multimeter, neurons)``; one multimeter can be connected to a node only once.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel import kinds
from spikesim.models.spike_recorder import RECORDER_PARAMS, RecorderKind, check_recorder
from spikesim.params import Param, param


class Multimeter(RecorderKind):
    """Storage of ``multimeter``/``voltmeter`` nodes; samples live in the kernel's buffers."""

    nest_name = "multimeter"
    kind = kinds.MULTIMETER
    element_type = "recorder"
    params: ClassVar[dict[str, Param]] = {
        "record_from": param([], "", "Recordables to sample", kind="strs"),
        "interval": param(1.0, "ms", "Sampling interval", gt=0.0),
        "offset": param(0.0, "ms", "First sample time, then every interval (rounded up to the "
                                   "grid)", ge=0.0),
        **RECORDER_PARAMS,
    }
    unchecked_defaults = ("interval",)
    #: step at which the first run after the multimeter was connected began (-1: none yet)
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {"first_run_step": (np.int64, -1)}

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Recorder rules; a set interval is a multiple of the resolution and a set offset 0
        or at least one step (NEST's rules; the default interval of 1 ms is kept at any
        resolution and sampled every ceil(1 ms / h) steps); interval, offset and record_from
        are fixed once the multimeter is connected."""
        check_recorder(self, idx, new, model)
        h = self.grid.resolution
        for v in np.atleast_1d(new.get("interval", [])):
            if self.grid.ms_to_tics(float(v)) < self.grid.tics_per_step:
                raise BadProperty(f"{model}: interval ({v} ms) must be at least as long as the "
                                  f"resolution ({h} ms).")
            if not self.grid.is_on_grid(float(v)):
                raise BadProperty(f"{model}: interval ({v} ms) must be a multiple of the "
                                  f"resolution ({h} ms).")
        for v in np.atleast_1d(new.get("offset", [])):
            if v != 0 and self.grid.ms_to_tics(float(v)) < self.grid.tics_per_step:
                raise BadProperty(f"{model}: offset ({v} ms) must be 0 or at least as long as "
                                  f"the resolution ({h} ms).")
        fixed = [k for k in ("interval", "offset", "record_from") if k in new]
        if fixed and self.kernel is not None:
            for i in idx:
                if i < len(self.gids) and self.kernel.has_outgoing(int(self.gids[i])):
                    raise BadProperty(
                        f"{model}: {', '.join(fixed)} cannot be changed after the multimeter "
                        "has been connected."
                    )

    def sampling_steps(self, grid: Any) -> tuple[np.ndarray, np.ndarray]:
        """Interval and offset of every multimeter in steps, both rounded up to the grid
        (an off-grid offset moves to the next grid point, the default 1 ms interval is
        ceil(1 ms / h) steps, as in NEST)."""
        return tuple(np.array([grid.duration_steps(float(v)) for v in self.cols[key]],
                              dtype=np.int64) for key in ("interval", "offset"))

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Sampling interval, offset and window in steps."""
        from spikesim.models.device import window_steps

        t_min, t_max = window_steps(self, grid)
        interval, offset = self.sampling_steps(grid)
        init = self.cols["first_run_step"]
        return {
            "interval": interval,
            "offset": offset,
            # NEST's data logger starts after the first step of the first run: with an offset
            # it skips the sample due at that step's end
            "skip": np.where((offset != 0) & (init >= 0), init + 1, -1),
            "t_min": t_min,
            "t_max": t_max,
        }
