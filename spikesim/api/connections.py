"""``Connect``, ``GetConnections`` and ``SynapseCollection`` (PyNEST ``hl_api_connections``).

Connection rules: ``all_to_all`` (default), ``one_to_one``, ``fixed_indegree``,
``fixed_outdegree``, ``fixed_total_number``, ``pairwise_bernoulli``; options
``allow_autapses`` and ``allow_multapses`` (both True by default). Weights and delays may be
scalars, arrays shaped as in PyNEST, or ``spikesim.random`` parameters.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from spikesim import errors
from spikesim._hugepages import with_small_pages
from spikesim.api import random as sprandom
from spikesim.api.nodes import NodeCollection
from spikesim.api.output import FORMATS, check_output, pandas_frame, to_json
from spikesim.api.state import kernel
from spikesim.errors import (
    BadParameter,
    BadProperty,
    UnknownParameter,
    did_you_mean,
)
from spikesim.kernel import connections, kinds
from spikesim.kernel.connections import as_dtype, values_to_check

CONNECTION_RULES = (
    "all_to_all", "fixed_indegree", "fixed_outdegree", "fixed_total_number", "one_to_one",
    "pairwise_bernoulli", "pairwise_poisson", "symmetric_pairwise_bernoulli",
)
_RULE_KEYS = {
    "all_to_all": set(),
    "one_to_one": set(),
    "fixed_indegree": {"indegree"},
    "fixed_outdegree": {"outdegree"},
    "fixed_total_number": {"N"},
    "pairwise_bernoulli": {"p"},
    "pairwise_poisson": {"pairwise_avg_num_conns"},
    "symmetric_pairwise_bernoulli": {"p"},
}
_RULE_OPTIONS = {"rule", "allow_autapses", "allow_multapses", "make_symmetric"}
_SYMMETRIC_RULES = ("one_to_one", "symmetric_pairwise_bernoulli")
# NEST's nodes without proxies: only one_to_one and all_to_all may target them
_WITHOUT_PROXIES = (kinds.SPIKE_RECORDER, kinds.WEIGHT_RECORDER, kinds.VOLUME_TRANSMITTER)


def _input_nodes(pre: Any, post: Any, conn_spec: Any) -> tuple[Any, Any, bool]:
    """NEST's rule for ``Connect`` with arrays of node ids: (pre, post, use arrays)."""
    rule = conn_spec if isinstance(conn_spec, str) else dict(conn_spec or {}).get(
        "rule", "all_to_all")
    one_to_one = rule == "one_to_one"
    converted = []
    for nodes in (pre, post):
        if isinstance(nodes, NodeCollection):
            converted.append(nodes)
            continue
        if isinstance(nodes, str | dict) or not hasattr(nodes, "__len__"):
            raise TypeError("Connect: pre and post must be NodeCollections or arrays of node "
                            f"ids, got {type(nodes).__name__}.")
        values = np.asarray(nodes).ravel().tolist()
        distinct = len(set(values)) == len(values)
        converted.append(NodeCollection(list(nodes)) if distinct and not one_to_one else None)
    if converted[0] is not None and converted[1] is not None:
        return converted[0], converted[1], False
    if len(pre) != len(post):
        raise ValueError("If 'pre' or 'post' contain non-unique IDs, then they must have the "
                         "same length.")
    arrays = []
    for name, nodes in (("pre", pre), ("post", post)):
        arr = np.asarray(nodes.tolist() if isinstance(nodes, NodeCollection) else nodes)
        if len(arr) and not np.issubdtype(arr.dtype, np.integer):
            raise TypeError(f"'{name}' node IDs must be integers.")
        arrays.append(arr)
    if not (arrays[0].ndim == 1 and arrays[1].ndim == 1):
        raise ValueError("Sources and targets must be 1-dimensional arrays")
    if not one_to_one:
        raise ValueError("When connecting two arrays with non-unique IDs, `conn_spec` must be "
                         "'one_to_one'.")
    for arr in arrays:
        kernel.locate(arr)  # every id exists
    return arrays[0].astype(np.int64), arrays[1].astype(np.int64), True


