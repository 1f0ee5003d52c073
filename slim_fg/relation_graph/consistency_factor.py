"""Logical-consistency factor F_LC over (R_ij, R_ik, R_jk) and the entity-kind masks.

Input: nothing (the rules are constants), or sampled box configurations for the geometric check.
Output: the 6 x 6 x 6 table ``T[R_ij, R_ik, R_jk]`` (1 = consistent, ``eps`` otherwise) shared by
every triple i < j < k of the relation graph, and the per-pair masks of relations that two
entity kinds (object / room) allow.

The table is defined by the rules T1..T7 below (:data:`RULES`). Write ``r(x, y)`` for the
relation of x to y, with ``r(y, x) = inv(r(x, y))`` (In <-> Contain, On <-> Support, Proximity and
Disjoint self-inverse). A triple of relations is consistent iff every rule holds for **every**
ordering (x, y, z) of the three entities, so the table does not depend on how the entities are
numbered. This is the table of the BP reference graphs (``tests/data/relations/
consistency_table.json``, 98 of 216 triples allowed); a test checks that they are equal.

Geometric check. "Consistent" should mean "realisable by boxes". :func:`sample_physical_triples`
draws seeded random configurations of three *physical* boxes (two boxes either nest, the inner
one strictly smaller, or their interiors are disjoint: solid objects do not interpenetrate) and
:func:`realised_triples` records which triples the predicates of :mod:`predicates` give them.
Result (seeds 0-3 at 2e5 samples, seeds 10-11 at 3e6): the boxes realise exactly 137 triples,
namely all 98 rule-consistent ones (so F_LC never gives weight 1 to an unrealisable triple) plus 39
more (7 orbits under renumbering, :data:`GEOMETRIC_EXCEPTIONS`) that the rules forbid on
purpose. Each exception needs a threshold artefact of the predicates: a container floor thinner
than the On tolerance, contents flush with a container's rim, an intermediate object taller
than the proximity distance, or one object resting on two supports. F_LC keeps them forbidden,
like the reference, because they describe unusual scenes and a tighter table gives BP sharper
marginals; the tests assert that the realised set is exactly rules + exceptions.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.predicates import (
    DEFAULT_PREDICATES,
    GEOMETRY_TOLERANCE_M,
    PredicateConfig,
    relation_of,
)
from slim_fg.relation_graph.relations import INVERSE_INDEX, N_RELATIONS, RELATIONS, Relation

__all__ = [
    "DEFAULT_EPS",
    "GEOMETRIC_EXCEPTIONS",
    "RULES",
    "ConsistencyRule",
    "EntityKind",
    "consistency_mask",
    "consistency_table",
    "describe_triple",
    "kind_mask",
    "pair_kind_masks",
    "permute_triples",
    "realised_triples",
    "sample_physical_triples",
]

EntityKind = Literal["object", "room"]

#: Value of an inconsistent triple in the F_LC table. Not 0: exact zeros let loopy BP drive
#: messages to all-zero vectors on frustrated loops; the BP reference graphs use 1e-6 as well.
DEFAULT_EPS = 1e-6

_Pair = Literal["xy", "yz", "xz"]


@dataclass(frozen=True)
class ConsistencyRule:
    """One rule "if r(first) in A and r(second) in B then r(then) in C" over ordered pairs.

    Attributes
    ----------
    name : str
        ``"T1"`` .. ``"T7"``.
    text : str
        The rule in words (for docs and error messages).
    first, second, then : tuple of (pair, relations)
        ``pair`` is ``"xy"``, ``"yz"`` or ``"xz"``; ``relations`` the allowed relation set.
    """

    name: str
    text: str
    first: tuple[_Pair, frozenset[Relation]]
    second: tuple[_Pair, frozenset[Relation]]
    then: tuple[_Pair, frozenset[Relation]]


def _rs(*rels: Relation) -> frozenset[Relation]:
    return frozenset(rels)


_IN, _ON, _CON, _SUP, _PROX, _DIS = (
    Relation.IN, Relation.ON, Relation.CONTAIN, Relation.SUPPORT, Relation.PROXIMITY, Relation.DISJOINT,
)
_ALL = frozenset(Relation)

#: The consistency rules; a triple is consistent iff all hold for all 6 orderings (x, y, z).
RULES: tuple[ConsistencyRule, ...] = (
    ConsistencyRule(
        "T1", "In(x,y) and In(y,z) => In(x,z): containment is transitive",
        ("xy", _rs(_IN)), ("yz", _rs(_IN)), ("xz", _rs(_IN)),
    ),
    ConsistencyRule(
        "T2", "On(x,y) and In(y,z) => In(x,z): what rests on a contained thing is in the container",
        ("xy", _rs(_ON)), ("yz", _rs(_IN)), ("xz", _rs(_IN)),
    ),
    ConsistencyRule(
        "T3", "On(x,y) and On(y,z) => r(x,z) in {On, Proximity}: a stack stays close together",
        ("xy", _rs(_ON)), ("yz", _rs(_ON)), ("xz", _rs(_ON, _PROX)),
    ),
    ConsistencyRule(
        "T4", "In(x,y) and In(x,z) => r(y,z) in {In, Contain}: containers of one thing nest",
        ("xy", _rs(_IN)), ("xz", _rs(_IN)), ("yz", _rs(_IN, _CON)),
    ),
    ConsistencyRule(
        "T5", "r(x,y) in {In, On} and Disjoint(y,z) => Disjoint(x,z): what is in/on y is as far "
        "from z as y is",
        ("xy", _rs(_IN, _ON)), ("yz", _rs(_DIS)), ("xz", _rs(_DIS)),
    ),
    ConsistencyRule(
        "T6", "r(x,y) in {In, On} and Proximity(y,z) => r(x,z) not in {In, On}: a thing has one "
        "direct container or support",
        ("xy", _rs(_IN, _ON)), ("yz", _rs(_PROX)), ("xz", _ALL - _rs(_IN, _ON)),
    ),
    ConsistencyRule(
        "T7", "In(x,y) and On(x,z) => In(z,y): the support of a contained thing is in the same "
        "container",
        ("xy", _rs(_IN)), ("xz", _rs(_ON)), ("yz", _rs(_CON)),  # In(z,y) == Contain(y,z)
    ),
)

#: Triples (R_ij, R_ik, R_jk) realised by physical boxes but forbidden by the rules on purpose,
#: one representative per orbit under renumbering, with the rule that forbids it and the reason.
GEOMETRIC_EXCEPTIONS: tuple[tuple[tuple[Relation, Relation, Relation], str, str], ...] = (
    ((_IN, _ON, _ON), "T7",
     "i in j, i on k, j on k: j's floor is thinner than the On tolerance, so i 'rests' on k "
     "through it"),
    ((_IN, _ON, _PROX), "T7",
     "i in j, i on k, j near k: again a container floor thinner than the On tolerance"),
    ((_IN, _SUP, _SUP), "T2",
     "i in j, k on i and on j: i's top is flush with j's rim, so k lies across both"),
    ((_IN, _DIS, _ON), "T5",
     "i in j, j on k, i far from k: j is taller than the proximity distance (a book on the top "
     "shelf of a bookcase)"),
    ((_ON, _ON, _PROX), "T6",
     "i on j and on k, j near k: i rests on two supports (a plank across two trestles)"),
    ((_ON, _SUP, _DIS), "T3",
     "k on i on j, k far from j: i is taller than the proximity distance"),
    ((_ON, _PROX, _DIS), "T5",
     "i on j, i near k, j far from k: i overhangs j or is tall, and 'near' is not transitive"),
)


# ---------------------------------------------------------------------------------- rules
def _ordered(rij: NDArray[np.intp], rik: NDArray[np.intp], rjk: NDArray[np.intp]) -> dict[
    tuple[int, int], NDArray[np.intp]
]:
    """r(a, b) for all 6 ordered pairs of entities 0, 1, 2 from the three i<j variables."""
    out = {(0, 1): rij, (0, 2): rik, (1, 2): rjk}
    for (a, b), v in list(out.items()):
        out[(b, a)] = INVERSE_INDEX[v]
    return out


def _member(values: NDArray[np.intp], allowed: frozenset[Relation]) -> NDArray[np.bool_]:
    lookup = np.zeros(N_RELATIONS, dtype=bool)
    lookup[[int(r) for r in allowed]] = True
    return lookup[values]


def consistency_mask(rules: tuple[ConsistencyRule, ...] = RULES) -> NDArray[np.bool_]:
    """Boolean F_LC: ``mask[R_ij, R_ik, R_jk]`` is True iff the triple satisfies all ``rules``.

    Parameters
    ----------
    rules : tuple of ConsistencyRule
        Defaults to T1..T7 (:data:`RULES`).

    Returns
    -------
    ndarray of bool, shape (6, 6, 6)
    """
    rij, rik, rjk = (g.reshape(-1) for g in np.indices((N_RELATIONS,) * 3, dtype=np.intp))
    rel = _ordered(rij, rik, rjk)
    ok = np.ones(rij.shape, dtype=bool)
    for x, y, z in itertools.permutations(range(3)):
        who = {"xy": (x, y), "yz": (y, z), "xz": (x, z)}
        for rule in rules:
            p1 = _member(rel[who[rule.first[0]]], rule.first[1])
            p2 = _member(rel[who[rule.second[0]]], rule.second[1])
            concl = _member(rel[who[rule.then[0]]], rule.then[1])
            ok &= ~(p1 & p2) | concl
    return ok.reshape((N_RELATIONS,) * 3)


def consistency_table(eps: float = DEFAULT_EPS) -> NDArray[np.float64]:
    """The F_LC potential ``T[R_ij, R_ik, R_jk]`` for entities i < j < k.

    Parameters
    ----------
    eps : float
        Value of inconsistent triples, in [0, 1). Default :data:`DEFAULT_EPS` (1e-6).

    Returns
    -------
    ndarray of float64, shape (6, 6, 6)
        1.0 where consistent, ``eps`` elsewhere.

    Raises
    ------
    ValueError
        If ``eps`` is not in [0, 1).
    """
    if not (isinstance(eps, int | float) and 0.0 <= eps < 1.0):
        raise ValueError(f"eps must be a number in [0, 1), got {eps!r}")
    return np.where(consistency_mask(), 1.0, float(eps))


def permute_triples(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Close a (6, 6, 6) set of triples under renumbering of the three entities.

    Parameters
    ----------
    mask : ndarray of bool, shape (6, 6, 6)
        ``mask[R_ij, R_ik, R_jk]``.

    Returns
    -------
    ndarray of bool, shape (6, 6, 6)
        True for every triple that some renumbering maps onto a True triple of ``mask``.
    """
    rij, rik, rjk = (g[mask] for g in np.indices((N_RELATIONS,) * 3, dtype=np.intp))
    rel = _ordered(rij, rik, rjk)
    out = np.zeros((N_RELATIONS,) * 3, dtype=bool)
    for p in itertools.permutations(range(3)):
        # new entity a is old entity p[a]
        out[rel[(p[0], p[1])], rel[(p[0], p[2])], rel[(p[1], p[2])]] = True
    return out


