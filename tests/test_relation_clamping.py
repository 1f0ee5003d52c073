"""Room clamping against exact inference: BP settles an object in one room, the clamped mixture does not."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.knowledge_base import load_knowledge_base
from slim_fg.relation_graph.build import build_relation_graph
from slim_fg.relation_graph.clamping import room_clamped_beliefs
from slim_fg.relation_graph.exact import exact_marginals
from slim_fg.relation_graph.loopy_bp import BPConfig, run_loopy_bp
from slim_fg.relation_graph.marginals import infer_relation_marginals
from slim_fg.relation_graph.relations import Relation


@pytest.fixture(scope="module")
def kb():
    return load_knowledge_base(None)


def _room_in(graph, beliefs: np.ndarray) -> np.ndarray:
    """B(R_0,room = In) of entity 0 for every room of the graph, in entity order."""
    rooms = [k for k, e in enumerate(graph.entities) if e.is_room]
    return np.array([beliefs[graph.variable_index(0, k), Relation.IN] for k in rooms])


def test_laptop_between_two_rooms_against_exact(kb) -> None:
    """The bundled KB's near tie (0.578 / 0.584): exact 0.67 / 0.30, BP 0.96 / 0.00."""
    graph = build_relation_graph(["laptop", "bed", "sofa", "bedroom", "living room"], kb)
    exact = np.array(exact_marginals(graph.compiled))
    plain = np.asarray(run_loopy_bp(graph.compiled, BPConfig()).stacked())
    clamped = room_clamped_beliefs(graph, "laptop").beliefs
    np.testing.assert_allclose(_room_in(graph, exact), [0.666, 0.299], atol=2e-3)
    assert np.abs(_room_in(graph, plain) - _room_in(graph, exact)).max() > 0.25
    assert np.abs(_room_in(graph, clamped) - _room_in(graph, exact)).max() < 0.03
    assert np.abs(plain - exact).max() > 0.35
    assert np.abs(clamped - exact).max() < 0.1


def test_landmark_evidence_moves_the_room_weights(kb) -> None:
    """Desk and tv pull the laptop to the living room; the Bethe weights keep that (exact 0.15 / 0.77)."""
    graph = build_relation_graph(["laptop", "desk", "tv", "bedroom", "living room"], kb)
    exact = np.array(exact_marginals(graph.compiled))
    plain = np.asarray(run_loopy_bp(graph.compiled, BPConfig()).stacked())
    clamped = room_clamped_beliefs(graph, "laptop")
    np.testing.assert_allclose(_room_in(graph, exact), [0.152, 0.766], atol=2e-3)
    np.testing.assert_allclose(_room_in(graph, plain), [0.0, 1.0], atol=1e-3)
    np.testing.assert_allclose(_room_in(graph, clamped.beliefs), _room_in(graph, exact), atol=5e-3)
    assert np.abs(clamped.beliefs - exact).max() < 5e-3


def test_case_weights_are_the_clamped_beliefs(kb) -> None:
    graph = build_relation_graph(["cup", "counter", "table", "kitchen", "bathroom", "bedroom"], kb)
    mixed = room_clamped_beliefs(graph, "cup")
    assert mixed.cases == ("kitchen", "bathroom", "bedroom", None)
    assert mixed.weights.sum() == pytest.approx(1.0)
    assert (mixed.weights >= 0).all()
    # case k holds "cup In room k" with certainty, so B(In room k) is exactly its weight
    np.testing.assert_allclose(_room_in(graph, mixed.beliefs), mixed.weights[:3], atol=1e-12)
    np.testing.assert_allclose(mixed.beliefs.sum(axis=1), 1.0, atol=1e-12)
    assert mixed.converged and mixed.iterations > 0
    assert mixed.weights[0] > 0.8  # cups are kitchen things in every bundled source


def test_room_before_object_in_entity_order(kb) -> None:
    """A room listed before the object: "object In room" is state Contain of R_room,object."""
    graph = build_relation_graph(["kitchen", "cup", "counter", "bedroom"], kb)
    mixed = room_clamped_beliefs(graph, "cup")
    v = graph.variable_index(0, 1)  # R_kitchen,cup
    assert mixed.beliefs[v, Relation.CONTAIN] == pytest.approx(mixed.weights[0], abs=1e-12)
    assert mixed.cases == ("kitchen", "bedroom", None)


def test_infer_relation_marginals_clamps_on_request(kb) -> None:
    entities = ["laptop", "bed", "sofa", "bedroom", "living room"]
    plain = infer_relation_marginals(entities, kb)
    clamped = infer_relation_marginals(entities, kb, clamp_room_of="laptop")
    assert plain.belief("laptop", "bedroom")[Relation.IN] > 0.9
    assert 0.6 < clamped.belief("laptop", "bedroom")[Relation.IN] < 0.75
    assert 0.2 < clamped.belief("laptop", "living room")[Relation.IN] < 0.35
    # the reverse pair is the inverse, as for plain marginals
    assert clamped.belief("bedroom", "laptop")[Relation.CONTAIN] == pytest.approx(
        clamped.belief("laptop", "bedroom")[Relation.IN]
    )


def test_bad_subjects(kb) -> None:
    graph = build_relation_graph(["cup", "counter", "kitchen"], kb)
    with pytest.raises(ValueError, match="is a room"):
        room_clamped_beliefs(graph, "kitchen")
    with pytest.raises(KeyError, match="no entity named"):
        room_clamped_beliefs(graph, "sofa")
    no_rooms = build_relation_graph(["cup", "counter", "table"], kb)
    with pytest.raises(ValueError, match="has none"):
        room_clamped_beliefs(no_rooms, "cup")
