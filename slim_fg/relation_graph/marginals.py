"""Relation marginals B(R_ij) by entity name: the output of SLiM's relation stage.

Input: entities and a relation prior (see :mod:`slim_fg.relation_graph.build`), or a built
:class:`~slim_fg.relation_graph.build.RelationGraph` and a BP result. Output:
:class:`RelationMarginals`, which answers ``belief(subject, obj)`` for any ordered pair of entity
names: the stored B(R_ij) for i < j, and its inverse (In <-> Contain, On <-> Support) for the
reversed pair. The particle filter's context potential and the view planner's co-occurrence term
(``1 - B(R_target,j = Disjoint)``) read these.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.build import (
    DEFAULT_GRAPH_CONFIG,
    Entity,
    RelationGraph,
    RelationGraphConfig,
    RelationPrior,
    build_relation_graph,
)
from slim_fg.relation_graph.clamping import room_clamped_beliefs
from slim_fg.relation_graph.loopy_bp import BPConfig, BPResult, run_loopy_bp
from slim_fg.relation_graph.placement import PlacementPrior
from slim_fg.relation_graph.relations import N_RELATIONS, RELATIONS, Relation, invert_distribution

__all__ = ["RelationMarginals", "infer_relation_marginals", "marginals_from_bp", "pair_key"]

#: Separator of the two entity names in a pair key (``"cup|coffee table"``).
PAIR_SEPARATOR = "|"


def pair_key(subject: str, obj: str) -> str:
    """Canonical JSON key of an ordered entity pair: ``"<subject>|<object>"``."""
    return f"{subject}{PAIR_SEPARATOR}{obj}"


@dataclass(frozen=True, eq=False)
class RelationMarginals:
    """Marginal relation beliefs for every pair of entities.

    Attributes
    ----------
    entities : tuple of Entity, length N
        In graph order.
    pairs : ndarray of intp, shape (P, 2)
        Entity indices ``(i, j)``, i < j, of each stored belief.
    beliefs : ndarray of float64, shape (P, 6)
        ``beliefs[v]`` is B(R_ij) for ``pairs[v]``, ``RELATIONS`` order; rows sum to 1.
    iterations : int
        BP iterations used (0 if not from BP).
    converged : bool
        Whether BP met its tolerance.
    prior_name : str
        Name of the knowledge base the unary factors came from.
    bp_config : BPConfig or None
        The BP settings used.
    """

    entities: tuple[Entity, ...]
    pairs: NDArray[np.intp]
    beliefs: NDArray[np.float64]
    iterations: int = 0
    converged: bool = True
    prior_name: str = "prior"
    bp_config: BPConfig | None = None
    _index: dict[str, int] = field(default_factory=dict, repr=False)
    _lookup: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 0), np.int64), repr=False)

    def __post_init__(self) -> None:
        n = len(self.entities)
        b = np.asarray(self.beliefs)
        if b.ndim != 2 or b.shape[1] != N_RELATIONS or b.shape[0] != self.pairs.shape[0]:
            raise ValueError(
                f"beliefs must have shape (n_pairs={self.pairs.shape[0]}, 6), got {b.shape}"
            )
        if not self._index:
            object.__setattr__(self, "_index", {e.name: k for k, e in enumerate(self.entities)})
        if len(self._index) != n:
            raise ValueError("entity names must be unique")
        lookup = np.full((n, n), -1, dtype=np.int64)
        lookup[self.pairs[:, 0], self.pairs[:, 1]] = np.arange(self.pairs.shape[0])
        object.__setattr__(self, "_lookup", lookup)

    @property
    def names(self) -> tuple[str, ...]:
        """Entity names in graph order."""
        return tuple(e.name for e in self.entities)

    def _idx(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"no entity named {name!r}; entities: {', '.join(self.names)}") from None

    def belief(self, subject: str, obj: str) -> NDArray[np.float64]:
        """B(R_subject,obj): the relation of ``subject`` to ``obj``, shape (6,), ``RELATIONS`` order.

        For a pair stored the other way round this is the inverse of the stored belief
        (``belief("table", "cup")[Support] == belief("cup", "table")[On]``).

        Raises
        ------
        KeyError
            If a name is not an entity.
        ValueError
            If ``subject == obj``.
        """
        i, j = self._idx(subject), self._idx(obj)
        if i == j:
            raise ValueError(f"belief needs two different entities, got {subject!r} twice")
        if i < j:
            return self.beliefs[self._lookup[i, j]].copy()
        return np.asarray(invert_distribution(self.beliefs[self._lookup[j, i]]), dtype=np.float64)

    def with_rows(self, subject: str, rows: Mapping[str, NDArray[np.float64]]) -> RelationMarginals:
        """A copy whose B(R_subject,obj) is ``rows[obj]`` (6,) for every ``obj`` in ``rows``
        (stored inverted where the pair is kept the other way round); the rest unchanged."""
        beliefs = self.beliefs.copy()
        i = self._idx(subject)
        for obj, row in rows.items():
            j = self._idx(obj)
            if i == j:
                raise ValueError(f"with_rows needs two different entities, got {subject!r} twice")
            vec = np.asarray(row, dtype=np.float64).reshape(N_RELATIONS)
            if i < j:
                beliefs[self._lookup[i, j]] = vec
            else:
                beliefs[self._lookup[j, i]] = invert_distribution(vec)
        return RelationMarginals(
            self.entities, self.pairs, beliefs, self.iterations, self.converged, self.prior_name,
            self.bp_config,
        )

    def table(self, target: str | None = None) -> list[tuple[str, str, NDArray[np.float64]]]:
        """Rows ``(subject, object, belief (6,))``, one per pair, in graph order.

        Parameters
        ----------
        target : str, optional
            Only pairs with this entity, always as the subject (``belief(target, other)``).
        """
        names = self.names
        if target is None:
            return [(names[i], names[j], self.beliefs[v].copy()) for v, (i, j) in enumerate(self.pairs)]
        t = self._idx(target)
        return [(target, names[k], self.belief(target, names[k])) for k in range(len(names)) if k != t]

    def to_json(self, target: str | None = None) -> dict[str, Any]:
        """JSON-ready dict: entities, relation order, BP diagnostics and marginals by pair key.

        ``"marginals"`` maps :func:`pair_key` ``"subject|object"`` to the 6 probabilities.
        """
        return {
            "kb": self.prior_name,
            "relations": list(RELATIONS),
            "entities": [
                {"name": e.name, "class": e.class_name, "category": e.category} for e in self.entities
            ],
            "bp": {
                "iterations": int(self.iterations),
                "converged": bool(self.converged),
                "config": None if self.bp_config is None else {
                    "schedule": self.bp_config.schedule,
                    "damping": self.bp_config.damping,
                    "tol": self.bp_config.tol,
                    "max_iter": self.bp_config.max_iter,
                },
            },
            "marginals": {pair_key(s, o): [float(x) for x in b] for s, o, b in self.table(target)},
        }


class InstanceMarginals:
    """Relation marginals of instances, answered by their classes' marginals.

    The search builds one relation graph over the distinct classes of a scene (the target's
    class, the landmarks' classes, the rooms' classes): the commonsense prior is class-level, and
    repeated instances (three counters, two sinks) made BP's answer depend on the schedule. Every
    instance then inherits its class's relations: B(R_sink1,kitchen) = B(R_sink,kitchen). Two
    instances of one class are taken as unrelated (Disjoint), so they never couple in the
    particle filter's context potential.

    Parameters
    ----------
    classes : the class-level marginals (entity names are class names).
    class_of : instance name (scene object or room id) -> its class, a name of ``classes``.
    placement : the target's placement prior (P(room), P(support | room)), if the relation stage
        made one (:mod:`slim_fg.relation_graph.scene_marginals`).
    """

    def __init__(
        self,
        classes: RelationMarginals,
        class_of: Mapping[str, str],
        placement: PlacementPrior | None = None,
    ) -> None:
        known = set(classes.names)
        missing = sorted({c for c in class_of.values() if c not in known})
        if missing:
            raise ValueError(
                f"class_of names classes {missing} that are not entities of the marginals "
                f"({', '.join(sorted(known))})"
            )
        self.classes = classes
        self.class_of = dict(class_of)
        self.entities = tuple(self.class_of)
        self.placement = placement

    @property
    def names(self) -> tuple[str, ...]:
        """Instance names."""
        return self.entities

    def belief(self, subject: str, obj: str) -> NDArray[np.float64]:
        """B(R_subject,obj) (6,) in RELATIONS order, from the two instances' classes."""
        for name in (subject, obj):
            if name not in self.class_of:
                raise KeyError(f"unknown instance {name!r}; known: {', '.join(self.entities)}")
        a, b = self.class_of[subject], self.class_of[obj]
        if a == b:
            disjoint = np.zeros(N_RELATIONS)
            disjoint[Relation.DISJOINT] = 1.0
            return disjoint
        return self.classes.belief(a, b)


