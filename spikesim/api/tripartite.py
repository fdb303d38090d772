"""``TripartiteConnect``: primary connections with third-factor nodes (PyNEST 3.10).

Each primary connection pre → post that the primary rule makes gets, with probability ``p``,
a third-factor node drawn from the pool of its target: a connection third → post
(``third_out``) and one pre → third (``third_in``). The pool of a target is made the first
time the target needs one: ``pool_size`` distinct third-factor nodes drawn at random
(``pool_type = "random"``, the default; in the order of the third-factor collection), or a
block of consecutive ones (``"block"``: target i gets nodes i·pool_size ... (i+1)·pool_size−1,
or with ``pool_size = 1`` node i // (len(post) / len(third))). NEST's rule
``third_factor_bernoulli_with_pool``; the draws come from spikesim's streams, so the graphs
are NEST's distribution, not NEST's graphs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from spikesim import errors
from spikesim.api.connections import CollocatedSynapses, Connect, _syn_spec
from spikesim.api.nodes import NodeCollection
from spikesim.api.state import kernel
from spikesim.errors import BadProperty, UnknownParameter, did_you_mean

THIRD_FACTOR_RULE = "third_factor_bernoulli_with_pool"
_THIRD_KEYS = ("rule", "p", "pool_type", "pool_size")
_SYN_KEYS = ("primary", "third_in", "third_out")


def TripartiteConnect(
    pre: NodeCollection, post: NodeCollection, third: NodeCollection,
    conn_spec: str | dict[str, Any], third_factor_conn_spec: dict[str, Any],
    syn_specs: dict[str, Any] | None = None,
) -> None:
    """Connect ``pre`` to ``post`` with ``conn_spec`` and the ``third`` nodes with
    ``third_factor_conn_spec`` (rule ``third_factor_bernoulli_with_pool``: ``p``,
    ``pool_type``, ``pool_size``); ``syn_specs`` maps ``primary``, ``third_in`` and
    ``third_out`` to synapse specifications (default ``static_synapse``)."""
    for name, nodes in (("Presynaptic", pre), ("Postsynaptic", post), ("Third-factor", third)):
        if not isinstance(nodes, NodeCollection):
            raise TypeError(f"{name} nodes must be a NodeCollection")
    specs = _normalized_syn_specs(syn_specs)
    p, random_pool, pool_size = _third_factor_rule(third_factor_conn_spec, len(post), len(third))
    primary = dict({"rule": conn_spec} if isinstance(conn_spec, str) else conn_spec)
    if primary.get("make_symmetric", False):
        raise BadProperty("TripartiteConnect does not accept make_symmetric = True.")
    first, *others = specs["primary"].syn_specs
    made = Connect(pre, post, primary, first, return_synapsecollection=True)
    pairs = made.get(["source", "target"], output="numpy")
    sources = np.atleast_1d(np.asarray(pairs["source"], np.int64))
    targets = np.atleast_1d(np.asarray(pairs["target"], np.int64))
    if not len(made):
        return
    for other in others:  # collocated: the same pairs
        Connect(sources, targets, "one_to_one", other)
    rng = kernel.construction_generator()
    chosen = rng.random(len(sources)) < p
    sources, targets = sources[chosen], targets[chosen]
    if not len(sources):
        return
    third_ids = np.asarray(third, np.int64)
    post_index = {int(g): i for i, g in enumerate(np.asarray(post, np.int64))}
    pools: dict[int, np.ndarray] = {}
    for t in targets.tolist():
        if t not in pools:
            if random_pool:
                pick = np.sort(rng.choice(len(third_ids), pool_size, replace=False))
            else:
                i = post_index[t]
                start = i * pool_size if pool_size > 1 else i // (len(post) // len(third))
                pick = np.arange(start, start + pool_size)
            pools[t] = third_ids[pick]
    slot = rng.integers(0, pool_size, len(targets)) if pool_size > 1 else np.zeros(
        len(targets), np.int64)
    chosen_third = np.array([pools[t][k] for t, k in zip(targets.tolist(), slot.tolist(),
                                                         strict=True)], np.int64)
    Connect(chosen_third, targets, "one_to_one", specs["third_out"])
    Connect(sources, chosen_third, "one_to_one", specs["third_in"])


def _normalized_syn_specs(syn_specs: dict[str, Any] | None) -> dict[str, CollocatedSynapses]:
    """The three specifications as CollocatedSynapses, checked before anything is made."""
    syn_specs = dict(syn_specs or {})
    for key in syn_specs:
        if key not in _SYN_KEYS:
            raise UnknownParameter(f"TripartiteConnect: syn_specs has no key '{key}'."
                                   f"{did_you_mean(key, _SYN_KEYS)} Allowed: "
                                   f"{', '.join(_SYN_KEYS)}.")
    out = {}
    for key in _SYN_KEYS:
        spec = syn_specs.get(key, {"synapse_model": "static_synapse"})
        if isinstance(spec, str):
            spec = {"synapse_model": spec}
        if not isinstance(spec, CollocatedSynapses):
            spec = CollocatedSynapses(spec)
        for one in spec.syn_specs:
            for entry, value in one.items():
                if isinstance(value, (list, tuple, np.ndarray)):
                    raise ValueError(f"Tripartite connections do not accept parameter lists, "
                                     f"but 'syn_specs[{key}][{entry}]' is a list or similar.")
            _syn_spec(one)  # unknown models and keys fail here, before any connection
        out[key] = spec
    return out


def _third_factor_rule(spec: dict[str, Any], n_post: int, n_third: int
                       ) -> tuple[float, bool, int]:
    """``(p, random_pool, pool_size)`` of a third-factor specification, with NEST's checks."""
    spec = dict(spec or {})
    rule = spec.get("rule")
    if rule != THIRD_FACTOR_RULE:
        raise errors.IllegalConnection(f"TripartiteConnect: '{rule}' is not a third-factor "
                                       f"connection rule; the only one is '{THIRD_FACTOR_RULE}'.")
    for key in spec:
        if key not in _THIRD_KEYS:
            raise UnknownParameter(f"{THIRD_FACTOR_RULE} has no key '{key}'."
                                   f"{did_you_mean(key, _THIRD_KEYS)} Allowed: "
                                   f"{', '.join(_THIRD_KEYS)}.")
    p = float(spec.get("p", 1.0))
    pool_size = spec.get("pool_size", n_third)
    if isinstance(pool_size, bool) or int(pool_size) != pool_size or not (
            1 <= pool_size <= n_third):
        raise BadProperty(f"Pool size 1 ≤ pool_size ≤ size of third-factor population "
                          f"({n_third}) required, got {pool_size}.")
    pool_type = spec.get("pool_type", "random")
    if pool_type not in ("random", "block"):
        raise BadProperty(f"pool_type must be 'random' or 'block', got {pool_type!r}.")
    if not 0.0 <= p <= 1.0:
        raise BadProperty(f"Conditional probability of third-factor connection "
                          f"0 ≤ p ≤ 1 required, got {p}.")
    random_pool = pool_type == "random"
    if not (random_pool or n_post * pool_size == n_third
            or (pool_size == 1 and n_post % n_third == 0)):
        raise BadProperty(
            "The sizes of target and third-factor populations and the chosen pool size do not "
            "fit. If pool_size == 1, the target population size must be a multiple of the "
            "third-factor population size. For pool_size > 1, size(targets) * pool_size == "
            "size(third factor) is required. For all other cases, use random pools.")
    return p, random_pool, int(pool_size)
