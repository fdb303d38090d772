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
from spikesim.models.device import window_steps
from spikesim.models.spike_recorder import RECORDER_PARAMS, RecorderKind
from spikesim.params import Param, param


class WeightRecorder(RecorderKind):
    """Storage of ``weight_recorder`` nodes; rows live in the kernel's event buffers."""

    nest_name = "weight_recorder"
    kind = kinds.WEIGHT_RECORDER
    element_type = "recorder"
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