# -------------------------------------------------------------------------- geometric check
def _nested(ca: NDArray[np.float64], sa: NDArray[np.float64], cb: NDArray[np.float64],
            sb: NDArray[np.float64]) -> NDArray[np.bool_]:
    """a lies wholly inside b and is strictly smaller on some axis."""
    e = GEOMETRY_TOLERANCE_M
    fully = np.all(np.abs(ca - cb) + sa / 2.0 <= sb / 2.0 + e, axis=-1)
    return fully & np.any(sa < sb - e, axis=-1)


def _physical(ca: NDArray[np.float64], sa: NDArray[np.float64], cb: NDArray[np.float64],
              sb: NDArray[np.float64], touch_m: float) -> NDArray[np.bool_]:
    """Two solid boxes: nested, or interiors disjoint up to ``touch_m`` of overlap."""
    apart = np.any(np.abs(ca - cb) - (sa + sb) / 2.0 >= -touch_m, axis=-1)
    return apart | _nested(ca, sa, cb, sb) | _nested(cb, sb, ca, sa)


def _relative_boxes(
    center: NDArray[np.float64], size: NDArray[np.float64], rel: NDArray[np.intp],
    rng: np.random.Generator, tol_m: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Boxes intended to be in relation ``rel`` to the given boxes (checked later by predicates)."""
    n = center.shape[0]
    half = size / 2.0
    free_size = rng.uniform(0.02, 2.0, (n, 3))
    u3 = rng.uniform(-1.0, 1.0, (n, 3))
    shrink = rng.uniform(0.05, 1.0, (n, 3))
    lift = np.asarray(rng.uniform(0.0, tol_m, n), dtype=np.float64)
    out_c = np.empty_like(center)
    out_s = np.empty_like(size)

    m = rel == Relation.IN  # wholly inside, smaller
    s = size[m] * shrink[m]
    out_s[m], out_c[m] = s, center[m] + u3[m] * (half[m] - s / 2.0)
    m = rel == Relation.CONTAIN  # wholly around, larger
    s = size[m] / shrink[m]
    out_s[m], out_c[m] = s, center[m] + u3[m] * (s / 2.0 - half[m])
    m = rel == Relation.ON  # footprint centre over the top, bottom at the top
    s = free_size[m]
    c = center[m].copy()
    c[:, :2] += u3[m][:, :2] * half[m][:, :2]
    c[:, 2] += half[m][:, 2] + s[:, 2] / 2.0 + lift[m]
    out_s[m], out_c[m] = s, c
    m = rel == Relation.SUPPORT  # under the box, its footprint centre over our top
    s = free_size[m]
    c = center[m].copy()
    c[:, :2] -= u3[m][:, :2] * s[:, :2] / 2.0
    c[:, 2] -= half[m][:, 2] + s[:, 2] / 2.0 + lift[m]
    out_s[m], out_c[m] = s, c
    m = rel >= Relation.PROXIMITY  # somewhere around
    s = free_size[m]
    reach = half[m] + s / 2.0 + rng.uniform(0.0, 1.5, (int(m.sum()), 1))
    out_s[m], out_c[m] = s, center[m] + u3[m] * reach
    return out_c, out_s


def sample_physical_triples(
    n: int, *, rng: np.random.Generator, config: PredicateConfig = DEFAULT_PREDICATES,
    grid_fraction: float = 0.3,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Random configurations of three physical boxes (solid: nested or not interpenetrating).

    Box 0 is random; box 1 is built in a random intended relation to box 0, box 2 in a random
    intended relation to box 0 or box 1 (the predicates decide the actual relations). A fraction
    of the samples is snapped to a 5 cm / 10 cm grid so that flush faces and equal sizes occur.
    Configurations with interpenetrating boxes are dropped, so fewer than ``n`` come back.

    Parameters
    ----------
    n : int
        Number of configurations to draw (before dropping).
    rng : numpy.random.Generator
        Source of randomness.
    config : PredicateConfig
        Its ``on_tolerance_m`` sets how far On boxes may be lifted or sunk [m].
    grid_fraction : float
        Fraction of the samples snapped to the grid.

    Returns
    -------
    centers, sizes : ndarray of float64, shape (m, 3, 3)
        ``[sample, box, axis]`` centres and full sizes [m], ``m <= n``.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    tol = config.on_tolerance_m
    c0 = rng.uniform(-1.0, 1.0, (n, 3))
    s0 = rng.uniform(0.02, 2.0, (n, 3))
    c1, s1 = _relative_boxes(c0, s0, rng.integers(0, N_RELATIONS, n), rng, tol)
    chain = rng.random(n) < 0.5
    base_c = np.where(chain[:, None], c1, c0)
    base_s = np.where(chain[:, None], s1, s0)
    c2, s2 = _relative_boxes(base_c, base_s, rng.integers(0, N_RELATIONS, n), rng, tol)
    centers = np.stack([c0, c1, c2], axis=1)
    sizes = np.stack([s0, s1, s2], axis=1)
    snap = rng.random(n) < grid_fraction
    centers[snap] = np.round(centers[snap] * 20.0) / 20.0
    sizes[snap] = np.round(sizes[snap] * 10.0) / 10.0 + 0.1
    ok = np.ones(n, dtype=bool)
    e = GEOMETRY_TOLERANCE_M
    for a, b in ((0, 1), (0, 2), (1, 2)):
        ok &= _physical(centers[:, a], sizes[:, a], centers[:, b], sizes[:, b], e)
    return centers[ok], sizes[ok]


def realised_triples(
    centers: NDArray[np.float64], sizes: NDArray[np.float64],
    config: PredicateConfig = DEFAULT_PREDICATES,
) -> NDArray[np.int64]:
    """How often each (R_ij, R_ik, R_jk) occurs among box triples (all renumberings counted).

    Parameters
    ----------
    centers, sizes : ndarray, shape (m, 3, 3)
        ``[sample, box, axis]`` box centres and full sizes [m].
    config : PredicateConfig
        Predicate thresholds.

    Returns
    -------
    ndarray of int64, shape (6, 6, 6)
        ``counts[R_ij, R_ik, R_jk]`` over the samples and the 6 numberings of each sample.
    """
    centers = np.asarray(centers, dtype=np.float64)
    sizes = np.asarray(sizes, dtype=np.float64)
    if centers.ndim != 3 or centers.shape[1:] != (3, 3) or sizes.shape != centers.shape:
        raise ValueError(
            f"centers and sizes must both have shape (m, 3, 3), got {centers.shape} and {sizes.shape}"
        )
    rij = relation_of(centers[:, 0], sizes[:, 0], centers[:, 1], sizes[:, 1], config)
    rik = relation_of(centers[:, 0], sizes[:, 0], centers[:, 2], sizes[:, 2], config)
    rjk = relation_of(centers[:, 1], sizes[:, 1], centers[:, 2], sizes[:, 2], config)
    rel = _ordered(rij, rik, rjk)
    counts = np.zeros((N_RELATIONS,) * 3, dtype=np.int64)
    for p in itertools.permutations(range(3)):
        np.add.at(counts, (rel[(p[0], p[1])], rel[(p[0], p[2])], rel[(p[1], p[2])]), 1)
    return counts


# ------------------------------------------------------------------------------ kind masks
_KIND_ALLOWED: dict[tuple[str, str], frozenset[Relation]] = {
    ("object", "object"): _ALL,
    # An object is In a room (its centre inside the room box), near it (through a doorway) or
    # elsewhere; it is never On a room, and never contains or supports one.
    ("object", "room"): _rs(_IN, _PROX, _DIS),
    ("room", "object"): _rs(_CON, _PROX, _DIS),
    # Rooms tile the floor plan: adjacent (Proximity) or apart (Disjoint), never nested or stacked.
    ("room", "room"): _rs(_PROX, _DIS),
}


def kind_mask(subject_kind: str, object_kind: str) -> NDArray[np.bool_]:
    """Relations of a ``subject_kind`` entity to an ``object_kind`` entity that can occur.

    Parameters
    ----------
    subject_kind, object_kind : {"object", "room"}

    Returns
    -------
    ndarray of bool, shape (6,)
        ``mask[r]`` is True iff ``Relation(r)`` is allowed. ``kind_mask(b, a)`` is
        ``kind_mask(a, b)`` with inverse relations.

    Raises
    ------
    ValueError
        On an unknown kind.
    """
    try:
        allowed = _KIND_ALLOWED[(subject_kind, object_kind)]
    except KeyError:
        raise ValueError(
            f"entity kinds must be 'object' or 'room', got {subject_kind!r} and {object_kind!r}"
        ) from None
    mask = np.zeros(N_RELATIONS, dtype=bool)
    mask[[int(r) for r in allowed]] = True
    return mask


def pair_kind_masks(is_room: NDArray[np.bool_], pairs: NDArray[np.intp]) -> NDArray[np.bool_]:
    """Kind masks for many ordered pairs at once.

    Parameters
    ----------
    is_room : ndarray of bool, shape (n_entities,)
        True for rooms.
    pairs : ndarray of int, shape (P, 2)
        ``(subject, object)`` entity indices.

    Returns
    -------
    ndarray of bool, shape (P, 6)
        Row ``p`` is ``kind_mask(kind[pairs[p, 0]], kind[pairs[p, 1]])``.
    """
    table = np.stack(
        [[kind_mask(a, b) for b in ("object", "room")] for a in ("object", "room")]
    )  # (2, 2, 6)
    room = np.asarray(is_room, dtype=bool).astype(np.intp)
    pairs = np.asarray(pairs, dtype=np.intp)
    out: NDArray[np.bool_] = table[room[pairs[:, 0]], room[pairs[:, 1]]]
    return out


def describe_triple(triple: tuple[int, int, int]) -> str:
    """``"(In, On, Proximity)"`` for a state-index triple (for messages and docs)."""
    return "(" + ", ".join(RELATIONS[int(r)] for r in triple) + ")"
