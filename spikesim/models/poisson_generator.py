"""Reimplements NEST 3.10 ``poisson_generator``: an independent Poisson train per target.

In each update step k with t_min < k ≤ t_max (so stamps lie in (origin+start+h,
origin+stop+h]) the generator draws, for each target connection separately, a count
n ~ Poisson(rate·h·1e-3) and sends one event of multiplicity n (stamp k+1) if n > 0.
Use a ``parrot_neuron`` in between when several targets must see the same train.
The rate is read at the start of every ``Simulate``/``Run``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spikesim.kernel import kinds
from spikesim.models.base import NodeKind
from spikesim.models.device import (
    STIMULATOR_PARAMS,
    WINDOW_PARAMS,
    check_stimulator,
    window_steps,
)
from spikesim.params import Param, param


class PoissonGenerator(NodeKind):
    """Storage of ``poisson_generator`` nodes."""

    nest_name = "poisson_generator"
    kind = kinds.POISSON_GENERATOR
    element_type = "stimulator"
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "rate": param(0.0, "Hz", "Mean firing rate", ge=0.0),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }

    refresh_keys = frozenset({"rate"})

    def check(self, idx: np.ndarray, new: dict[str, Any], model: str) -> None:
        """Window rule (start ≤ stop)."""
        check_stimulator(self, idx, new, model)

    def derive(self, h: float, grid: Any) -> dict[str, np.ndarray]:
        """λ per step, exp(−λ) and the activity window in steps."""
        lam, exp_neg_lam = np.empty(self.n), np.empty(self.n)
        self._lambda(h, lam, exp_neg_lam)
        t_min, t_max = window_steps(self, grid)
        return {"lam": lam, "exp_neg_lam": exp_neg_lam, "t_min": t_min, "t_max": t_max}

    def refresh(self, h: float, derived: dict[str, np.ndarray]) -> None:
        """New rates: λ and exp(−λ) are recomputed in the arrays the kernel already has."""
        self._lambda(h, derived["lam"], derived["exp_neg_lam"])

    def _lambda(self, h: float, lam: np.ndarray, exp_neg_lam: np.ndarray) -> None:
        """Write λ = rate·h·1e-3 and exp(−λ) into ``lam`` and ``exp_neg_lam``."""
        np.multiply(self.cols["rate"], h, out=lam)
        np.multiply(lam, 1e-3, out=lam)
        np.negative(lam, out=exp_neg_lam)
        np.exp(exp_neg_lam, out=exp_neg_lam)
