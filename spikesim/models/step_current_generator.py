"""Reimplements NEST 3.10 ``step_current_generator``: a piecewise constant current.

The current is ``amplitude_values[i]`` from ``amplitude_times[i]`` (ms, absolute: not shifted by
``origin``) on, 0 before the first change. As in NEST the change to value i is made during
the update step that ends at amplitude_times[i], the current is sent (and ``I`` recorded) only
while the device is active (t_min < k+2 ≤ t_max for update step k, as ``dc_generator``), and
the connection weight multiplies it. Times must be > 0 and strictly increasing on the time
grid; ``allow_offgrid_times`` moves an off-grid time to the end of its step.

Setting the lists during a simulation behaves as NEST's generator does: changes at or before
the current time are never applied (the generator skips them), and until the first new change
the current keeps the value it had. A generator keeps that state as two numbers set when its
lists are set (``skip``: the step then; ``carried``: its current then), so the current of a
step is a function of the parameters and the step, and split runs stay bit-identical.
Recordable: ``I`` (pA).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel.jit import nrt_free_inline
from spikesim.models.base import CurrentGeneratorKind
from spikesim.models.device import (
    STIMULATOR_PARAMS,
    WINDOW_PARAMS,
    check_stimulator,
    grid_steps,
    window_steps,
)
from spikesim.params import Param, param

StepCurrentArrays = namedtuple("StepCurrentArrays", ["gid", "t_min", "t_max", "ptr", "stamps",
                                                     "values", "skip", "carried"])


class StepCurrentGenerator(CurrentGeneratorKind):
    """Storage of ``step_current_generator`` nodes (change times kept as integer stamps)."""

    nest_name = "step_current_generator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "amplitude_times": param([], "ms", "Times of the changes (absolute)", kind="floats"),
        "amplitude_values": param([], "pA", "Current from each change on", kind="floats"),
        "allow_offgrid_times": param(False, "", "Round off-grid times up to the grid",
                                     kind="bool"),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }
    #: changes at or before step ``skip`` are never applied; ``carried``: the current until
    #: the first change after it (pA)
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {"skip": (np.int64, 0),
                                                      "carried": (np.float64, 0.0)}
    recordables = ("I",)
    stamp_lists = ("amplitude_stamps",)

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """NEST's rules for the lists; convert the times to stamps and note what a change of
        the lists keeps (``skip``, ``carried``)."""
        check_stimulator(self, idx, new, model)
        times_changed = "amplitude_times" in new
        if times_changed != ("amplitude_values" in new):
            raise BadProperty(f"{model}: Amplitude times and values must be reset together.")
        if "allow_offgrid_times" in new and not times_changed and any(
                len(self.lists["amplitude_stamps"][i]) for i in idx):
            raise BadProperty(f"{model}: allow_offgrid_times can only be changed before "
                              "amplitude_times have been set, or together with "
                              "amplitude_times and amplitude_values.")
        if not times_changed:
            return
        offgrid = np.broadcast_to(self.current(idx, "allow_offgrid_times", new), idx.shape)
        stamps = []
        for j in range(len(idx)):
            times = np.asarray(new["amplitude_times"][j], np.float64)
            n_values = len(new["amplitude_values"][j])
            if len(times) != n_values:
                raise BadProperty(f"{model}: Amplitude times and values have to be the same "
                                  f"size ({len(times)} and {n_values}).")
            stamps.append(self._to_stamps(times, bool(offgrid[j]), model))
        new["carried"] = np.array([self._current_at(i, self.now_step - 1) for i in idx])
        new["skip"] = np.full(len(idx), self.now_step, np.int64)
        new["amplitude_stamps"] = stamps

    def _to_stamps(self, times: np.ndarray, offgrid: bool, model: str) -> np.ndarray:
        """Stamps of change times: > 0, on the grid (or rounded up with
        ``allow_offgrid_times``), strictly increasing."""
        grid = self.grid
        out = np.empty(len(times), np.int64)
        for k, t in enumerate(times):
            if not math.isfinite(t) or t <= 0.0:
                raise BadProperty(f"{model}: Amplitude can only be changed at strictly "
                                  f"positive times (t > 0), got {t}.")
            out[k] = grid_steps(grid, t, offgrid, model)
            if k and out[k] <= out[k - 1]:
                raise BadProperty(f"{model}: amplitude times must be at strictly increasing "
                                  f"time steps, got {times[k - 1]} then {t}.")
        return out

    def _current_at(self, i: int, step: int) -> float:
        """The current of generator ``i`` during update step ``step`` under its present lists
        (whether or not it is active): the loop's own rule, run in Python on its arrays."""
        stamps = self.lists["amplitude_stamps"][i]
        one = StepCurrentArrays(None, None, None, np.array([0, len(stamps)]), stamps,
                                np.asarray(self.lists["amplitude_values"][i], np.float64),
                                self.cols["skip"][i:i + 1], self.cols["carried"][i:i + 1])
        return float(_amplitude.py_func(one, 0, step + 1))

    def read(self, idx: np.ndarray, key: str) -> Any:
        """``amplitude_times`` are reported from the stored stamps (NEST's ms values)."""
        if key == "amplitude_times":
            return [self.grid.steps_to_ms(self.lists["amplitude_stamps"][i]) for i in idx]
        return super().read(idx, key)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Window steps and the flattened change lists (generator g's changes are
        ``ptr[g] … ptr[g+1]-1``)."""
        t_min, t_max = window_steps(self, grid)
        stamps = self.lists["amplitude_stamps"]
        ptr = np.zeros(self.n + 1, np.int64)
        np.cumsum([len(s) for s in stamps], out=ptr[1:])
        flat = np.concatenate(stamps) if self.n else np.zeros(0, np.int64)
        values = np.concatenate([np.asarray(v, np.float64)
                                 for v in self.lists["amplitude_values"]]) \
            if self.n else np.zeros(0)
        return {"t_min": t_min, "t_max": t_max, "ptr": ptr, "stamps": flat.astype(np.int64),
                "values": values.astype(np.float64)}

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> StepCurrentArrays:
        """Node ids, window, change lists and the kept state of each generator."""
        return StepCurrentArrays(self.gids, derived["t_min"], derived["t_max"], derived["ptr"],
                                 derived["stamps"], derived["values"], self.cols["skip"],
                                 self.cols["carried"])


@nrt_free_inline
def _amplitude(a: Any, g: int, stamp: int) -> float:
    """The value of the latest change at or before ``stamp`` that was not skipped, else the
    carried current (binary search over the generator's changes)."""
    lo = a.ptr[g]
    hi = a.ptr[g + 1]
    while lo < hi:
        mid = (lo + hi) // 2
        if a.stamps[mid] <= stamp:
            lo = mid + 1
        else:
            hi = mid
    if lo == a.ptr[g] or a.stamps[lo - 1] <= a.skip[g]:
        return a.carried[g]
    return a.values[lo - 1]


@nrt_free_inline
def current(a: Any, g: int, step: int) -> float:
    """The current during update step ``step`` (changes up to its end, (step+1)·h)."""
    return _amplitude(a, g, step + 1)


@nrt_free_inline
def sample(a: Any, g: int, stamp: int, out: np.ndarray) -> bool:
    """``I`` at ``stamp``: the current of update step stamp−1 while active, else 0."""
    out[0] = _amplitude(a, g, stamp) if a.t_min[g] < stamp + 1 <= a.t_max[g] else 0.0
    return True


MODEL = StepCurrentGenerator
