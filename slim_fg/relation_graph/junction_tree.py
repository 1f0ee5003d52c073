"""Exact marginals and log partition function by a junction tree built from an elimination order.

Input: :class:`~slim_fg.relation_graph.compiled.CompiledFactorGraph`.
Output: :class:`JunctionTreeResult`: one normalised marginal ``(card_i,)`` per variable and
``log Z`` (natural log of the sum over all joint states of the product of the factor tables).

The cost is set by the treewidth, not by the number of variables: eliminating variable ``v``
(greedy min-fill or min-weight order on the graph whose edges join variables sharing a factor)
makes the clique ``{v} + its remaining neighbours``, and the largest clique's table
(:attr:`EliminationOrder.max_clique_states` entries) is what must fit in memory. The tree has one
clique per variable; its parent is the clique of the first-eliminated neighbour. One upward pass
(sum out ``v``) and one downward pass (Hugin division, ``0/0 = 0``) give every marginal; clique
tables are built one at a time and dropped, so memory is the largest clique plus the separator
messages. Messages are normalised as they go and their log normalisers summed into ``log Z``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SizeLimitError
from slim_fg.relation_graph.compiled import CompiledFactorGraph

__all__ = [
    "MAX_CLIQUE_STATES",
    "EliminationOrder",
    "JunctionTreeResult",
    "elimination_order",
    "junction_tree",
]

#: Largest clique table the junction tree builds (entries; float64, so 8x bytes: 0.8 GB).
MAX_CLIQUE_STATES = 10**8

HEURISTICS = ("min-fill", "min-weight")


@dataclass(frozen=True)
class EliminationOrder:
    """A variable elimination order and the cliques it makes.

    ``order[k]`` is the k-th variable eliminated; ``cliques[k]`` its clique (``order[k]`` first,
    then its neighbours at that time, ascending); ``parents[k]`` the position in ``order`` of the
    clique it sends its message to (-1 for the last clique of a connected component).
    """

    order: tuple[int, ...]
    cliques: tuple[tuple[int, ...], ...]
    parents: tuple[int, ...]
    clique_states: tuple[float, ...]
    heuristic: str

    @property
    def max_clique_states(self) -> float:
        """Entries of the largest clique table (1 for a graph without variables)."""
        return max(self.clique_states, default=1.0)

    @property
    def treewidth(self) -> int:
        """Largest clique size minus one (the width of this order; -1 without variables)."""
        return max((len(c) for c in self.cliques), default=0) - 1


@dataclass(frozen=True)
class JunctionTreeResult:
    """Exact marginals ``(card_i,)`` in variable-index order, ``log Z`` and the order used."""

    marginals: list[NDArray[np.float64]]
    log_partition: float
    order: EliminationOrder


def _interaction_graph(graph: CompiledFactorGraph) -> list[set[int]]:
    adj: list[set[int]] = [set() for _ in range(graph.n_variables)]
    for scope, _ in graph.factors():
        for v in scope:
            adj[v].update(scope)
    for v, nbrs in enumerate(adj):
        nbrs.discard(v)
    return adj


def _greedy_order(
    graph: CompiledFactorGraph, heuristic: str, max_states: float
) -> tuple[list[int], list[tuple[int, ...]]] | float:
    """Greedy order; stops early and returns the offending clique's size above ``max_states``."""
    adj = _interaction_graph(graph)
    logc = np.log(graph.cardinalities.astype(np.float64))
    log_max = math.log(max_states) + 1e-9

    def cost(v: int) -> tuple[float, float, int]:
        nbrs = adj[v]
        weight = float(logc[v] + sum(logc[u] for u in nbrs))
        if heuristic == "min-weight":
            return (weight, 0.0, v)
        fill = sum(1 for a in nbrs for b in nbrs if a < b and b not in adj[a])
        return (float(fill), weight, v)

    scores = {v: cost(v) for v in range(graph.n_variables)}
    order: list[int] = []
    cliques: list[tuple[int, ...]] = []
    while scores:
        v = min(scores, key=scores.__getitem__)
        nbrs = adj[v]
        weight = float(logc[v] + sum(logc[u] for u in nbrs))
        if weight > log_max:
            return math.exp(weight)
        order.append(v)
        cliques.append((v, *sorted(nbrs)))
        dirty = set(nbrs)
        for a in nbrs:
            adj[a].discard(v)
            adj[a].update(nbrs - {a})
        for a in nbrs:
            dirty |= adj[a]
        del scores[v]
        adj[v] = set()
        for u in dirty:
            if u in scores:
                scores[u] = cost(u)
    return order, cliques


