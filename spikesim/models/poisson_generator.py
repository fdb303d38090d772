"""Reimplements NEST 3.10 ``poisson_generator``: an independent Poisson train per target.

In each update step k with t_min < k ≤ t_max (so stamps lie in (origin+start+h,
origin+stop+h]) the generator draws, for each target connection separately, a count
n ~ Poisson(rate·h·1e-3) and sends one event of multiplicity n (stamp k+1) if n > 0.
Use a ``parrot_neuron`` in between when several targets must see the same train.
The rate is read at the start of every ``Simulate``/``Run``.

A train generator plug-in (:class:`~spikesim.models.base.TrainGeneratorKind`): each target
connection draws from its own counter-based stream (:mod:`spikesim.kernel.rng`). Up to
:data:`SKIP_MAX_LAMBDA` events per step the gap to the next non-empty step is drawn (one
draw per event; the stream's ``state`` keeps a step drawn beyond the stretch), above it one
count per step, searched in the generator's CDF table below ``INVERSION_MAX_LAMBDA`` (the
counts of the sequential search, without its divisions).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar

import numpy as np
from numba import njit, uint64

from spikesim.kernel.jit import nrt_free_inline
from spikesim.kernel.rng import (
    INVERSION_GUIDE_LEN,
    INVERSION_MAX_LAMBDA,
    INVERSION_TABLE_LEN,
    geometric_steps,
    inversion_in_table,
    inversion_table,
    poisson,
    poisson_nonzero,
    uniform_at,
)
from spikesim.models.base import TrainGeneratorKind
from spikesim.models.device import (
    STIMULATOR_PARAMS,
    WINDOW_PARAMS,
    check_stimulator,
    window_steps,
)
from spikesim.params import Param, param

#: up to this mean per step a generator draws the gap to each target's next non-empty step
#: (one draw per event instead of one per step); above it, one Poisson draw per step
SKIP_MAX_LAMBDA = 0.5

#: per generator: node id, λ per step, exp(−λ), window; the CDF table of its per-step count,
#: the table's guide and the λ they were made for (filled by :func:`prepare`)
PoissonArrays = namedtuple(
    "PoissonArrays", ["gid", "lam", "exp_neg_lam", "t_min", "t_max", "cdf", "guide", "cdf_lam"])


class PoissonGenerator(TrainGeneratorKind):
    """Storage of ``poisson_generator`` nodes."""

    nest_name = "poisson_generator"
    prepares = True
    prepare_derived = ("t_min", "t_max")
    params: ClassVar[dict[str, Param]] = {
        "rate": param(0.0, "Hz", "Mean firing rate", ge=0.0),
        **WINDOW_PARAMS,
        **STIMULATOR_PARAMS,
    }

    refresh_keys = frozenset({"rate"})
    #: the CDF tables, their guides and λs (not saved: remade at the first run after a load)
    _tables: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def __init__(self) -> None:
        super().__init__()
        #: λ per generator when its targets' pending gaps were drawn (a new λ drops them)
        self.lam_used = np.zeros(0)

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

    def kernel_arrays(self, derived: dict[str, np.ndarray]) -> PoissonArrays:
        """The derived arrays and the CDF tables, which are kept while the number of
        generators is the same (a row is valid for whatever generator has the λ it was
        made for)."""
        tables = self._tables
        if tables is None or tables[2].shape[0] != self.n:
            tables = (np.empty((self.n, INVERSION_TABLE_LEN)),
                      np.zeros((self.n, INVERSION_GUIDE_LEN), np.int16),
                      np.full(self.n, np.nan))
            self._tables = tables
        return PoissonArrays(self.gids, derived["lam"], derived["exp_neg_lam"],
                             derived["t_min"], derived["t_max"], *tables)

    def restarted(self, derived: dict[str, np.ndarray]) -> np.ndarray:
        """The generators whose λ changed: the gaps their targets drew are void."""
        lam = derived["lam"]
        n_old = min(len(self.lam_used), len(lam))
        changed = np.zeros(len(lam), bool)
        np.not_equal(self.lam_used[:n_old], lam[:n_old], out=changed[:n_old])
        self.lam_used = lam.copy()
        return changed


@nrt_free_inline
def draw(a: Any, g: int, streams: Any, q: int, lo: int, hi: int, steps: np.ndarray,
         mults: np.ndarray) -> int:
    """Events of connection ``q`` of generator ``g`` in update steps ``lo … hi-1``: writes
    their steps and multiplicities, returns how many."""
    lam = a.lam[g]
    if lam <= 0.0:
        return 0
    n = 0
    if lam <= SKIP_MAX_LAMBDA:
        nxt = streams.state[q]
        if nxt >= lo and nxt >= hi:
            return 0  # the next event lies beyond these steps
        if nxt < lo:  # not drawn yet, or drawn for an inactive stretch
            nxt = lo + geometric_steps(streams.keys, streams.counters, q, lam) - 1
        while nxt < hi:
            steps[n] = nxt
            mults[n] = poisson_nonzero(streams.keys, streams.counters, q, lam,
                                       a.exp_neg_lam[g])
            n += 1
            nxt += geometric_steps(streams.keys, streams.counters, q, lam)
        streams.state[q] = nxt
    elif lam < INVERSION_MAX_LAMBDA:
        key = streams.keys[q]
        c = streams.counters[q]
        for step in range(lo, hi):
            c += uint64(1)
            m = inversion_in_table(uniform_at(key, c), a.cdf, a.guide, g, lam,
                                   a.exp_neg_lam[g])
            if m > 0:
                steps[n] = step
                mults[n] = m
                n += 1
        streams.counters[q] = c
    else:
        for step in range(lo, hi):
            m = poisson(streams.keys, streams.counters, q, lam, a.exp_neg_lam[g])
            if m > 0:
                steps[n] = step
                mults[n] = m
                n += 1
    return n


@njit(cache=True)
def prepare(a: Any) -> None:
    """At the start of a run: the CDF table of every generator drawing one count per step
    by inversion whose λ changed since its table was made."""
    for g in range(a.lam.shape[0]):
        lam = a.lam[g]
        if SKIP_MAX_LAMBDA < lam < INVERSION_MAX_LAMBDA and a.cdf_lam[g] != lam:
            inversion_table(lam, a.exp_neg_lam[g], a.cdf[g], a.guide[g])
            a.cdf_lam[g] = lam


MODEL = PoissonGenerator
