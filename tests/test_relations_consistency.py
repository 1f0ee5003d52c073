"""F_LC consistency table: rules T1..T7, reference table, geometric realisability, kind masks."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from slim_fg.relation_graph.consistency_factor import (
    GEOMETRIC_EXCEPTIONS,
    RULES,
    consistency_mask,
    consistency_table,
    kind_mask,
    pair_kind_masks,
    permute_triples,
    realised_triples,
    sample_physical_triples,
)
from slim_fg.relation_graph.predicates import PredicateConfig
from slim_fg.relation_graph.relations import INVERSE_INDEX, Relation

DATA = Path(__file__).parent / "data" / "relations"
IN, ON, CON, SUP, PROX, DIS = (int(r) for r in Relation)


def reference_table() -> np.ndarray:
    doc = json.loads((DATA / "consistency_table.json").read_text())
    assert doc["states"] == ["In", "On", "Contain", "Support", "Proximity", "Disjoint"]
    return np.asarray(doc["table"], dtype=bool)


def exception_mask() -> np.ndarray:
    mask = np.zeros((6, 6, 6), dtype=bool)
    for triple, _rule, _why in GEOMETRIC_EXCEPTIONS:
        mask[triple] = True
    return permute_triples(mask)


def test_rules_equal_reference_table() -> None:
    mask = consistency_mask()
    np.testing.assert_array_equal(mask, reference_table())
    assert int(mask.sum()) == 98


def test_paper_example_and_named_rules() -> None:
    mask = consistency_mask()
    assert mask[IN, IN, IN]  # the paper's example: in j, j in k, so in k
    assert not mask[IN, DIS, IN]  # T1
    assert not mask[ON, PROX, IN]  # T2: on j, j in k, but only near k
    assert mask[IN, DIS, DIS]  # T5
    assert not mask[IN, PROX, DIS]  # T5


def test_each_rule_is_needed() -> None:
    full = consistency_mask()
    for i in range(len(RULES)):
        without = consistency_mask(RULES[:i] + RULES[i + 1 :])
        assert (without & ~full).any(), f"rule {RULES[i].name} forbids nothing the others allow"


def test_table_invariant_under_renumbering() -> None:
    mask = consistency_mask()
    np.testing.assert_array_equal(permute_triples(mask), mask)
    # explicit: swapping entities j and k maps (R_ij, R_ik, R_jk) -> (R_ik, R_ij, inv R_jk)
    for a, b, c in itertools.product(range(6), repeat=3):
        assert mask[a, b, c] == mask[b, a, INVERSE_INDEX[c]]


def test_every_pair_of_values_has_a_completion() -> None:
    mask = consistency_mask()
    assert mask.any(axis=0).all() and mask.any(axis=1).all() and mask.any(axis=2).all()


def test_eps_table() -> None:
    table = consistency_table(1e-4)
    assert table.shape == (6, 6, 6)
    np.testing.assert_array_equal(table == 1.0, consistency_mask())
    assert set(np.unique(table)) == {1e-4, 1.0}
    assert consistency_table().min() == 1e-6
    with pytest.raises(ValueError, match=r"eps must be a number in \[0, 1\)"):
        consistency_table(1.5)


def test_exceptions_are_orbits_outside_the_rules() -> None:
    exc = exception_mask()
    assert int(exc.sum()) == 39
    assert not (exc & consistency_mask()).any()
    rules = {r.name for r in RULES}
    assert all(rule in rules for _t, rule, _why in GEOMETRIC_EXCEPTIONS)


@pytest.mark.parametrize("seed", [0, 1])
def test_physical_boxes_realise_exactly_rules_plus_exceptions(seed: int) -> None:
    centers, sizes = sample_physical_triples(200_000, rng=np.random.default_rng(seed))
    assert centers.shape[0] > 90_000 and centers.shape[1:] == (3, 3)
    realised = realised_triples(centers, sizes) > 0
    rules = consistency_mask()
    exc = exception_mask()
    # every rule-consistent triple is realised by boxes ...
    missing = np.argwhere(rules & ~realised).tolist()
    assert missing == [], f"rule-consistent but never realised: {missing}"
    # ... and boxes realise nothing beyond the documented exceptions
    extra = np.argwhere(realised & ~rules & ~exc).tolist()
    assert extra == [], f"realised but neither consistent nor a documented exception: {extra}"
    np.testing.assert_array_equal(realised, rules | exc)


def test_hand_made_witnesses() -> None:
    """Book in shelf, shelf in room; cup on table, table in room (T1, T2 witnesses)."""
    cfg = PredicateConfig()
    # entity 0 book, 1 shelf, 2 room
    centers = np.array([[[3.1, 0.0, 1.2], [3.0, 0.0, 0.9], [2.5, 2.0, 1.35]],
                        [[0.3, 0.0, 0.81], [0.0, 0.0, 0.375], [2.5, 2.0, 1.35]]])
    sizes = np.array([[[0.2, 0.15, 0.03], [0.8, 0.3, 1.8], [5.0, 4.0, 2.7]],
                      [[0.08, 0.08, 0.1], [1.2, 0.8, 0.75], [5.0, 4.0, 2.7]]])
    counts = realised_triples(centers, sizes, cfg)
    assert counts[IN, IN, IN] == 1  # (book in shelf, book in room, shelf in room)
    assert counts[ON, IN, IN] == 1  # (cup on table, cup in room, table in room)
    assert consistency_mask()[counts > 0].all()


def test_kind_masks() -> None:
    np.testing.assert_array_equal(kind_mask("object", "object"), np.ones(6, bool))
    np.testing.assert_array_equal(np.flatnonzero(kind_mask("object", "room")), [IN, PROX, DIS])
    np.testing.assert_array_equal(np.flatnonzero(kind_mask("room", "object")), [CON, PROX, DIS])
    np.testing.assert_array_equal(np.flatnonzero(kind_mask("room", "room")), [PROX, DIS])
    for a, b in itertools.product(("object", "room"), repeat=2):
        np.testing.assert_array_equal(kind_mask(b, a), kind_mask(a, b)[INVERSE_INDEX])
    masks = pair_kind_masks(np.array([False, True, True]), np.array([[0, 1], [1, 0], [1, 2]]))
    np.testing.assert_array_equal(masks, [kind_mask("object", "room"), kind_mask("room", "object"),
                                          kind_mask("room", "room")])
    with pytest.raises(ValueError, match="'object' or 'room'"):
        kind_mask("furniture", "room")


def test_kind_masks_agree_with_room_boxes() -> None:
    """Random objects inside/around two adjacent room boxes only take kind-allowed relations."""
    from slim_fg.relation_graph.predicates import relation_of

    rng = np.random.default_rng(5)
    room_c = np.array([[2.5, 2.0, 1.35], [7.0, 2.0, 1.35]])
    room_s = np.array([[5.0, 4.0, 2.7], [4.0, 4.0, 2.7]])
    obj_c = np.column_stack([rng.uniform(-1, 10, 5000), rng.uniform(-1, 5, 5000), rng.uniform(0.05, 1.5, 5000)])
    obj_s = rng.uniform(0.05, 2.0, (5000, 3))
    r_or = relation_of(obj_c[:, None], obj_s[:, None], room_c[None], room_s[None])
    assert kind_mask("object", "room")[r_or].all()
    r_rr = relation_of(room_c[0], room_s[0], room_c[1], room_s[1])
    assert kind_mask("room", "room")[r_rr]
