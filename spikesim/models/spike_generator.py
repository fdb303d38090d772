"""Reimplements NEST 3.10 ``spike_generator``: spikes at given times.

``spike_times`` (ms, relative to ``origin``) must be sorted non-decreasing and lie on the time
grid within half a tic (``allow_offgrid_times`` moves an off-grid time up to the end of its
step); 0.0 is refused unless ``shift_now_spikes`` is set, which moves a spike at the current
time one step later. A spike with stamp s is sent during step s−1, reaches the target at
s + delay, and is sent only if origin+start < s·h ≤ origin+stop. Spikes at or before the
current time are dropped. ``spike_weights`` (empty or one per spike) multiply the connection
weight; ``spike_multiplicities`` (empty or one per spike) give the event multiplicity.
Setting the spike lists or ``origin`` rewinds the generator to its first spike.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel.jit import nrt_free_inline
from spikesim.models.base import SpikeGeneratorKind
from spikesim.models.device import (
    STIMULATOR_PARAMS,
    WINDOW_PARAMS,
    check_stimulator,
    grid_steps,
    window_steps,
)
from spikesim.params import Param, param

_REWIND = ("spike_times", "spike_weights", "spike_multiplicities", "origin")

SpikeGeneratorArrays = namedtuple(
    "SpikeGeneratorArrays", ["gid", "t_min", "t_max", "cursor", "ptr", "stamps", "factors",
                             "mults"])


class SpikeGenerator(SpikeGeneratorKind):
    """Storage of ``spike_generator`` nodes (spike times kept as integer stamps)."""

    nest_name = "spike_generator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "spike_times": param([], "ms", "Spike times relative to origin", kind="floats"),
        "spike_weights": param([], "", "Weight factor per spike (empty: 1)", kind="floats"),
        "spike_multiplicities": param([], "", "Multiplicity per spike (empty: 1)", kind="ints"),
        "precise_times": param(False, "", "Off-grid spike offsets (not supported)", kind="bool"),
        "allow_offgrid_times": param(False, "", "Round off-grid times up to the grid", kind="bool"),
        "shift_now_spikes": param(False, "", "Move a spike at the current time one step later",
                                  kind="bool"),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }
    #: how far the loop has sent each generator's spikes (an index into its spike list)
    internal: ClassVar[dict[str, tuple[Any, Any]]] = {"position": (np.int64, 0)}
    stamp_lists = ("spike_stamps",)

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Validate the spike lists and convert ``spike_times`` to integer stamps."""
        check_stimulator(self, idx, new, model)
        precise = self.current(idx, "precise_times", new)
        offgrid = self.current(idx, "allow_offgrid_times", new)
        shift = self.current(idx, "shift_now_spikes", new)
        if np.any(precise & (offgrid | shift)):
            raise BadProperty(
                f"{model}: precise_times cannot be combined with allow_offgrid_times or "
                "shift_now_spikes."
            )
        if np.any(precise):
            raise BadProperty(
                f"{model}: precise_times=True is not supported by spikesim's grid-based models."
            )
        times = self.current(idx, "spike_times", new)
        weights = self.current(idx, "spike_weights", new)
        mults = self.current(idx, "spike_multiplicities", new)
        stamps = []
        for j in range(len(idx)):
            t = np.asarray(times[j], dtype=np.float64)
            for key, values in (("spike_weights", weights[j]),
                                ("spike_multiplicities", mults[j])):
                # as NEST: checked when set; lists kept from before a new spike_times are
                # used from their start, so they must not be shorter
                if key in new and len(values) not in (0, len(t)):
                    raise BadProperty(f"{model}: {key} must be empty or have one entry per "
                                      f"spike ({len(t)}), got {len(values)}.")
                if 0 < len(values) < len(t):
                    raise BadProperty(
                        f"{model}: the {len(values)} {key} kept from before are fewer than the "
                        f"{len(t)} spike_times; set {key} too (or [] to clear it).")
            if len(mults[j]) and np.min(mults[j]) < 0:
                raise BadProperty(f"{model}: spike_multiplicities must be >= 0.")
            if np.any(np.diff(t) < 0):
                raise BadProperty(f"{model}: spike_times must be sorted in non-decreasing order.")
            if "spike_times" in new or "allow_offgrid_times" in new or "shift_now_spikes" in new:
                origin = self.grid.time_steps(float(np.broadcast_to(
                    self.current(idx, "origin", new), idx.shape)[j]))
                stamps.append(self._to_stamps(t, bool(offgrid[j]), bool(shift[j]), origin,
                                              model))
            else:
                stamps.append(self.lists["spike_stamps"][idx[j]])
        new["spike_stamps"] = stamps

    def _to_stamps(self, times: np.ndarray, offgrid: bool, shift: bool, origin: int,
                   model: str) -> np.ndarray:
        """Stamps of spike times (relative to ``origin``, steps) with NEST's rules: 0 only
        with ``shift_now_spikes``; off-grid times only with ``allow_offgrid_times`` (rounded
        up); with ``shift_now_spikes`` a spike due now (origin + t) moves one step on."""
        grid = self.grid
        out = np.empty(len(times), dtype=np.int64)
        for i, t in enumerate(times):
            if not math.isfinite(t):
                raise BadProperty(f"{model}: spike time {t} is not finite.")
            steps = grid_steps(grid, t, offgrid, model)
            if origin + steps == self.now_step and shift:
                steps += 1
            if t == 0.0 and not shift:  # NEST refuses 0; a time that rounds to 0 is never sent
                raise BadProperty(
                    f"{model}: spike time cannot be set to 0; the earliest spike time is the "
                    f"resolution {grid.resolution} ms."
                )
            out[i] = steps
        return out

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        super()._store_values(idx, new, creating)
        if any(k in new for k in _REWIND):
            self.cols["position"][idx] = 0

    def read(self, idx: np.ndarray, key: str) -> Any:
        """``spike_times`` are reported from the stored stamps (NEST's ms values)."""
        if key == "spike_times":
            return [self.grid.steps_to_ms(self.lists["spike_stamps"][i]) for i in idx]
        return super().read(idx, key)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Flatten the per-generator spike lists (absolute stamps) and window steps."""
        t_min, t_max = window_steps(self, grid)
        stamps = self.lists["spike_stamps"]
        counts = np.array([len(s) for s in stamps], dtype=np.int64)
        ptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(counts, out=ptr[1:])
        origin = np.array([grid.time_steps(float(o)) for o in self.cols["origin"]],
                          dtype=np.int64)
        flat = np.concatenate([s + o for s, o in zip(stamps, origin, strict=True)]) \
            if self.n else np.zeros(0, np.int64)
        weights = np.concatenate(
            [w[:len(s)] if len(w) else np.ones(len(s)) for w, s in
             zip(self.lists["spike_weights"], stamps, strict=True)]
        ) if self.n else np.zeros(0)
        mults = np.concatenate(
            [m[:len(s)].astype(np.int64) if len(m) else np.ones(len(s), np.int64) for m, s in
             zip(self.lists["spike_multiplicities"], stamps, strict=True)]
        ) if self.n else np.zeros(0, np.int64)
        return {
            "t_min": t_min, "t_max": t_max, "ptr": ptr,
            "stamps": flat.astype(np.int64), "factors": weights.astype(np.float64),
            "mults": mults.astype(np.int64),
        }

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> SpikeGeneratorArrays:
        """Node ids, window, the position of each generator (the cursor) and the flattened
        spike lists (generator g's spikes are ``ptr[g] … ptr[g+1]-1``)."""
        return SpikeGeneratorArrays(self.gids, derived["t_min"], derived["t_max"],
                                    self.cols["position"], derived["ptr"], derived["stamps"],
                                    derived["factors"], derived["mults"])


@nrt_free_inline
def next_spike(a: Any, g: int, cursor: int, first: int,
               last: int) -> tuple[int, int, int, float]:
    """The next spike of generator ``g`` from its list position ``cursor`` with a stamp in
    ``first+1 … last``; spikes at or before ``first`` and spikes of multiplicity 0 are
    passed over."""
    base = a.ptr[g]
    end = a.ptr[g + 1]
    p = base + cursor
    while p < end and a.stamps[p] <= first:
        p += 1  # at or before the current time: dropped
    while p < end and a.stamps[p] <= last:
        if a.mults[p] > 0:
            return p + 1 - base, a.stamps[p], a.mults[p], a.factors[p]
        p += 1
    return p - base, 0, 0, 0.0


MODEL = SpikeGenerator
