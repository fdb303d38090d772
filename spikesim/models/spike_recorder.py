"""Reimplements NEST 3.10 ``spike_recorder``: records spike times and senders.

Spikes are recorded when emitted (also those of the last slice of a run), one row per unit
of multiplicity, if origin+start < t_spike ≤ origin+stop. ``events`` is a dict of numpy arrays
``senders`` and ``times`` (ms, or steps with ``time_in_steps``); ``n_events`` can be set to 0
to clear the memory. ``record_to`` is ``"memory"`` (default) or ``"ascii"``: NEST's file
``<data_path>/<data_prefix><label or model>-<id>-<vp>.<file_extension>`` (``filenames``),
two ``#`` header lines, the column names (``sender time_ms``, then any values) and rows with
``precision`` decimals, rewritten whenever a run ends.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.errors import BadProperty
from spikesim.kernel import kinds
from spikesim.models.base import NodeKind
from spikesim.models.device import WINDOW_PARAMS, check_window, window_steps
from spikesim.params import Param, param

RECORDER_PARAMS: dict[str, Param] = {
    "record_to": param("memory", "", "Recording backend: 'memory' or 'ascii'", kind="str"),
    "label": param("", "", "Label used in file names", kind="str"),
    "time_in_steps": param(False, "", "Report times as integer steps", kind="bool"),
    "file_extension": param("dat", "", "Extension of the ascii file", kind="str"),
    "precision": param(3, "", "Decimals of the numbers in the ascii file", kind="int", ge=0),
    "n_events": param(0, "", "Number of recorded events (set to 0 to clear)", kind="int"),
    **WINDOW_PARAMS,
}


#: the keys of the ascii backend (NEST reports them only for recorders that use it)
ASCII_KEYS = ("file_extension", "precision")


def check_recorder(kind: NodeKind, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
    """Rules shared by recorders: window, backend name, n_events only settable to 0 (stored
    values always passed them, so only keys being set are checked)."""
    check_window(kind, idx, new, model)
    for backend in new.get("record_to", ()):
        if backend not in ("memory", "ascii"):
            raise BadProperty(
                f"{model}: record_to must be 'memory' or 'ascii', got {str(backend)!r}."
            )
    if ("time_in_steps" in new and kind.kernel is not None and kind.kernel.simulated
            and np.any(np.asarray(new["time_in_steps"]) != kind.cols["time_in_steps"][idx])):
        raise BadProperty(f"{model}: time_in_steps cannot be changed after Simulate has been "
                          "called.")
    if "n_events" in new and np.asarray(new["n_events"]).any():
        raise BadProperty(f"{model}: n_events can only be set to 0 (to clear the events).")


class RecorderKind(NodeKind):
    """What spike recorders, multimeters and weight recorders share: their events live in
    the kernel's buffers, ``n_events = 0`` clears them, ``get()`` reports ``events``."""

    runtime_keys = frozenset({"n_events"})

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Recorder rules."""
        check_recorder(self, idx, new, model)

    def validate(self, idx: np.ndarray, updates: dict[str, Any], model: str) -> dict[str, Any]:
        """As NEST, a recorder cannot be changed between Prepare and Cleanup (inside a
        ``RunManager``), ``n_events = 0`` included."""
        if self.kernel is not None and self.kernel.prepared and updates:
            raise BadProperty(f"{model}: recorder parameters cannot be changed while inside a "
                              "Prepare/Run/Cleanup context (a RunManager block).")
        return super().validate(idx, updates, model)

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        clear = "n_events" in new and not creating
        new.pop("n_events", None)
        super()._store_values(idx, new, creating)
        if clear:
            self.kernel.clear_events(self.kind, idx)

    def keys(self, idx: np.ndarray | None = None) -> list[str]:
        """Parameters plus ``events``; as in NEST, the ascii backend's keys (and
        ``filenames`` where there are files) only for nodes ``idx`` that record to ascii."""
        ascii_nodes = idx is None or any(self.lists["record_to"][i] == "ascii" for i in idx)
        if ascii_nodes:
            files = ["filenames"] if self.kind in (kinds.SPIKE_RECORDER, kinds.MULTIMETER) else []
            return [*self.params, "events", *files]
        return [k for k in [*self.params, "events"] if k not in ASCII_KEYS]


class SpikeRecorder(RecorderKind):
    """Storage of ``spike_recorder`` nodes; events live in the kernel's buffers."""

    nest_name = "spike_recorder"
    kind = kinds.SPIKE_RECORDER
    element_type = "recorder"
    params: ClassVar[dict[str, Param]] = RECORDER_PARAMS

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Activity window in steps."""
        t_min, t_max = window_steps(self, grid)
        return {"t_min": t_min, "t_max": t_max}
