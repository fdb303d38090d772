"""Reimplements NEST 3.10 ``static_synapse``: fixed weight and delay.

Passes events on unchanged: the target receives weight × multiplicity at stamp + delay.
``delay`` (ms, default 1.0) is stored in steps, rounded to the nearest step with halves
up; below one step gives ``BadDelay``. Current events (dc_generator) are multiplied by the
weight too.
"""

from __future__ import annotations

from spikesim.params import Param, param

KIND = "static"

PARAMS: dict[str, Param] = {
    "weight": param(1.0, "pA", "Synaptic weight (current amplitude for iaf_psc_alpha)"),
    "delay": param(1.0, "ms", "Synaptic delay", gt=0.0),
    "receptor_type": param(0, "", "Receptor port of the target", kind="int", ge=0),
}
