"""NEST's time representation: tics, steps and milliseconds.

NEST stores time as an integer number of tics (``tics_per_ms`` = 1000 by default, one tic is
1 µs). A duration in ms becomes tics by rounding to the nearest tic. Durations such as
``t_ref`` become steps by rounding *up*; synaptic delays are rounded to the *nearest* step with
halves going up; spike and device times must lie on the grid. Times reported in ms are
``tics * ms_per_tic`` (so step 137 reads 13.700000000000001 ms, as in NEST).
"""

from __future__ import annotations

import math

import numpy as np

from spikesim.errors import BadDelay, BadProperty
from spikesim.kernel.connections import MAX_INT16, is_constant

#: the longest delay a connection holds (its 16-bit delay column)
MAX_DELAY_STEPS = MAX_INT16

TICS_PER_MS_DEFAULT = 1000.0

#: Largest step count used for "never" (e.g. ``stop = inf``); fits an int64 with room to add.
STEPS_INF = np.int64(2**62)


class TimeGrid:
    """Conversions between ms, tics and steps for one resolution.

    Parameters
    ----------
    resolution_ms
        Simulation step h in ms; must be a positive whole number of tics.
    tics_per_ms
        Tics per millisecond (NEST default 1000).
    """

    def __init__(self, resolution_ms: float, tics_per_ms: float = TICS_PER_MS_DEFAULT) -> None:
        if not (math.isfinite(resolution_ms) and resolution_ms > 0):
            raise BadProperty(f"resolution must be a positive number of ms, got {resolution_ms}.")
        tics = math.floor(resolution_ms * tics_per_ms + 0.5)
        if tics < 1 or abs(tics - resolution_ms * tics_per_ms) > 1e-6 * max(1.0, tics):
            raise BadProperty(
                f"resolution {resolution_ms} ms is not a whole number of tics "
                f"(tics_per_ms = {tics_per_ms})."
            )
        self.tics_per_ms = float(tics_per_ms)
        self.ms_per_tic = 1.0 / self.tics_per_ms
        self.tics_per_step = int(tics)
        self.resolution = self.tics_per_step * self.ms_per_tic
        self.steps_per_ms = self.tics_per_ms / self.tics_per_step

    def ms_to_tics(self, ms: float) -> int:
        """Round a time in ms to the nearest tic."""
        return math.floor(ms * self.tics_per_ms + 0.5)

    def steps_to_ms(self, steps: int | np.ndarray) -> float | np.ndarray:
        """Return NEST's ms value of a step count (``tics * ms_per_tic``)."""
        return np.asarray(steps, dtype=np.int64) * self.tics_per_step * self.ms_per_tic \
            if isinstance(steps, np.ndarray) else steps * self.tics_per_step * self.ms_per_tic

    def delay_steps_to_ms(self, steps: int | np.ndarray) -> float | np.ndarray:
        """A delay in steps as NEST reports it: ``steps · (tics_per_step / tics_per_ms)``
        (``Time::delay_steps_to_ms``; 12 steps at h = 0.1 read 1.2000000000000002)."""
        ms_per_step = self.tics_per_step / self.tics_per_ms
        return np.asarray(steps, dtype=np.int64) * ms_per_step \
            if isinstance(steps, np.ndarray) else steps * ms_per_step

    def duration_steps(self, ms: float) -> int:
        """Convert a duration (``t_ref``-like) to steps, rounding up after tic rounding."""
        if math.isinf(ms):
            return int(STEPS_INF) if ms > 0 else -int(STEPS_INF)
        tics = self.ms_to_tics(ms)
        return -((-tics) // self.tics_per_step)

    def delay_steps(self, ms: float) -> int:
        """Convert a synaptic delay to steps: ``floor(ms·steps_per_ms + 0.5)``, as NEST's
        ``Time::delay_ms_to_steps`` (so 0.35 ms at h = 0.1 becomes 4 steps)."""
        return math.floor(ms * self.steps_per_ms + 0.5)

    def stamp_steps(self, ms: float) -> int:
        """NEST's ``Time::ms_stamp``: the first step at or after ``ms`` (tics truncated, then
        up to a whole step when ``steps·h`` is still below ``ms``)."""
        tics = int(ms * self.tics_per_ms)
        tics -= tics % self.tics_per_step
        # NEST's expression, operand for operand: 9.3 at h = 0.3 stays 9.3 only this way
        if tics * (1.0 / self.tics_per_step) * (self.tics_per_step / self.tics_per_ms) < ms:
            tics += self.tics_per_step
        return tics // self.tics_per_step

    def delay_steps_array(self, ms: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`delay_steps`."""
        arr = np.asarray(ms, dtype=np.float64)
        return np.floor(arr * self.steps_per_ms + 0.5).astype(np.int64)

    def check_delays(self, ms: np.ndarray) -> np.ndarray:
        """Convert delays to steps, raising :class:`BadDelay` for any below one step (a
        broadcast constant is converted once and stays broadcast)."""
        arr = np.asarray(ms, dtype=np.float64)
        if is_constant(arr):
            return np.broadcast_to(self.check_delays(arr[:1].copy()), arr.shape)
        if not np.all(np.isfinite(arr)):
            bad = arr[~np.isfinite(arr)][0]
            raise BadDelay(f"Delay {bad} ms is invalid: a delay must be a finite number of ms.")
        steps = self.delay_steps_array(arr)
        if steps.size and steps.min() < 1:
            bad = arr[np.argmin(steps)]
            raise BadDelay(
                f"Delay {bad} ms is invalid: Delay must be greater than or equal to resolution "
                f"({self.resolution} ms)."
            )
        if steps.size and steps.max() > MAX_DELAY_STEPS:
            bad = arr[np.argmax(steps)]
            raise BadDelay(
                f"Delay {bad} ms is too long: spikesim stores delays as 16-bit step counts, at "
                f"most {MAX_DELAY_STEPS} steps ({self.steps_to_ms(MAX_DELAY_STEPS)} ms at "
                f"resolution {self.resolution} ms)."
            )
        return steps

    def time_steps(self, ms: float) -> int:
        """Convert a point in time that must lie on the grid (within half a tic) to steps."""
        if math.isinf(ms):
            return int(STEPS_INF) if ms > 0 else -int(STEPS_INF)
        tics = self.ms_to_tics(ms)
        if tics % self.tics_per_step:
            raise BadProperty(
                f"Time point {ms} is not representable in current resolution "
                f"({self.resolution} ms)."
            )
        return tics // self.tics_per_step

    def is_on_grid(self, ms: float) -> bool:
        """True if ``ms`` lies on the step grid after rounding to the nearest tic."""
        return math.isinf(ms) or self.ms_to_tics(ms) % self.tics_per_step == 0

    def time_steps_array(self, ms: np.ndarray, name: str = "time") -> np.ndarray:
        """Vectorised :meth:`time_steps`; ±inf, and times too large for the tic counter
        (such as NEST's "never", the largest double), map to ±STEPS_INF."""
        ms = np.asarray(ms, dtype=np.float64)
        with np.errstate(over="ignore"):
            finite = np.abs(ms) * self.tics_per_ms < float(STEPS_INF)
        tics = np.floor(np.where(finite, ms, 0.0) * self.tics_per_ms + 0.5).astype(np.int64)
        off = finite & (tics % self.tics_per_step != 0)
        if np.any(off):
            raise BadProperty(
                f"{name} {ms[off][0]} ms is not representable in current resolution "
                f"({self.resolution} ms)."
            )
        steps = tics // self.tics_per_step
        return np.where(finite, steps, np.where(ms > 0, STEPS_INF, -STEPS_INF)).astype(np.int64)
