"""Geometric relation predicates on hand-made boxes (issue 3, relation half)."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.relation_graph.predicates import (
    PredicateConfig,
    box_from_bounds,
    box_gap,
    relation_masks,
    relation_of,
)
from slim_fg.relation_graph.relations import INVERSE_INDEX, Relation

TABLE_C, TABLE_S = (0.0, 0.0, 0.375), (1.2, 0.8, 0.75)  # top at z = 0.75 m
CUP_S = (0.08, 0.08, 0.10)
SHELF_C, SHELF_S = (3.0, 0.0, 0.9), (0.8, 0.3, 1.8)
BOOK_S = (0.2, 0.15, 0.03)


DEFAULT = PredicateConfig()


def rel(ca, sa, cb, sb, cfg: PredicateConfig = DEFAULT) -> Relation:
    return Relation(int(relation_of(ca, sa, cb, sb, cfg)))


def test_cup_on_table_and_inverse() -> None:
    cup_c = (0.3, -0.2, 0.75 + 0.05 + 0.01)  # bottom 1 cm above the table top
    assert rel(cup_c, CUP_S, TABLE_C, TABLE_S) is Relation.ON
    assert rel(TABLE_C, TABLE_S, cup_c, CUP_S) is Relation.SUPPORT


def test_cup_floating_above_table_is_proximity() -> None:
    cup_c = (0.0, 0.0, 0.75 + 0.05 + 0.2)  # 20 cm above the top
    assert rel(cup_c, CUP_S, TABLE_C, TABLE_S) is Relation.PROXIMITY


def test_cup_beside_table_top_height_is_not_on() -> None:
    cup_c = (0.7, 0.0, 0.80)  # footprint centre 0.1 m past the table's edge
    assert rel(cup_c, CUP_S, TABLE_C, TABLE_S) is Relation.PROXIMITY


def test_book_in_shelf_and_shelf_contains_book() -> None:
    book_c = (3.1, 0.0, 1.2)
    assert rel(book_c, BOOK_S, SHELF_C, SHELF_S) is Relation.IN
    assert rel(SHELF_C, SHELF_S, book_c, BOOK_S) is Relation.CONTAIN


def test_big_box_centred_in_small_box_is_not_in() -> None:
    # The sofa's centre is inside the cup's box but the sofa does not fit in the cup.
    assert rel((0, 0, 0.4), (2.0, 0.9, 0.8), (0, 0, 0.4), CUP_S) is Relation.CONTAIN


def test_far_apart_disjoint_and_near_proximity() -> None:
    assert rel((10.0, 0, 0.4), (1, 1, 0.8), (0, 0, 0.4), (1, 1, 0.8)) is Relation.DISJOINT
    # gap 0.3 m on x
    assert rel((1.3, 0, 0.4), (1, 1, 0.8), (0, 0, 0.4), (1, 1, 0.8)) is Relation.PROXIMITY
    cfg = PredicateConfig(proximity_distance_m=0.2)
    assert rel((1.3, 0, 0.4), (1, 1, 0.8), (0, 0, 0.4), (1, 1, 0.8), cfg) is Relation.DISJOINT


def test_object_in_room_box() -> None:
    room_c, room_s = box_from_bounds((0, 0, 0), (5, 4, 2.7))
    np.testing.assert_allclose(room_c, [2.5, 2.0, 1.35])
    assert rel((1.0, 1.0, 0.4), (2.0, 0.9, 0.8), room_c, room_s) is Relation.IN
    assert rel(room_c, room_s, (1.0, 1.0, 0.4), (2.0, 0.9, 0.8)) is Relation.CONTAIN
    # an adjacent room (shared wall) is in Proximity, never In/On
    other_c, other_s = box_from_bounds((5, 0, 0), (9, 4, 2.7))
    assert rel(other_c, other_s, room_c, room_s) is Relation.PROXIMITY


def test_box_gap_values() -> None:
    gap = box_gap((3.0, 4.0, 0.0), (2, 2, 2), (0, 0, 0), (2, 2, 2))
    np.testing.assert_allclose(gap, np.hypot(1.0, 2.0))
    assert box_gap((0.5, 0, 0), (2, 2, 2), (0, 0, 0), (2, 2, 2)) == 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_hot_and_inverse_symmetry_random(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 20000
    # Snap to a coarse grid so that touching faces, shared centres and equal sizes occur often.
    ca = rng.integers(0, 6, (n, 3)) * 0.25
    cb = rng.integers(0, 6, (n, 3)) * 0.25
    sa = rng.integers(0, 5, (n, 3)) * 0.25
    sb = rng.integers(0, 5, (n, 3)) * 0.25
    m_ab = relation_masks(ca, sa, cb, sb)
    m_ba = relation_masks(cb, sb, ca, sa)
    assert m_ab.shape == (n, 6)
    np.testing.assert_array_equal(m_ab.sum(axis=-1), 1)
    np.testing.assert_array_equal(m_ab[:, INVERSE_INDEX], m_ba)
    # every relation occurs in this sample
    assert np.all(m_ab.any(axis=0))


def test_broadcasting_particles_against_landmarks() -> None:
    particles = np.array([[0.0, 0.0, 0.81], [5.0, 5.0, 0.81], [3.1, 0.0, 1.2]])  # (3, 3)
    landmark_c = np.array([TABLE_C, SHELF_C])  # (2, 3)
    landmark_s = np.array([TABLE_S, SHELF_S])
    r = relation_of(particles[:, None, :], CUP_S, landmark_c[None], landmark_s[None])
    assert r.shape == (3, 2)
    np.testing.assert_array_equal(
        r, [[Relation.ON, Relation.DISJOINT], [Relation.DISJOINT, Relation.DISJOINT],
            [Relation.DISJOINT, Relation.IN]]
    )


def test_bad_input_raises() -> None:
    with pytest.raises(ValueError, match="last axis of size 3"):
        relation_masks((0, 0), (1, 1, 1), (0, 0, 0), (1, 1, 1))
    with pytest.raises(ValueError, match="must be >= 0"):
        relation_masks((0, 0, 0), (-1, 1, 1), (0, 0, 0), (1, 1, 1))
    with pytest.raises(ValueError, match="do not broadcast"):
        relation_masks(np.zeros((2, 3)), (1, 1, 1), np.zeros((3, 3)), (1, 1, 1))
    with pytest.raises(ValueError, match="on_tolerance_m"):
        PredicateConfig(on_tolerance_m=-1.0)
