"""Room clamping: BP conditioned on each room of one object, mixed by the Bethe partition function.

Input: a :class:`~slim_fg.relation_graph.build.RelationGraph`, the name of an object entity and a
:class:`~slim_fg.relation_graph.loopy_bp.BPConfig`. Output: :class:`ClampedBeliefs`, the mixed
pair beliefs ``(P, 6)`` and the weight of each case.

Why. The triplet factors make an object's room a choice among exclusive modes (F_LC: an object In
two rooms is inconsistent), and loopy BP settles in one mode (or in "no room"): with the bundled
KB the laptop is In bedroom 0.578 and In living room 0.584 before BP, and on a laptop / bed / sofa
graph BP answers 0.96 / 0.00 where exact inference gives 0.67 / 0.30
(tests/test_relation_clamping.py); on the apartment's classes it puts the laptop in no room.

How (Weller & Jebara, "Clamping variables and approximate inference", NIPS 2014). The object's
room relations are clamped to each case c: In room k and Disjoint with every other room, for each
room k, and Disjoint with all rooms ("none"). BP on each clamped graph gives beliefs B_c and a
Bethe log partition function; the case weight is

    w_c  proportional to  Z_B(c) * prod_v F_CS(v, x_v(c)),

the Bethe estimate of the case's share of the original partition function (the clamped unaries
are indicators, so the original unary values of the clamped states multiply back in). The mixed
beliefs are ``sum_c w_c B_c``; on a tree they are exact. Cost: one BP run per case (rooms + 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import InconsistentEvidenceError
from slim_fg.relation_graph.build import RelationGraph
from slim_fg.relation_graph.loopy_bp import BPConfig, run_loopy_bp
from slim_fg.relation_graph.relations import N_RELATIONS, Relation

__all__ = ["ClampedBeliefs", "room_clamped_beliefs"]

#: Cases whose weight is below this share of the total get weight 0 in the mixture (they are
#: still run: their weight is only known from their own BP run).
MIN_CASE_WEIGHT = 1e-6


@dataclass(frozen=True)
class ClampedBeliefs:
    """Mixture of the clamped BP runs.

    Attributes
    ----------
    beliefs : (P, 6) mixed pair beliefs, rows sum to 1, graph variable order.
    cases : room entity name of each case (``None``: In no room), in run order.
    weights : (C,) mixture weight of each case (sums to 1; 0 for cases not run).
    iterations : BP iterations over all runs.
    converged : every run met its tolerance.
    """

    beliefs: NDArray[np.float64]
    cases: tuple[str | None, ...]
    weights: NDArray[np.float64]
    iterations: int
    converged: bool


def _in_state(subject: int, room: int) -> int:
    """State of variable R_{min,max} that means "subject In room" (Contain when the room comes first)."""
    return int(Relation.IN) if subject < room else int(Relation.CONTAIN)


def room_clamped_beliefs(
    graph: RelationGraph, subject: str, config: BPConfig | None = None
) -> ClampedBeliefs:
    """Beliefs of ``graph`` with the room of object ``subject`` clamped case by case (module doc).

    Raises
    ------
    KeyError
        If ``subject`` is not an entity of the graph.
    ValueError
        If ``subject`` is a room, or the graph has no room.
    """
    config = config if config is not None else BPConfig()
    t = graph.entity_index(subject)
    if graph.entities[t].is_room:
        raise ValueError(f"room clamping needs an object entity, {subject!r} is a room")
    rooms = [k for k, e in enumerate(graph.entities) if e.is_room]
    if not rooms:
        raise ValueError(f"room clamping needs rooms in the graph; it has none ({', '.join(graph.names)})")
    variables = [graph.variable_index(t, r) for r in rooms]
    disjoint = int(Relation.DISJOINT)
    cases: list[str | None] = [graph.entities[r].name for r in rooms] + [None]
    states = []
    for c in range(len(rooms) + 1):
        states.append([_in_state(t, r) if k == c else disjoint for k, r in enumerate(rooms)])
    with np.errstate(divide="ignore"):
        log_prior = np.array([
            float(np.sum(np.log(graph.unary[variables, s]))) for s in states
        ])
    log_z = np.full(len(cases), -np.inf)
    runs: dict[int, NDArray[np.float64]] = {}
    iterations = 0
    converged = True
    for c, s in enumerate(states):
        if not np.isfinite(log_prior[c]):
            continue
        unary = graph.unary.copy()
        unary[variables] = 0.0
        unary[variables, s] = 1.0
        try:
            result = run_loopy_bp(graph.with_unary(unary).compiled, config)
        except InconsistentEvidenceError:
            continue  # the case contradicts the hard-zero entries: weight 0
        log_z[c] = result.log_z + log_prior[c]
        runs[c] = np.asarray(result.stacked(), dtype=np.float64)
        iterations += result.iterations
        converged = converged and result.converged
    if not runs:
        raise InconsistentEvidenceError(f"no room of {subject!r} is consistent with the graph")
    weights = np.exp(log_z - log_z.max())
    weights[weights < MIN_CASE_WEIGHT * weights.sum()] = 0.0
    weights /= weights.sum()
    mixed = np.zeros((graph.n_variables, N_RELATIONS))
    for c, b in runs.items():
        mixed += weights[c] * b
    mixed /= mixed.sum(axis=1, keepdims=True)
    return ClampedBeliefs(mixed, tuple(cases), weights, iterations, converged)