def _pairs(rule: str, spec: dict[str, Any], pre: np.ndarray, post: np.ndarray,
           rng_factory: Any) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Source and target ids of a rule, and the shape a weight array must have."""
    autapses = bool(spec.get("allow_autapses", True))
    multapses = bool(spec.get("allow_multapses", True))
    n_pre, n_post = len(pre), len(post)
    if rule == "one_to_one":
        if n_pre != n_post:
            raise BadParameter(
                f"one_to_one: source and target must have the same size, got {n_pre} and "
                f"{n_post}."
            )
        keep = np.ones(n_pre, bool) if autapses else pre != post
        return pre[keep], post[keep], (n_pre,)
    if rule == "all_to_all":
        src = np.tile(pre, n_post)
        tgt = np.repeat(post, n_pre)
        if not autapses:
            keep = src != tgt
            return src[keep], tgt[keep], (n_post, n_pre)
        return src, tgt, (n_post, n_pre)
    rng = rng_factory()
    if rule == "fixed_indegree":
        k = _count(spec, "indegree", n_pre, multapses, autapses)
        choice = _draw_partners(rng, pre, post, k, autapses, multapses)
        return _ids(choice.ravel(), post), np.repeat(_ids(post, choice), k), (n_post, k)
    if rule == "fixed_outdegree":
        k = _count(spec, "outdegree", n_post, multapses, autapses)
        choice = _draw_partners(rng, post, pre, k, autapses, multapses)
        return np.repeat(_ids(pre, choice), k), _ids(choice.ravel(), pre), (n_pre, k)
    if rule == "fixed_total_number":
        n = _count(spec, "N", n_pre * n_post, multapses, True)
        if multapses:
            src = pre[rng.integers(0, n_pre, n)]
            tgt = post[rng.integers(0, n_post, n)]
            if not autapses:
                bad = src == tgt
                while np.any(bad):
                    src[bad] = pre[rng.integers(0, n_pre, int(bad.sum()))]
                    tgt[bad] = post[rng.integers(0, n_post, int(bad.sum()))]
                    bad = src == tgt
        else:
            flat = rng.choice(n_pre * n_post, size=n, replace=False)
            src, tgt = pre[flat % n_pre], post[flat // n_pre]
            if not autapses and np.any(src == tgt):
                allowed = np.flatnonzero(np.tile(pre, n_post) != np.repeat(post, n_pre))
                if n > len(allowed):
                    raise BadParameter(f"fixed_total_number: N = {n} exceeds the number of "
                                       f"allowed pairs ({len(allowed)}).")
                flat = rng.choice(allowed, size=n, replace=False)
                src, tgt = pre[flat % n_pre], post[flat // n_pre]
        order = np.lexsort((src, tgt))
        return src[order], tgt[order], (n,)
    if rule == "pairwise_bernoulli":
        p = _constant(spec.get("p"), "p")
        if not isinstance(p, (int, float, np.floating, np.integer)) or not 0 <= p <= 1:
            raise BadProperty(f"pairwise_bernoulli: p must be a number in [0, 1], got {p!r}.")
        # each pair is tried once, so no multapses can arise
        return _pairwise(pre, post, lambda shape: rng.random(shape) < p, autapses)
    if rule == "pairwise_poisson":
        return _pairwise_poisson(spec, pre, post, rng, autapses, multapses)
    if rule == "symmetric_pairwise_bernoulli":
        return _symmetric_pairwise_bernoulli(spec, pre, post, rng, autapses, multapses)
    raise BadParameter(
        f"Unknown connection rule '{rule}'.{did_you_mean(rule, CONNECTION_RULES)} "
        f"Known rules: {', '.join(CONNECTION_RULES)}."
    )


def _pairwise_poisson(spec: dict[str, Any], pre: np.ndarray, post: np.ndarray,
                      rng: np.random.Generator, autapses: bool, multapses: bool,
                      ) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """A Poisson number of connections (mean ``pairwise_avg_num_conns``) for every pair."""
    avg = spec.get("pairwise_avg_num_conns")
    if (isinstance(avg, bool) or not isinstance(avg, int | float | np.integer | np.floating)
            or not avg >= 0):
        raise BadProperty("Connection parameter 0 ≤ pairwise_avg_num_conns required, got "
                          f"{avg!r}.")
    if not multapses:
        raise BadProperty("Multapses must be allowed for this connection rule.")
    return _pairwise(pre, post, lambda shape: rng.poisson(float(avg), shape), autapses)


def _pairwise(pre: np.ndarray, post: np.ndarray, draw: Callable[[tuple[int, int]], np.ndarray],
              autapses: bool) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Connections of the pairwise rules: ``draw((targets, sources))`` gives, block of
    targets by block, how many connections each pair gets (a bool: one or none)."""
    srcs, tgts = [], []
    chunk = max(1, 2_000_000 // max(len(pre), 1))
    for start in range(0, len(post), chunk):
        block = post[start:start + chunk]
        counts = draw((len(block), len(pre)))
        if not autapses:
            counts[block[:, None] == pre[None, :]] = 0
        ti, si = np.nonzero(counts)
        if counts.dtype == bool:
            srcs.append(pre[si])
            tgts.append(block[ti])
        else:
            reps = counts[ti, si]
            srcs.append(np.repeat(pre[si], reps))
            tgts.append(np.repeat(block[ti], reps))
    src = np.concatenate(srcs) if srcs else np.zeros(0, np.int64)
    tgt = np.concatenate(tgts) if tgts else np.zeros(0, np.int64)
    return src, tgt, (len(src),)


def _symmetric_pairwise_bernoulli(spec: dict[str, Any], pre: np.ndarray, post: np.ndarray,
                                  rng: np.random.Generator, autapses: bool, multapses: bool,
                                  ) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """NEST's symmetric Bernoulli rule: for every target a binomial(len(pre), p) number of
    distinct sources other than itself, each connected in both directions."""
    p = spec.get("p")
    if isinstance(p, bool) or not isinstance(p, int | float | np.integer | np.floating) or not (
            0 <= p < 1):
        raise BadProperty(f"Connection probability 0 <= p < 1 required, got {p!r}.")
    if not multapses:
        raise BadProperty("Multapses must be enabled.")
    if autapses:
        raise BadProperty("Autapses must be disabled.")
    if not spec.get("make_symmetric", False):
        raise BadProperty("Symmetric connections must be enabled.")
    srcs, tgts = [], []
    for t in post:
        indegree = len(pre)
        while indegree >= len(pre):
            indegree = int(rng.binomial(len(pre), float(p)))
        chosen = rng.choice(pre[pre != t], size=indegree, replace=False)
        srcs += [chosen, np.full(indegree, t)]
        tgts += [np.full(indegree, t), chosen]
    src = np.concatenate(srcs).astype(np.int64) if srcs else np.zeros(0, np.int64)
    tgt = np.concatenate(tgts).astype(np.int64) if tgts else np.zeros(0, np.int64)
    return src, tgt, (len(src),)


def _constant(value: Any, key: str) -> Any:
    """A conn_spec number given as a constant ``Parameter`` (NEST accepts them) is its value;
    other parameters are refused (spikesim has no position- or node-dependent rules)."""
    if not isinstance(value, sprandom.Parameter):
        return value
    if not value.is_constant:
        raise errors.NotImplemented(f"conn_spec '{key}' as a random or node-dependent "
                                    f"Parameter ({value!r}): only constant parameters.")
    value = value.GetValue()
    return int(value) if key != "p" and float(value).is_integer() else value


def _count(spec: dict[str, Any], key: str, pool: int, multapses: bool, autapses: bool) -> int:
    value = _constant(spec.get(key), key)
    if value is None:
        raise BadParameter(f"rule '{spec['rule']}' needs '{key}' in conn_spec.")
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise BadParameter(f"{key} must be a non-negative integer, got {value!r}.")
    if not multapses and value > pool - (0 if autapses else 1):
        raise BadProperty(  # NEST's class and leading word
            f"{key.capitalize()} = {value} is larger than the number of possible partners "
            f"without multapses ({pool - (0 if autapses else 1)})."
        )
    return int(value)


def _draw_partners(rng: np.random.Generator, pool: np.ndarray, owners: np.ndarray, k: int,
                   autapses: bool, multapses: bool) -> np.ndarray:
    """For each owner draw ``k`` partners from ``pool`` (shape (len(owners), k); int32 ids
    while they fit). With multapses the draws go in blocks of rows, the same numbers as one
    draw, so that no int64 array over all connections is made."""
    n_pool = len(pool)
    ids = pool.astype(connections.index_dtype(int(pool.max(initial=0)) + 1))
    if not multapses:
        out = np.empty((len(owners), k), ids.dtype)
        for i, owner in enumerate(owners):
            candidates = ids if autapses else ids[pool != owner]
            out[i] = rng.choice(candidates, size=k, replace=False)
        return out
    idx = np.empty((len(owners), k), ids.dtype)  # positions in the pool, then the ids
    for block in _row_blocks(len(owners), k):
        idx[block] = rng.integers(0, n_pool, size=(block.stop - block.start, k))
    if not autapses:
        pos = _position_in(pool, owners)
        inside = np.flatnonzero(pos >= 0)
        if n_pool < 2 and k and len(inside):
            raise BadParameter("cannot draw partners without autapses from a single node.")
        for block in _row_blocks(len(inside), k):
            rows = inside[block]
            sub = rng.integers(0, n_pool - 1, size=(len(rows), k))
            sub += sub >= pos[rows][:, None]
            idx[rows] = sub
    for block in _row_blocks(len(owners), k):
        idx[block] = ids[idx[block]]
    return idx


def _ids(ids: np.ndarray, other: np.ndarray) -> np.ndarray:
    """``ids`` in the narrowest integer type that holds them and the ids ``other``."""
    top = max(int(ids.max(initial=0)), int(other.max(initial=0)))
    return ids.astype(connections.index_dtype(top + 1), copy=False)


def _row_blocks(n_rows: int, k: int) -> Iterator[slice]:
    """Slices of about a million values over ``n_rows`` rows of ``k``."""
    rows = max(1, 2**20 // max(k, 1))
    for start in range(0, n_rows, rows):
        yield slice(start, min(start + rows, n_rows))


def _position_in(pool: np.ndarray, items: np.ndarray) -> np.ndarray:
    order = np.argsort(pool)
    pos = np.searchsorted(pool[order], items)
    pos = np.clip(pos, 0, len(pool) - 1)
    found = pool[order][pos] == items
    return np.where(found, order[pos], -1)


def _values_for(name: str, value: Any, shape: tuple[int, ...], n: int,
                keep: np.ndarray | None) -> np.ndarray:
    """Per-connection values from a scalar, an array of the rule's shape, or a parameter."""
    value = sprandom.evaluate(value, kernel.construction_generator, n)
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return np.broadcast_to(arr, (n,))  # one value: checked once, stored at append
    if arr.shape == shape or (arr.size == n and arr.ndim == 1):
        flat = arr.ravel()
        if keep is not None and flat.size != n:
            flat = flat[keep]
        if flat.size == n:
            return flat.astype(np.float64)
    raise BadParameter(
        f"syn_spec '{name}': an array must have shape {shape} for this rule, got {arr.shape}."
    )


@with_small_pages
def Connect(
    pre: NodeCollection, post: NodeCollection, conn_spec: str | dict[str, Any] | None = None,
    syn_spec: str | dict[str, Any] | None = None, return_synapsecollection: bool = False,
) -> SynapseCollection | None:
    """Connect ``pre`` to ``post`` with a rule and a synapse specification (PyNEST API).

    ``pre`` and ``post`` are NodeCollections, or arrays of node ids as in NEST: arrays of
    distinct ids become NodeCollections; with ``one_to_one`` they may repeat ids, and
    ``pre[i]`` is connected to ``post[i]`` with the i-th weight, delay and parameters
    (NEST's ``connect_arrays``).
    """
    if not (isinstance(pre, NodeCollection) and isinstance(post, NodeCollection)):
        pre, post, arrays = _input_nodes(pre, post, conn_spec)
        if arrays and return_synapsecollection:
            raise ValueError("SynapseCollection cannot be returned when connecting two arrays "
                             "of node IDs")
        for wrong in ("weights", "delays"):
            if arrays and isinstance(syn_spec, dict) and wrong in syn_spec:
                raise ValueError(f"To specify {wrong[:-1]}s, use '{wrong[:-1]}' in syn_spec.")
    for side, nodes in (("Presynaptic", pre), ("Postsynaptic", post)):
        if len(nodes) == 0:
            raise errors.IllegalConnection(f"{side} nodes cannot be an empty NodeCollection")
    spec: dict[str, Any] = {"rule": conn_spec} if isinstance(conn_spec, str) else dict(
        conn_spec or {"rule": "all_to_all"})
    rule = spec.setdefault("rule", "all_to_all")
    if rule not in _RULE_KEYS:
        raise BadParameter(
            f"Unknown connection rule '{rule}'.{did_you_mean(str(rule), CONNECTION_RULES)} "
            f"Known rules: {', '.join(CONNECTION_RULES)}."
        )
    allowed = _RULE_KEYS[rule] | _RULE_OPTIONS
    for key in spec:
        if key not in allowed:
            raise errors.UnaccessedDictionaryEntry(
                f"Unaccessed elements in conn_spec: rule '{rule}' has no key '{key}'."
                f"{did_you_mean(key, allowed)} "
                f"Allowed: {', '.join(sorted(allowed))}."
            )
    if spec.get("make_symmetric", False) and rule not in _SYMMETRIC_RULES:
        raise errors.NotImplemented("This connection rule does not support symmetric "
                                    f"connections: '{rule}' (only {', '.join(_SYMMETRIC_RULES)}).")
    parsed = [_syn_spec(one) for one in (syn_spec.syn_specs if isinstance(
        syn_spec, CollocatedSynapses) else [syn_spec])]
    if spec.get("make_symmetric", False) and any(isinstance(v, sprandom.Parameter)
                                                 for _, syn in parsed for v in syn.values()):
        raise errors.NotImplemented("make_symmetric cannot be used with random parameters in "
                                    "syn_spec.")
    pre_ids, post_ids = np.asarray(pre), np.asarray(post)
    if rule not in ("one_to_one", "all_to_all") and np.isin(
            kernel.locate(post_ids)[0], _WITHOUT_PROXIES).any():
        raise errors.IllegalConnection(
            f"Cannot use the rule '{rule}' to connect to nodes without proxies (spike and "
            "weight recorders, volume transmitters); use all_to_all or one_to_one.")
    src, tgt, shape = _pairs(rule, spec, pre_ids, post_ids, kernel.construction_generator)
    keep = None
    if rule in ("all_to_all", "one_to_one") and not spec.get("allow_autapses", True):
        full_src = np.tile(pre_ids, len(post_ids)) if rule == "all_to_all" else pre_ids
        full_tgt = np.repeat(post_ids, len(pre_ids)) if rule == "all_to_all" else post_ids
        keep = full_src != full_tgt
    # every specification's values are made and checked before any connection is added
    planned = [(model, _syn_values(model, syn, shape, len(src), keep),
                any(k not in ("weight", "delay", "receptor_type") for k in syn))
               for model, syn in parsed]
    if rule == "one_to_one" and spec.get("make_symmetric", False):
        # as NEST: the same pairs reversed, with the same values (drawn once)
        src, tgt = np.concatenate([src, tgt]), np.concatenate([tgt, src])
        planned = [(model, {k: np.concatenate([np.asarray(v), np.asarray(v)])
                            for k, v in values.items()}, given)
                   for model, values, given in planned]
    made: dict[str, list[np.ndarray]] = {}
    for model, values, given in planned:
        extra = {k: v for k, v in values.items() if k not in ("weight", "delay", "receptor_type")}
        ids = kernel.add_connections(model, src, tgt, values["weight"], values["delay"],
                                     values["receptor_type"], extra, params_given=given)
        if return_synapsecollection:
            made.setdefault(model.implementation, []).append(np.arange(ids.start, ids.stop))
    if return_synapsecollection:
        return SynapseCollection({k: np.concatenate(v) for k, v in made.items()})
    return None


class CollocatedSynapses:
    """Several synapse specifications for one ``Connect``: every pair the rule draws gets one
    connection of each (PyNEST's ``CollocatedSynapses``)."""

    def __init__(self, *syn_specs: dict[str, Any]) -> None:
        if not syn_specs or not all(isinstance(s, dict) for s in syn_specs):
            raise BadParameter("CollocatedSynapses takes one or more syn_spec dicts.")
        self.syn_specs = list(syn_specs)

    def __len__(self) -> int:
        return len(self.syn_specs)


def _syn_spec(syn_spec: str | dict[str, Any] | None) -> tuple[Any, dict[str, Any]]:
    """The synapse model of one specification and its checked keys."""
    syn: dict[str, Any] = {"synapse_model": syn_spec} if isinstance(syn_spec, str) else dict(
        syn_spec or {})
    model = kernel.synapse_model(syn.pop("synapse_model", "static_synapse"))
    for key in syn:
        if key in model.common:
            raise errors.NotImplemented(
                f"{model.name}: common property '{key}' cannot be given in syn_spec; set it "
                "with SetDefaults or CopyModel."
            )
        if key not in model.params:
            raise errors.UnaccessedDictionaryEntry(
                f"Unaccessed elements in syn_spec: {model.name} has no parameter '{key}'."
                f"{did_you_mean(key, model.params)} "
                f"Allowed in syn_spec: {', '.join(sorted(model.params))}."
            )
    return model, syn


def _syn_values(model: Any, syn: dict[str, Any], shape: tuple[int, ...], n: int,
                keep: np.ndarray | None) -> dict[str, np.ndarray]:
    """Per-connection values of every parameter of ``model`` (given or default), checked."""
    values = {}
    for key, p in model.params.items():
        given = syn.get(key, model.defaults[key])
        if p.kind == "int":
            arr = _values_for(key, given, shape, n, keep)
            probe = values_to_check(arr)
            fractional = probe != np.round(probe)
            if np.any(fractional):
                raise BadProperty(f"{model.name}: {key} must be an integer, got "
                                  f"{probe[fractional][0]}.")
            values[key] = as_dtype(arr, np.int64)
        else:
            values[key] = _values_for(key, given, shape, n, keep)
        if n and p.ge is not None and values_to_check(values[key]).min() < p.ge:
            raise BadProperty(f"{model.name}: {key} must be >= {p.ge:g}, got "
                              f"{values_to_check(values[key]).min()}.")
    return values


class SynapseCollection:
    """A set of connections; ``get``/``set`` work on numpy arrays (one value per connection)."""

    #: PyNEST's switch: print every connection, not the first and last 15 of a long one
    print_full = False

    def __init__(self, ids: dict[str, np.ndarray]) -> None:
        self._ids = {k: np.asarray(v, np.int64) for k, v in ids.items() if len(v)}
        self._kernel_token = kernel.layout_token  # a ResetKernel makes the collection empty
        self._n = sum(len(v) for v in self._ids.values())
        # per table: its row index (ConnectionTable.row_of) and the rows of these ids in it,
        # found again only when the table's rows moved (a closed loop sets every step)
        self._row_cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def _stale(self) -> bool:
        """True after ResetKernel or load: the connections no longer exist (get gives
        nothing and set does nothing, as in NEST)."""
        return self._kernel_token is not kernel.layout_token

    def __len__(self) -> int:
        return self._n

    def __iter__(self) -> Iterator[SynapseCollection]:
        for impl, ids in self._ids.items():
            for i in ids:
                yield SynapseCollection({impl: np.array([i])})

    def __getitem__(self, key: Any) -> SynapseCollection:
        flat = [(impl, i) for impl, ids in self._ids.items() for i in ids]
        picked = flat[key] if isinstance(key, slice) else (
            [flat[key]] if isinstance(key, (int, np.integer)) else [flat[k] for k in key])
        out: dict[str, list[int]] = {}
        for impl, i in picked:
            out.setdefault(impl, []).append(int(i))
        return SynapseCollection({k: np.array(v) for k, v in out.items()})

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SynapseCollection) and all(
            np.array_equal(self._ids.get(k, []), other._ids.get(k, []))
            for k in {*self._ids, *other._ids}
        )

    def __repr__(self) -> str:
        return f"SynapseCollection(size={len(self)})"

    def __str__(self) -> str:
        """PyNEST's table: source, target, synapse model, weight, delay (the first and last
        15 rows of a long collection unless ``print_full``)."""
        if len(self) == 0 or self._stale():
            return "The synapse collection does not contain any connections."
        cols = self.get(["source", "target", "synapse_model", "weight", "delay"], "numpy")
        width = (max(8, len(str(max(cols["source"]))) - 1),
                 max(8, len(str(max(cols["target"]))) - 1),
                 max(15, *(len(m) for m in cols["synapse_model"])), 8, 7)
        rows = [f"{s:>{width[0] - 1}d} {t:>{width[1]}d} {m:>{width[2]}s} {w:>#{width[3]}.4g} "
                f"{d:>#{width[4]}.4g}" for s, t, m, w, d in zip(*cols.values(), strict=True)]
        if len(rows) >= 35 and not self.print_full:
            rows = [*rows[:15], "\u22ee", *rows[-15:]]
        names = ("source", "target", "synapse model", "weight", "delay")
        header = " ".join(f"{n:^{w}}" for n, w in zip(names, width, strict=True))
        border = " ".join("-" * w for w in width)
        return "\n".join([header, border, *rows])

    def _rows(self) -> list[tuple[Any, np.ndarray]]:
        """(implementation, rows) of each table these connections are in (read-only)."""
        out = []
        for impl, ids in self._ids.items():
            table = kernel.tables[impl]
            table.finalize(kernel.n_nodes)
            row_of = table.row_of
            cached = self._row_cache.get(impl)
            if cached is None or cached[0] is not row_of:
                rows = table.rows(ids)
                rows.flags.writeable = False
                cached = self._row_cache[impl] = (row_of, rows)
            out.append((impl, cached[1]))
        return out

    def _column(self, key: str) -> np.ndarray | list[str]:
        parts: list[Any] = []
        for impl, rows in self._rows():
            table = kernel.tables[impl]
            c = table.cols
            if key == "source":
                parts.append(table.sources_of(rows))
            elif key == "target":
                parts.append(c["target"][rows].astype(np.int64))
            elif key == "delay":
                steps = table.values("delay", rows).astype(np.int64)
                parts.append(kernel.grid.delay_steps_to_ms(steps))
            elif key in ("receptor", "receptor_type"):
                parts.append(table.values("receptor", rows).astype(np.int64))
            elif key == "synapse_model":
                names = {m.synapse_id: m.name for m in kernel.synapse_models.values()}
                ids = table.values("synapse_id", rows)
                parts.append(np.array([names[int(s)] for s in ids], object))
            elif key == "port":
                parts.append(rows.astype(np.int64))
            elif key == "synapse_id":  # the model's id (NEST's synapse_modelid)
                parts.append(table.values("synapse_id", rows).astype(np.int64))
            elif key in ("target_thread", "thread"):  # NEST's vp of the target
                parts.append(kernel.vp_of(c["target"][rows].astype(np.int64)))
            elif key in c:
                parts.append(np.array(table.values(key, rows)))
            elif key in _common_keys(table):
                parts.append(_common_column(key, table.values("synapse_id", rows)))
            elif key in self._keys():  # a property of the other connections' models
                parts.append(np.full(len(rows), None, object))
            else:
                choices = self._keys()
                raise UnknownParameter(
                    f"connections have no property '{key}'.{did_you_mean(key, choices)}"
                )
        if not parts:
            return np.zeros(0)
        return np.concatenate(parts)

    def _keys(self, with_common: bool = True) -> list[str]:
        """Every property of these connections; ``with_common``: also their models' common
        properties (readable by name; NEST's ``get()`` of everything leaves them out)."""
        keys = ["source", "target", "synapse_model", "synapse_id", "weight", "delay", "receptor",
                "port", "target_thread"]
        for impl in self._ids:
            table = kernel.tables[impl]
            keys += [k for k in table.cols if k not in ("synapse_id", "source", "target",
                                                         "weight", "delay", "receptor")]
            if with_common:
                keys += list(_common_keys(table))
        return list(dict.fromkeys(keys))

    def get(self, keys: str | Sequence[str] | None = None, output: str = "") -> Any:
        """PyNEST's ``get``: one key → a list with a value per connection (the value itself
        for one connection); several keys → a dict of such lists; no key → every property.

        ``output="numpy"`` (spikesim's fast path) gives numpy arrays instead, for any number
        of connections, without converting to Python values; ``"json"`` a JSON string,
        ``"pandas"`` a DataFrame indexed by source. An empty collection gives ``{}`` (no key)
        or ``()``, as NEST.
        """
        check_output(output, (*FORMATS, "numpy"))
        if not (keys is None or isinstance(keys, str | Sequence)):
            raise TypeError("keys should be either a string or an iterable")
        names = self._keys(with_common=False) if keys is None else [keys] if isinstance(
            keys, str) else keys
        if len(self) == 0 or self._stale():
            if output == "pandas":
                import pandas

                return pandas.DataFrame()
            empty: Any = {} if keys is None else ()
            return to_json({}) if output == "json" else empty
        columns = {k: self._column(k) for k in names}
        if output != "numpy":
            columns = {k: self._plain(v) for k, v in columns.items()}
        result = columns[keys] if isinstance(keys, str) else columns
        if output == "json":
            return to_json(result)
        if output == "pandas":
            single = keys if isinstance(keys, str) else None
            return pandas_frame(result, self.get("source"), single, len(self))
        return result

    def _plain(self, arr: np.ndarray) -> Any:
        """A column as NEST gives it: a list of Python values, the value for one connection."""
        values = arr.tolist()
        return values[0] if len(self) == 1 else values

    def set(self, params: dict[str, Any] | Sequence[dict[str, Any]] | None = None,
            **kwargs: Any) -> None:
        """Set per-connection values: scalars, or arrays/lists with one value per connection."""
        if self._stale():
            return
        if isinstance(params, (list, tuple)):
            if len(params) != len(self):
                raise BadParameter(f"set: got {len(params)} dicts for {len(self)} connections.")
            keys = sorted({k for d in params for k in d})
            unknown = [k for k in keys if k not in self._keys()]
            if unknown:
                raise errors.UnaccessedDictionaryEntry(
                    f"Unaccessed elements in params: connections have no property "
                    f"'{unknown[0]}'.")
            if any(set(d) != set(keys) for d in params):
                raise BadParameter("set: every dict in the list must have the same keys.")
            updates = {k: [d[k] for d in params] for k in keys}
        else:
            updates = {**(params or {}), **kwargs}
        if "delay" in updates:
            kernel.check_not_in_run("SynapseCollection.set(delay=...)")
        n_total = len(self)
        offset = 0
        plans = []
        for impl, rows in self._rows():
            n = len(rows)
            sub = {}
            for key, value in updates.items():
                value = sprandom.evaluate(value, kernel.construction_generator, n)
                arr = np.asarray(value, dtype=np.float64)
                if arr.ndim == 0:
                    arr = np.full(n, float(arr))
                elif arr.shape != (n_total,):
                    raise errors.DimensionMismatch(
                        f"set: '{key}' needs one value or {n_total} values, got {arr.shape}."
                    )
                else:
                    arr = arr[offset:offset + n]
                sub[key] = arr
            plans.append((impl, rows, kernel.validate_connection_updates(impl, rows, sub)))
            offset += n
        for impl, rows, checked in plans:
            kernel.store_connection_updates(impl, rows, checked)

    def disconnect(self) -> None:
        """Delete these connections (PyNEST's ``SynapseCollection.disconnect``)."""
        kernel.check_not_in_run("SynapseCollection.disconnect")
        self._rows()  # every id is checked (raises for a deleted one) before any is removed
        for impl, ids in self._ids.items():
            kernel.tables[impl].remove(np.unique(ids), kernel.n_nodes)
        kernel.structure_dirty = True

    def sources(self) -> Iterator[int]:
        """Source node ids, one per connection."""
        return iter(self._column("source").tolist())

    def targets(self) -> Iterator[int]:
        """Target node ids, one per connection."""
        return iter(self._column("target").tolist())

    def __getattr__(self, name: str) -> Any:
        """PyNEST attribute access: ``conns.weight`` is ``conns.get("weight")``."""
        if name.startswith("_"):
            raise AttributeError(name)
        return self.get(name)

    def __setattr__(self, name: str, value: Any) -> None:
        """PyNEST attribute assignment: ``conns.weight = w`` is ``conns.set(weight=w)``."""
        if name.startswith("_"):
            object.__setattr__(self, name, value)
        else:
            self.set({name: value})


def _common_keys(table: Any) -> tuple[str, ...]:
    return tuple(k for m in kernel.synapse_models.values() for k in m.common
                 if kernel.tables.get(m.implementation) is table)


def _common_column(key: str, synapse_ids: np.ndarray) -> np.ndarray:
    by_id = {m.synapse_id: m for m in kernel.synapse_models.values()}
    return np.array([by_id[int(s)].common.get(key) for s in synapse_ids], dtype=object)


def GetConnections(
    source: NodeCollection | None = None, target: NodeCollection | None = None,
    synapse_model: str | None = None,
) -> SynapseCollection:
    """Connections from ``source`` to ``target`` (either may be None = all) of a model."""
    for name, nodes in (("source", source), ("target", target)):
        if nodes is not None and not isinstance(nodes, NodeCollection):
            raise TypeError(f"GetConnections: {name} must be a NodeCollection, got "
                            f"{type(nodes).__name__}.")
    if synapse_model is not None and not isinstance(synapse_model, str):
        raise TypeError(f"GetConnections: synapse_model must be a string, got "
                        f"{type(synapse_model).__name__}.")
    syn_id = kernel.synapse_model(synapse_model).synapse_id if synapse_model else None
    out = {}
    for impl, table in kernel.tables.items():
        table.finalize(kernel.n_nodes)
        c = table.cols
        mask = np.ones(len(table.conn_id), bool)
        if source is not None:
            s = np.asarray(source)
            if len(s) < 64 and len(table.conn_id) > 0:
                rows = np.concatenate([np.arange(table.ptr[g], table.ptr[g + 1]) for g in s]) \
                    if len(s) else np.zeros(0, np.int64)
                mask = np.zeros(len(table.conn_id), bool)
                mask[rows] = True
            else:
                mask &= np.isin(table.sources(), s)
        if target is not None:
            mask &= np.isin(c["target"], np.asarray(target))
        if syn_id is not None:
            mask &= table.equal("synapse_id", syn_id)
        rows = np.flatnonzero(mask)
        out[impl] = table.conn_id[rows]
    return SynapseCollection(out)


def weight_matrix(pre: NodeCollection, post: NodeCollection, synapse_model: str | None = None,
                  key: str = "weight", fill: float = 0.0) -> np.ndarray:
    """Matrix (len(pre), len(post)) of ``key`` (default the weight) of the connections from
    ``pre`` to ``post``; ``fill`` where there is none, the sum over multapses otherwise."""
    conns = GetConnections(pre, post, synapse_model)
    out = np.full((len(pre), len(post)), fill, dtype=np.float64)
    if not len(conns):
        return out
    values = np.atleast_1d(np.asarray(conns.get(key), dtype=np.float64))
    src = np.atleast_1d(conns.get("source"))
    tgt = np.atleast_1d(conns.get("target"))
    pre_ids, post_ids = np.asarray(pre), np.asarray(post)
    row = np.searchsorted(np.sort(pre_ids), src)
    row = np.argsort(pre_ids)[row]
    col = np.argsort(post_ids)[np.searchsorted(np.sort(post_ids), tgt)]
    seen = np.zeros(out.shape, bool)
    for r, c, v in zip(row, col, values, strict=True):
        out[r, c] = v if not seen[r, c] else out[r, c] + v
        seen[r, c] = True
    return out


_DISCONNECT_RULES = ("one_to_one", "all_to_all")
_ARGUMENTS = "Arguments must be either a SynapseCollection or two NodeCollections"


def Disconnect(*args: Any, conn_spec: str | dict[str, Any] | None = None,
               syn_spec: str | dict[str, Any] | None = None) -> None:
    """Delete connections (PyNEST's ``Disconnect``): those of a ``SynapseCollection``, or
    between ``pre`` and ``post`` by the rule ``one_to_one`` (default) or ``all_to_all``.

    For each (pre, post) pair the first connection made of the synapse model
    (``syn_spec``, default ``static_synapse``) is deleted, as in NEST; a pair without one
    raises :class:`~spikesim.errors.InexistentConnection` and nothing is deleted.
    """
    if len(args) == 1:
        if not isinstance(args[0], SynapseCollection):
            raise TypeError(_ARGUMENTS)
        if conn_spec is not None or syn_spec is not None:
            raise ValueError("When disconnecting with a SynapseCollection, conn_spec and "
                             "syn_spec cannot be specified")
        args[0].disconnect()
        return
    if len(args) != 2 or not all(isinstance(a, NodeCollection) for a in args):
        raise TypeError(_ARGUMENTS)
    pre, post = args
    spec = {"rule": conn_spec} if isinstance(conn_spec, str) else dict(conn_spec or {})
    rule = spec.pop("rule", "one_to_one")
    if rule not in _DISCONNECT_RULES or spec:
        raise BadProperty(f"Disconnect: conn_spec must be one of the rules "
                          f"{', '.join(_DISCONNECT_RULES)} with no other key, got {conn_spec!r}.")
    syn = {"synapse_model": syn_spec} if isinstance(syn_spec, str) else dict(syn_spec or {})
    if syn_spec and "synapse_model" not in syn:
        raise BadProperty("Disconnect: a syn_spec dict must name its 'synapse_model'.")
    name = syn.pop("synapse_model", "static_synapse")
    if syn:
        raise errors.NotImplemented(f"Disconnect: only 'synapse_model' selects connections; "
                                    f"got {', '.join(sorted(syn))} too.")
    model = kernel.synapse_model(name)
    kernel.check_not_in_run("Disconnect")
    sources = np.asarray(pre.tolist(), np.int64)
    targets = np.asarray(post.tolist(), np.int64)
    if rule == "one_to_one":
        if len(sources) != len(targets):
            raise BadProperty("Disconnect: one_to_one needs pre and post of the same size, got "
                              f"{len(sources)} and {len(targets)}.")
    else:
        sources, targets = np.repeat(sources, len(targets)), np.tile(targets, len(pre))
    table = kernel.tables[model.implementation]
    table.finalize(kernel.n_nodes)
    c = table.cols
    mine = np.flatnonzero(table.equal("synapse_id", model.synapse_id))
    keys = table.sources_of(mine) * (kernel.n_nodes + 1) + c["target"][mine]
    # rows are sorted by source, in creation order: the first row of a key is NEST's pick
    unique, first = np.unique(keys, return_index=True)
    wanted = sources * (kernel.n_nodes + 1) + targets
    pos = np.clip(np.searchsorted(unique, wanted), 0, max(len(unique) - 1, 0))
    found = (unique[pos] == wanted) if len(unique) else np.zeros(len(wanted), bool)
    if not found.all():
        k = int(np.flatnonzero(~found)[0])
        raise errors.InexistentConnection(
            "Deletion of connection is not possible because it does not exist: no "
            f"{name} connection from node {sources[k]} to node {targets[k]}.")
    table.remove(table.conn_id[mine[first[pos]]], kernel.n_nodes)
    kernel.structure_dirty = True
