"""Reimplements NEST 3.10 ``weight_recorder``: records the weight of every spike a synapse
model transmits.

Assign it as the ``weight_recorder`` common property of a synapse model (``CopyModel`` or
``SetDefaults``). A row is made when the spike is delivered (start of the slice after its
emission): ``times`` is the stamp of the presynaptic spike, ``weights`` the weight after the
plastic update (the weight transmitted), plus ``senders``, ``targets``, ``receptors`` and
``ports``. ``senders``/``targets`` (lists of node ids, empty = all) filter what is recorded;
the window origin+start < t ≤ origin+stop applies to the spike stamp.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.kernel import kinds
from spikesim.models.base import NodeKind
from spikesim.models.device import window_steps
from spikesim.models.spike_recorder import RECORDER_PARAMS, check_recorder
from spikesim.params import Param, param


class WeightRecorder(NodeKind):
    """Storage of ``weight_recorder`` nodes; rows live in the kernel's event buffers."""

    nest_name = "weight_recorder"
    kind = kinds.WEIGHT_RECORDER
    element_type = "recorder"
    runtime_keys = frozenset({"n_events"})
    params: ClassVar[dict[str, Param]] = {
        "senders": param([], "", "Record only these senders (empty: all)", kind="ints"),
        "targets": param([], "", "Record only these targets (empty: all)", kind="ints"),
        **RECORDER_PARAMS,
    }

    def _per_node(self, p: Param, key: str, value: Any, n: int, model: str) -> Any:
        if key in ("senders", "targets") and hasattr(value, "tolist") and not isinstance(
            value, np.ndarray
        ):
            value = value.tolist()  # a NodeCollection
        return super()._per_node(p, key, value, n, model)

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Recorder rules."""
        check_recorder(self, idx, new, model)

    def _store_values(self, idx: np.ndarray, new: dict[str, Any], creating: bool) -> None:
        clear = "n_events" in new and not creating
        new.pop("n_events", None)
        super()._store_values(idx, new, creating)
        if clear:
            self.kernel.clear_events(self.kind, idx)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Window in steps and dense sender/target filter masks (node id → allowed)."""
        t_min, t_max = window_steps(self, grid)
        n_nodes = self.kernel.n_nodes + 1
        masks = {}
        for key in ("senders", "targets"):
            mask = np.ones((self.n, n_nodes), np.bool_)
            for i, ids in enumerate(self.lists[key]):
                if len(ids):
                    mask[i] = False
                    ids = np.asarray(ids, np.int64)
                    mask[i, ids[(ids > 0) & (ids < n_nodes)]] = True
            masks[key] = mask
        return {"t_min": t_min, "t_max": t_max, "sender_ok": masks["senders"],
                "target_ok": masks["targets"]}

    def extra_status(self, i: int) -> dict[str, Any]:
        """``events`` of recorder ``i``."""
        return {"events": self.kernel.recorder_events(self.kind, i)}

    def keys(self) -> list[str]:
        """Parameters plus ``events``."""
        return [*self.params, "events"]
