"""The relation marginals as the particle filter reads them, and the neighbourhoods Gamma(i).

Input: anything with ``belief(subject, obj) -> (6,)`` (``RelationMarginals``, or
:class:`DictRelationBeliefs` by hand). Output: Gamma(i) = the neighbours j with
``1 - B(R_ij = Disjoint) > threshold`` and their beliefs (:func:`neighbourhoods`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.relations import N_RELATIONS, Relation, invert_distribution

__all__ = ["DictRelationBeliefs", "RelationBeliefs", "neighbourhoods"]


class RelationBeliefs(Protocol):
    """The relation marginals as the filter uses them (``RelationMarginals`` fits).

    ``belief(subject, obj)`` returns B(R_subject,obj) (6,) in RELATIONS order. If the object also
    has ``entities`` (names), only pairs of listed entities are queried.
    """

    def belief(self, subject: str, obj: str) -> NDArray[np.float64]: ...


class DictRelationBeliefs:
    """Relation marginals given by hand: ``{(subject, obj): B(R_subject,obj)}``.

    The reverse pair is the inverse distribution (:func:`invert_distribution`); a pair given
    neither way is Disjoint with probability 1. Useful for tests, demos and hand-made scenes.

    Parameters
    ----------
    table : mapping (subject, obj) -> (6,) distribution in RELATIONS order, or a mapping
        (subject, obj) -> relation label -> probability (missing labels are 0).
    entities : the entity names (default: every name in ``table``).
    """

    def __init__(self, table: Mapping[tuple[str, str], Any], entities: Sequence[str] | None = None) -> None:
        from slim_fg.relation_graph.relations import RELATIONS, parse_relation

        self._table: dict[tuple[str, str], NDArray[np.float64]] = {}
        for (subject, obj), value in table.items():
            if isinstance(value, Mapping):
                b = np.zeros(len(RELATIONS))
                for label, p in value.items():
                    b[parse_relation(label)] = float(p)
            else:
                b = np.asarray(value, dtype=np.float64).reshape(-1)
            if b.shape != (N_RELATIONS,) or np.any(b < 0) or not np.isclose(b.sum(), 1.0, atol=1e-6):
                raise ValueError(f"table[{(subject, obj)!r}] must be a distribution over {RELATIONS}, got {value!r}")
            if (obj, subject) in self._table:
                raise ValueError(f"pair {(subject, obj)!r} is given both ways; give one, its inverse is implied")
            self._table[(subject, obj)] = b / b.sum()
        names = {n for pair in self._table for n in pair}
        self.entities: tuple[str, ...] = tuple(sorted(names)) if entities is None else tuple(entities)

    def belief(self, subject: str, obj: str) -> NDArray[np.float64]:
        """B(R_subject,obj) (6,) in RELATIONS order."""
        if (subject, obj) in self._table:
            return self._table[(subject, obj)].copy()
        if (obj, subject) in self._table:
            return np.asarray(invert_distribution(self._table[(obj, subject)]), dtype=np.float64)
        disjoint = np.zeros(N_RELATIONS)
        disjoint[Relation.DISJOINT] = 1.0
        return disjoint


def _entity_names(marginals: Any) -> set[str] | None:
    entities = getattr(marginals, "entities", None)
    if entities is None:
        return None
    return {e if isinstance(e, str) else str(getattr(e, "name", e)) for e in entities}


def neighbourhoods(
    names: Sequence[str],
    room_names: Sequence[str],
    marginals: RelationBeliefs | None,
    threshold: float,
    subjects: Sequence[str] | None = None,
) -> dict[str, list[tuple[str, NDArray[np.float64]]]]:
    """Gamma(i) for each subject: the (name, B(R_ij)) with ``1 - B(R_ij = Disjoint) > threshold``.

    Parameters
    ----------
    names : object names; room_names : room names (rooms are never subjects).
    marginals : the relation marginals, or None (no context).
    threshold : the paper's 0.2.
    subjects : the objects to compute Gamma for (default all of ``names``).

    Returns
    -------
    dict subject -> list of (neighbour name, (6,) belief), neighbours sorted by name.

    Raises
    ------
    ValueError
        If a belief is not a distribution over the 6 relations.
    """
    subjects = list(names) if subjects is None else list(subjects)
    result: dict[str, list[tuple[str, NDArray[np.float64]]]] = {s: [] for s in subjects}
    if marginals is None:
        return result
    known = _entity_names(marginals)
    candidates = sorted(set(names) | set(room_names))
    pairs = [
        (subject, other)
        for subject in subjects
        if known is None or subject in known
        for other in candidates
        if other != subject and (known is None or other in known)
    ]
    if not pairs:
        return result
    raw = [np.asarray(marginals.belief(a, b), dtype=np.float64).reshape(-1) for a, b in pairs]
    bad = [k for k, b in enumerate(raw) if b.shape != (N_RELATIONS,)]
    if not bad:
        table = np.stack(raw)
        sums = table.sum(axis=1)
        bad = list(np.flatnonzero(~(np.abs(sums - 1.0) <= 1e-6) | np.any(table < 0, axis=1)))
    if bad:
        a, b = pairs[bad[0]]
        raise ValueError(
            f"marginals.belief({a!r}, {b!r}) must be a distribution over 6 relations, got {raw[bad[0]]!r}"
        )
    keep = 1.0 - table[:, Relation.DISJOINT] > threshold
    for (subject, other), b, k in zip(pairs, table, keep, strict=True):
        if k:
            result[subject].append((other, b))
    return result
