"""Reimplements NEST 3.10 ``volume_transmitter``: collects dopamine spikes for
``stdp_dopamine_synapse``.

Dopamine neurons (usually parrots; devices are refused) connect to it with ordinary
connections. Spikes arriving in the same step are summed into one entry (time,
multiplicity). Every ``deliver_interval``·min_delay (at the end of the slice) it triggers
all ``stdp_dopamine_synapse`` connections that use it, even if no dopamine arrived, and
starts a new list with a pseudo-entry of multiplicity 0 at the trigger time.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.kernel import kinds
from spikesim.models.base import NodeKind
from spikesim.params import Param, param


class VolumeTransmitter(NodeKind):
    """Storage of ``volume_transmitter`` nodes."""

    nest_name = "volume_transmitter"
    kind = kinds.VOLUME_TRANSMITTER
    element_type = "other"
    params: ClassVar[dict[str, Param]] = {
        "deliver_interval": param(1, "", "Trigger interval in units of min_delay", kind="int",
                                  ge=1),
    }

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """Nothing to derive; the interval is read directly."""
        return {}