def elimination_order(
    graph: CompiledFactorGraph,
    heuristic: str = "best",
    max_states: float = MAX_CLIQUE_STATES,
) -> EliminationOrder:
    """Greedy elimination order: ``"min-fill"``, ``"min-weight"`` or ``"best"`` (the one of the two
    whose largest clique is smaller).

    Raises
    ------
    SizeLimitError
        If every tried order needs a clique table above ``max_states`` entries (found while
        ordering, before any table is allocated).
    ValueError
        For an unknown heuristic.
    """
    if heuristic not in (*HEURISTICS, "best"):
        raise ValueError(f"heuristic must be one of {', '.join((*HEURISTICS, 'best'))}, got {heuristic!r}")
    tried = HEURISTICS if heuristic == "best" else (heuristic,)
    found: list[EliminationOrder] = []
    too_big: list[float] = []
    cards = graph.cardinalities.astype(np.float64)
    for name in tried:
        res = _greedy_order(graph, name, max_states)
        if isinstance(res, float):
            too_big.append(res)
            continue
        order, cliques = res
        position = {v: k for k, v in enumerate(order)}
        parents = tuple(min((position[u] for u in c[1:]), default=-1) for c in cliques)
        states = tuple(float(np.prod(cards[list(c)])) for c in cliques)
        found.append(EliminationOrder(tuple(order), tuple(cliques), parents, states, name))
    if not found:
        raise SizeLimitError(
            f"exact inference: the {graph.n_variables}-variable graph's greedy {' / '.join(tried)} "
            f"elimination order reaches a clique table of {min(too_big):.3g} states, above "
            f"the limit of {max_states:.3g} (slim_fg.relation_graph.junction_tree."
            "MAX_CLIQUE_STATES); use loopy BP (slim-fg fg solve --method bp) for this graph"
        )
    return min(found, key=lambda o: (o.max_clique_states, sum(o.clique_states)))


def _expand(table: NDArray[np.float64], scope: tuple[int, ...], clique: tuple[int, ...]) -> NDArray[np.float64]:
    """``table`` (axes = ``scope``) transposed and reshaped to broadcast over ``clique``'s axes."""
    axis = {v: k for k, v in enumerate(clique)}
    perm = sorted(range(len(scope)), key=lambda k: axis[scope[k]])
    shape = [1] * len(clique)
    for k in perm:
        shape[axis[scope[k]]] = table.shape[k]
    return np.transpose(table, perm).reshape(shape)


def _marginalise(table: NDArray[np.float64], clique: tuple[int, ...], keep: tuple[int, ...]) -> NDArray[np.float64]:
    """Sum ``table`` (axes = ``clique``) onto ``keep`` (a subset, in ``keep``'s order)."""
    drop = tuple(k for k, v in enumerate(clique) if v not in keep)
    out = table.sum(axis=drop)
    rest = [v for v in clique if v in keep]
    return np.transpose(out, [rest.index(v) for v in keep])


def _normalised(msg: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """``msg`` divided by its sum, in place, and the log of the sum (``-inf`` if not positive)."""
    z = float(msg.sum())
    if not z > 0:
        return msg, -math.inf
    msg /= z
    return msg, math.log(z)


def junction_tree(graph: CompiledFactorGraph, max_states: float = MAX_CLIQUE_STATES) -> JunctionTreeResult:
    """Exact marginals and ``log Z`` (``-inf`` when no joint state has positive weight).

    Raises
    ------
    SizeLimitError
        If the elimination order needs a clique table above ``max_states`` entries.
    """
    eo = elimination_order(graph, max_states=max_states)
    n = graph.n_variables
    position = {v: k for k, v in enumerate(eo.order)}
    assigned: list[list[tuple[tuple[int, ...], NDArray[np.float64]]]] = [[] for _ in range(n)]
    log_z = 0.0
    for scope, table in graph.factors():
        peak = float(np.max(table)) if table.size else 0.0
        if not peak > 0:
            log_z = -math.inf
            continue
        log_z += math.log(peak)
        home = min(position[v] for v in scope) if scope else None
        if home is not None:
            assigned[home].append((scope, table / peak))
    children: list[list[int]] = [[] for _ in range(n)]
    for k, p in enumerate(eo.parents):
        if p >= 0:
            children[p].append(k)
    up: list[NDArray[np.float64]] = [np.ones(0)] * n
    down: list[NDArray[np.float64] | None] = [None] * n

    def clique_table(k: int, with_down: bool) -> NDArray[np.float64]:
        clique = eo.cliques[k]
        shape = tuple(int(graph.cardinalities[v]) for v in clique)
        t = np.ones(shape)
        for scope, table in assigned[k]:  # in place: one clique-sized table at a time
            t *= _expand(table, scope, clique)
        for c in children[k]:
            t *= _expand(up[c], eo.cliques[c][1:], clique)
        msg = down[k]
        if with_down and msg is not None:
            t *= _expand(msg, clique[1:], clique)
        return t

    for k in range(n):  # upward: children are eliminated before their parents
        # a root's clique is its variable alone: the sum is its component's last normaliser
        m, lz = _normalised(clique_table(k, with_down=False).sum(axis=0))
        up[k] = m
        log_z += lz
    marginals: list[NDArray[np.float64]] = [np.ones(0)] * n
    if not math.isfinite(log_z):
        return JunctionTreeResult(
            [np.full(int(c), np.nan) for c in graph.cardinalities], -math.inf, eo)
    for k in reversed(range(n)):  # downward, Hugin: separator marginal / upward message
        clique = eo.cliques[k]
        t, _ = _normalised(clique_table(k, with_down=True))
        marginals[eo.order[k]] = _marginalise(t, clique, (clique[0],))
        for c in children[k]:
            sep = eo.cliques[c][1:]
            num = _marginalise(t, clique, sep)
            ratio = np.divide(num, up[c], out=np.zeros_like(num), where=up[c] > 0)
            down[c], _ = _normalised(ratio)
        down[k] = None
    return JunctionTreeResult(marginals, log_z, eo)
