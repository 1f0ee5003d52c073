"""Build SLiM's relation factor graph: entities + commonsense prior -> :class:`RelationGraph`.

Input: a sequence of entities (objects and rooms, :class:`Entity` or class phrases) and a
relation prior ``kb`` (anything with ``distribution(subject_class, object_class) -> (6,)``, e.g.
:class:`slim_fg.knowledge_base.store.KnowledgeBase`). Output: :class:`RelationGraph`, holding

* one 6-state variable ``R_<i>_<j>`` per unordered entity pair i < j (entity indices in input
  order, variables in lexicographic order of (i, j)): the relation of entity i to entity j;
* one unary factor F_CS per variable: the prior's distribution for the two classes, with the
  relations that the entity kinds exclude (:func:`~slim_fg.relation_graph.consistency_factor.
  kind_mask`) set to 0;
* one triplet factor F_LC per i < j < k over ``(R_ij, R_ik, R_jk)``: the one shared
  :func:`~slim_fg.relation_graph.consistency_factor.consistency_table` (eps for inconsistent
  triples);

both as a :class:`~slim_fg.relation_graph.compiled.CompiledFactorGraph` built on the fast path
(stacked arrays, one shared triplet table, no per-factor Python objects) and, on request, as a
pgmpy ``FactorGraph`` with one ``DiscreteFactor`` per factor. Factor order (both forms): all
unary factors in variable order, then the triplet factors in lexicographic order of (i, j, k),
as in the libDAI reference graphs.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slim_fg.errors import KnowledgeBaseError
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.consistency_factor import (
    DEFAULT_EPS,
    consistency_table,
    pair_kind_masks,
)
from slim_fg.relation_graph.relations import N_RELATIONS, RELATIONS

if TYPE_CHECKING:  # pragma: no cover
    from pgmpy.models import FactorGraph

    from slim_fg.vocabulary import Vocabulary

__all__ = [
    "Entity",
    "RelationGraph",
    "RelationGraphConfig",
    "RelationPrior",
    "build_relation_graph",
    "make_entities",
]

_LOG = logging.getLogger(__name__)


@runtime_checkable
class RelationPrior(Protocol):
    """What :func:`build_relation_graph` needs from a knowledge base."""

    def distribution(self, subject_class: str, object_class: str) -> ArrayLike:
        """Prior over the 6 relations (``RELATIONS`` order) of ``subject_class`` to ``object_class``."""
        ...


@dataclass(frozen=True)
class Entity:
    """One object or room instance in the relation graph.

    Parameters
    ----------
    name : str
        Unique name within the graph (``"cup"``, ``"cup#2"``); marginals are looked up by it.
    class_name : str
        Class passed to the prior's ``distribution`` (a canonical vocabulary name).
    category : {"object", "room"}
        Entity kind; decides which relations the pair may take (kind masks).
    """

    name: str
    class_name: str
    category: Literal["object", "room"] = "object"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"Entity.name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.class_name, str) or not self.class_name.strip():
            raise ValueError(f"Entity.class_name must be a non-empty string, got {self.class_name!r}")
        if self.category not in ("object", "room"):
            raise ValueError(
                f"Entity {self.name!r}: category must be 'object' or 'room', got {self.category!r}"
            )

    @property
    def is_room(self) -> bool:
        """True for rooms."""
        return self.category == "room"


@dataclass(frozen=True)
class RelationGraphConfig:
    """Settings of :func:`build_relation_graph`.

    Parameters
    ----------
    consistency_eps : float
        F_LC value of inconsistent triples, in [0, 1). Default 1e-6, as the reference graphs.
    unary_floor : float
        Added to every kind-allowed entry of F_CS before normalising, >= 0. Default 0 (the prior
        as is). Kind-excluded relations stay exactly 0.
    """

    consistency_eps: float = DEFAULT_EPS
    unary_floor: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.consistency_eps, int | float) and 0.0 <= self.consistency_eps < 1.0):
            raise ValueError(
                f"RelationGraphConfig.consistency_eps must be in [0, 1), got {self.consistency_eps!r}"
            )
        if not (isinstance(self.unary_floor, int | float) and np.isfinite(self.unary_floor)
                and self.unary_floor >= 0.0):
            raise ValueError(
                f"RelationGraphConfig.unary_floor must be a finite number >= 0, got {self.unary_floor!r}"
            )


DEFAULT_GRAPH_CONFIG = RelationGraphConfig()


@dataclass(frozen=True, eq=False)
class RelationGraph:
    """The SLiM relation factor graph for a set of entities.

    Attributes
    ----------
    entities : tuple of Entity, length N
        In index order.
    pairs : ndarray of intp, shape (P, 2)
        ``pairs[v] = (i, j)``, i < j: entity indices of variable ``v`` (lexicographic order).
    variable_names : tuple of str, length P
        ``"R_<i>_<j>"``.
    unary : ndarray of float64, shape (P, 6)
        F_CS tables (rows sum to 1; kind-excluded relations are 0).
    triplets : ndarray of int64, shape (T, 3)
        Variable indices ``(R_ij, R_ik, R_jk)`` of each F_LC factor, i < j < k lexicographic.
    consistency : ndarray of float64, shape (6, 6, 6)
        The shared F_LC table ``T[R_ij, R_ik, R_jk]``.
    compiled : CompiledFactorGraph
        Flat-array form for :func:`~slim_fg.relation_graph.loopy_bp.run_loopy_bp`.
    prior_name : str
        Name of the prior (the KB's ``name`` attribute, else its type name).
    """

    entities: tuple[Entity, ...]
    pairs: NDArray[np.intp]
    variable_names: tuple[str, ...]
    unary: NDArray[np.float64]
    triplets: NDArray[np.int64]
    consistency: NDArray[np.float64]
    compiled: CompiledFactorGraph
    prior_name: str = "prior"
    _index: dict[str, int] = field(default_factory=dict, repr=False)

    @property
    def n_entities(self) -> int:
        """Number of entities N."""
        return len(self.entities)

    @property
    def n_variables(self) -> int:
        """Number of pair variables, N (N - 1) / 2."""
        return len(self.variable_names)

    @property
    def n_factors(self) -> int:
        """Number of factors: one F_CS per variable plus one F_LC per triple."""
        return self.n_variables + int(self.triplets.shape[0])

    @property
    def names(self) -> tuple[str, ...]:
        """Entity names in index order."""
        return tuple(e.name for e in self.entities)

    def entity_index(self, name: str) -> int:
        """Index of the entity called ``name``.

        Raises
        ------
        KeyError
            If there is no such entity; the message lists the names.
        """
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"no entity named {name!r}; entities: {', '.join(self.names)}") from None

    def variable_index(self, i: int, j: int) -> int:
        """Index of the variable of entity pair {i, j} (either order, i != j)."""
        n = self.n_entities
        if not (0 <= i < n and 0 <= j < n) or i == j:
            raise ValueError(f"need two different entity indices in 0..{n - 1}, got {i} and {j}")
        a, b = (i, j) if i < j else (j, i)
        return a * (2 * n - a - 1) // 2 + (b - a - 1)

    def variable_entities(self) -> dict[str, tuple[str, str]]:
        """``{"R_<i>_<j>": (name_i, name_j)}`` for every variable."""
        names = self.names
        return {v: (names[int(i)], names[int(j)]) for v, (i, j) in zip(self.variable_names, self.pairs)}

    def with_unary(self, unary: NDArray[np.float64]) -> RelationGraph:
        """The same graph with other F_CS tables ``unary`` (P, 6) (e.g. evidence), recompiled."""
        unary = np.asarray(unary, dtype=np.float64)
        if unary.shape != self.unary.shape:
            raise ValueError(f"unary must have shape {self.unary.shape}, got {unary.shape}")
        compiled = _compile(self.variable_names, unary, self.triplets, self.consistency)
        return replace(self, unary=unary, compiled=compiled)

    @cached_property
    def factor_graph(self) -> FactorGraph:
        """The pgmpy ``FactorGraph`` (one ``DiscreteFactor`` per F_CS and F_LC), built on first use.

        Variables are named like :attr:`variable_names`. Building it creates one Python object
        per factor (about 21 000 at 50 entities), so it is only made when asked for.
        """
        return self.compiled.to_pgmpy()


def make_entities(
    entities: Sequence[Entity | str], vocabulary: Vocabulary | None = None
) -> tuple[Entity, ...]:
    """Turn class phrases into :class:`Entity` objects; check that names are unique.

    A string is a class phrase (any vocabulary phrase, spaces or underscores); its entity is
    named by the canonical class name, and repeated classes are numbered ``"cup"``, ``"cup#2"``,
    ... :class:`Entity` objects are kept, their ``class_name`` canonicalised when the vocabulary knows it.

    Raises
    ------
    VocabularyError
        If a phrase names no class.
    ValueError
        If two entities have the same name, or fewer than 2 entities are given.
    """
    out: list[Entity] = []
    seen: dict[str, int] = {}
    vocab = vocabulary
    for e in entities:
        if isinstance(e, Entity):
            ent = e
            if vocab is not None and e.class_name in vocab:
                # "mug" and "cup" are one class: compare and look up canonical names only
                ent = replace(e, class_name=vocab.canonical(e.class_name))
        elif isinstance(e, str):
            if vocab is None:
                from slim_fg.vocabulary import load_vocabulary

                vocab = load_vocabulary()
            info = vocab.get(e)
            count = seen.get(info.name, 0) + 1
            seen[info.name] = count
            ent = Entity(info.name if count == 1 else f"{info.name}#{count}", info.name,
                         "room" if info.is_room else "object")
        else:
            raise TypeError(f"entities must be Entity objects or class phrases, got {type(e).__name__}")
        out.append(ent)
    names = [e.name for e in out]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"entity names must be unique; repeated: {', '.join(dup)}")
    if len(out) < 2:
        raise ValueError(f"a relation graph needs at least 2 entities, got {len(out)}")
    return tuple(out)


def _pair_arrays(n: int) -> tuple[NDArray[np.intp], NDArray[np.int64]]:
    """Pairs (P, 2) in lexicographic order and triplet scopes (T, 3) as variable indices."""
    i, j = np.triu_indices(n, k=1)
    pairs = np.stack([i, j], axis=1).astype(np.intp)
    var = np.full((n, n), -1, dtype=np.int64)
    var[i, j] = np.arange(i.shape[0])
    a, b, c = np.indices((n, n, n)).reshape(3, -1)
    keep = (a < b) & (b < c)  # C order of np.indices = lexicographic (i, j, k)
    a, b, c = a[keep], b[keep], c[keep]
    triplets = np.stack([var[a, b], var[a, c], var[b, c]], axis=1)
    return pairs, triplets


#: F_CS of two instances of one class (In, On, Contain, Support, Proximity, Disjoint): mostly
#: apart (Disjoint 0.7) or side by side (Proximity 0.25), rarely stacked or nested (0.0125 each).
SAME_CLASS_PRIOR: NDArray[np.float64] = np.array([0.0125, 0.0125, 0.0125, 0.0125, 0.25, 0.7])


def _unary_tables(
    entities: tuple[Entity, ...], pairs: NDArray[np.intp], kb: RelationPrior, floor: float
) -> NDArray[np.float64]:
    """F_CS rows: prior distribution, kind-masked, floored, normalised (one kb call per class pair)."""
    cache: dict[tuple[str, str], NDArray[np.float64]] = {}
    rows = np.empty((pairs.shape[0], N_RELATIONS), dtype=np.float64)
    for v, (i, j) in enumerate(pairs):
        key = (entities[i].class_name, entities[j].class_name)
        if key[0] == key[1]:
            # Two instances of one class (two counters, two sinks): a KB has no commonsense about
            # a class and itself, and a uniform prior (counter In counter 1/6) lets BP settle on
            # schedule-dependent fixed points. Instances of one class usually stand apart or side
            # by side: SAME_CLASS_PRIOR.
            rows[v] = SAME_CLASS_PRIOR
            continue
        if key not in cache:
            try:
                raw = np.asarray(kb.distribution(*key), dtype=np.float64)
            except KnowledgeBaseError:
                raise
            except (KeyError, ValueError) as exc:
                raise KnowledgeBaseError(
                    f"the relation prior has no distribution for ({key[0]!r}, {key[1]!r}): {exc}"
                ) from exc
            if raw.shape != (N_RELATIONS,) or not np.all(np.isfinite(raw)) or np.any(raw < 0):
                raise KnowledgeBaseError(
                    f"prior distribution for ({key[0]!r}, {key[1]!r}) must be 6 finite values >= 0 "
                    f"in order {', '.join(RELATIONS)}; got {raw.tolist()}"
                )
            cache[key] = raw
        rows[v] = cache[key]
    is_room = np.array([e.is_room for e in entities], dtype=bool)
    allowed = pair_kind_masks(is_room, pairs)
    rows = np.where(allowed, rows + floor, 0.0)
    total = rows.sum(axis=1, keepdims=True)
    empty = total[:, 0] <= 0.0
    if empty.any():
        # Two instances of one class, or a prior that is zero on every relation the kinds allow:
        # no usable commonsense, so uniform over the allowed relations.
        for v in np.flatnonzero(empty)[:3]:
            i, j = pairs[v]
            _LOG.info("no prior mass for (%s, %s) on its allowed relations; using uniform",
                      entities[i].name, entities[j].name)
        rows[empty] = allowed[empty].astype(np.float64)
        total = rows.sum(axis=1, keepdims=True)
    return rows / total


def _compile(
    names: tuple[str, ...], unary: NDArray[np.float64], triplets: NDArray[np.int64],
    table: NDArray[np.float64],
) -> CompiledFactorGraph:
    """One unary factor per variable and the shared F_LC table per triple, compiled."""
    groups: list[tuple[NDArray[np.int64], NDArray[np.float64]]] = [
        (np.arange(unary.shape[0], dtype=np.int64)[:, None], unary)
    ]
    if triplets.shape[0]:
        groups.append((triplets, table[None]))
    return CompiledFactorGraph.from_groups(
        names, np.full(len(names), N_RELATIONS, dtype=np.int64), groups, dedupe=False
    )


def build_relation_graph(
    entities: Sequence[Entity | str],
    kb: RelationPrior,
    config: RelationGraphConfig = DEFAULT_GRAPH_CONFIG,
    *,
    vocabulary: Vocabulary | None = None,
) -> RelationGraph:
    """Build the relation factor graph (F_CS per pair, F_LC per triple) for ``entities``.

    Parameters
    ----------
    entities : sequence of Entity or str
        Objects and rooms, at least 2. Strings are class phrases resolved with ``vocabulary``
        (see :func:`make_entities`).
    kb : RelationPrior
        ``kb.distribution(subject_class, object_class)`` gives the 6-relation prior.
    config : RelationGraphConfig
        Consistency eps and unary floor.
    vocabulary : Vocabulary, optional
        For string entities; default ``kb.vocabulary`` if the KB has one, else the bundled one.

    Returns
    -------
    RelationGraph
        With the compiled graph; the pgmpy graph is built on first access of ``factor_graph``.

    Raises
    ------
    VocabularyError
        If a class phrase is unknown.
    KnowledgeBaseError
        If the prior lacks a pair or returns a malformed distribution.
    ValueError
        On repeated entity names or fewer than 2 entities.
    """
    if vocabulary is None:
        vocabulary = getattr(kb, "vocabulary", None)
    ents = make_entities(entities, vocabulary)
    n = len(ents)
    pairs, triplets = _pair_arrays(n)
    unary = _unary_tables(ents, pairs, kb, float(config.unary_floor))
    table = consistency_table(config.consistency_eps)
    names = tuple(f"R_{i}_{j}" for i, j in pairs)
    compiled = _compile(names, unary, triplets, table)
    prior_name = str(getattr(kb, "name", None) or type(kb).__name__)
    index = {e.name: k for k, e in enumerate(ents)}
    return RelationGraph(ents, pairs, names, unary, triplets, table, compiled, prior_name, index)