def marginals_from_bp(graph: RelationGraph, result: BPResult) -> RelationMarginals:
    """Wrap a BP result on ``graph.compiled`` as :class:`RelationMarginals`."""
    beliefs = np.asarray(result.stacked(), dtype=np.float64).reshape(graph.n_variables, N_RELATIONS)
    return RelationMarginals(
        graph.entities, graph.pairs, beliefs, result.iterations, result.converged,
        graph.prior_name, result.config,
    )


def infer_relation_marginals(
    entities: Sequence[Entity | str],
    kb: RelationPrior,
    bp_config: BPConfig | None = None,
    *,
    graph_config: RelationGraphConfig = DEFAULT_GRAPH_CONFIG,
    clamp_room_of: str | None = None,
) -> RelationMarginals:
    """Build the relation graph for ``entities`` from ``kb`` and run loopy BP on it.

    Parameters
    ----------
    entities : sequence of Entity or str
        Objects and rooms (class phrases allowed, see
        :func:`~slim_fg.relation_graph.build.make_entities`).
    kb : RelationPrior
        Relation prior, e.g. ``load_knowledge_base()``.
    bp_config : BPConfig, optional
        Default: the engine's default ``BPConfig()`` (sequential schedule, tol 1e-9), which
        converges in a few sweeps on SLiM graphs.
    graph_config : RelationGraphConfig
        Consistency eps and unary floor.
    clamp_room_of : str, optional
        An object entity whose room is clamped case by case and the BP runs mixed by their
        Bethe partition functions (:mod:`slim_fg.relation_graph.clamping`; one BP run per room
        plus one). The search clamps its target's room. None (default): one plain BP run.

    Returns
    -------
    RelationMarginals

    Warns
    -----
    ConvergenceWarning
        If BP does not converge.
    """
    graph = build_relation_graph(entities, kb, graph_config)
    config = bp_config if bp_config is not None else BPConfig()
    if clamp_room_of is not None:
        mixed = room_clamped_beliefs(graph, clamp_room_of, config)  # each run warns itself
        return RelationMarginals(
            graph.entities, graph.pairs, mixed.beliefs, mixed.iterations, mixed.converged,
            graph.prior_name, config,
        )
    return marginals_from_bp(graph, run_loopy_bp(graph.compiled, config, log_z=False))
