"""Relatedness rho (the Disjoint part of F_CS): exact values on hand-made captions, and the search's
aims on the bundled KB through the relation graph (docs/knowledge_base.md, "Relatedness")."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from slim_fg.knowledge_base import load_knowledge_base
from slim_fg.knowledge_base.relation_counts import (
    KnowledgeConfig,
    PhraseMatcher,
    mine_captions,
    score_relations,
)
from slim_fg.paths import knowledge_dir
from slim_fg.relation_graph.build import Entity
from slim_fg.relation_graph.loopy_bp import BPConfig
from slim_fg.relation_graph.marginals import RelationMarginals, infer_relation_marginals
from slim_fg.relation_graph.relations import Relation
from slim_fg.vocabulary import load_vocabulary

DIS = int(Relation.DISJOINT)
IN = int(Relation.IN)
#: The particle filter couples an object to a neighbour when 1 - B(Disjoint) exceeds this.
NEIGHBOUR_THRESHOLD = 0.2

CAPTIONS = [
    "A cup on a table.",
    "a cup on the table",
    "a cup near a plate",
    "a plate on a table",
    "a cup in a kitchen",
    "a cup in the kitchen",
    "a cup in a bathroom",
]
#: No smoothing at all: rho is the raw formula.
RAW = dict(
    conceptnet_weight=0.0, room_neighbour_strength=0.0, room_prior_strength=0.0,
    object_prior_strength=0.0, comention_weight=0.0, relations_per_object=2.0,
    outside_room_share=0.3,
)


@pytest.fixture(scope="module")
def vocab():
    return load_vocabulary()


def _scores(vocab, **config):
    matcher = PhraseMatcher.build(vocab.classes)
    mined = mine_captions(matcher, CAPTIONS)
    return score_relations(mined, vocab, KnowledgeConfig(**config))


def _rho(vocab, scores, a, b):
    names = list(vocab.names)
    return scores.relatedness[names.index(a), names.index(b)]


def test_raw_formula_exact(vocab) -> None:
    s = _scores(vocab, **RAW)
    # object -> object: max partner share 2/3 (cup: table 2 of 3 matches) -> 1 - (1/3)^2
    assert _rho(vocab, s, "cup", "table") == pytest.approx(8 / 9, abs=1e-12)
    # cup -> plate: cup's share 1/3, plate's share 1/2 (1 of its 2 matches): max 1/2
    assert _rho(vocab, s, "cup", "plate") == pytest.approx(3 / 4, abs=1e-12)
    assert _rho(vocab, s, "plate", "table") == pytest.approx(3 / 4, abs=1e-12)
    # object -> room: P(kitchen | cup) = 2/3, P(bathroom | cup) = 1/3, odds form with pi_0 = 0.3
    assert _rho(vocab, s, "cup", "kitchen") == pytest.approx(26 / 29, abs=1e-12)
    assert _rho(vocab, s, "cup", "bathroom") == pytest.approx(13 / 19, abs=1e-12)
    assert _rho(vocab, s, "kitchen", "cup") == _rho(vocab, s, "cup", "kitchen")
    assert _rho(vocab, s, "cup", "bedroom") == 0.0
    # no room evidence and no smoothing: never in a room
    assert _rho(vocab, s, "table", "kitchen") == 0.0
    names = list(vocab.names)
    i, j = names.index("cup"), names.index("kitchen")
    b = s.distribution[i, j]
    assert b[DIS] == pytest.approx(3 / 29, abs=1e-12)
    assert b.sum() == pytest.approx(1.0, abs=1e-12)
    assert b[IN] > 0.9 * (26 / 29)  # the In share carries rho, Proximity a little


def test_room_group_prior_exact(vocab) -> None:
    # kappa_R = 1: the small-object group's rooms: (cup's 2 kitchen + 1/7) / (3 + 1), 7 rooms
    s = _scores(vocab, **{**RAW, "room_prior_strength": 1.0, "outside_room_share": 1e9})
    pi_kitchen = (2 + 1 / 7) / 4
    assert _rho(vocab, s, "plate", "kitchen") == pytest.approx(pi_kitchen, abs=1e-6)
    assert _rho(vocab, s, "cup", "kitchen") == pytest.approx((2 + pi_kitchen) / 4, abs=1e-6)
    # table (mid group) has no room evidence in its group: uniform
    assert _rho(vocab, s, "table", "kitchen") == pytest.approx(1 / 7, abs=1e-6)


def test_room_neighbour_prior_exact(vocab) -> None:
    # kappa_H = 3: the plate's related objects with rooms are the cup only (the table has none),
    # so the plate takes the cup's rooms: (0 + 3 * 2/3) / (0 + 3) = 2/3 -> odds form 26/29
    s = _scores(vocab, **{**RAW, "room_neighbour_strength": 3.0})
    assert _rho(vocab, s, "plate", "kitchen") == pytest.approx(26 / 29, abs=1e-12)
    assert _rho(vocab, s, "plate", "bathroom") == pytest.approx(13 / 19, abs=1e-12)
    # the cup's own evidence (3 captions) and its neighbours' (none have rooms) -> unchanged
    assert _rho(vocab, s, "cup", "kitchen") == pytest.approx(26 / 29, abs=1e-12)


def test_new_config_fields_validated() -> None:
    from slim_fg.errors import KnowledgeBaseError

    with pytest.raises(KnowledgeBaseError, match="relations_per_object"):
        KnowledgeConfig(relations_per_object=0.0)
    with pytest.raises(KnowledgeBaseError, match="outside_room_share"):
        KnowledgeConfig(outside_room_share=-1.0)
    with pytest.raises(KnowledgeBaseError, match="comention_weight"):
        KnowledgeConfig(comention_weight=float("nan"))


# ----------------------------------------------------------------------------- bundled KB
PAPER = ("sofa", "coffee table", "sink", "fridge", "bed", "desk", "coffee machine", "laptop", "cup",
         "kitchen", "living room", "bedroom", "bathroom")
#: The apartment's classes as the search builds its relation graph: one entity per class (three
#: counters and two sinks share their class's marginals; slim_fg.search.episode.episode_entities).
APARTMENT = (
    ("cup", "cup", "object"), ("desk", "desk", "object"), ("office chair", "chair", "object"),
    ("bed", "bed", "object"), ("fridge", "fridge", "object"), ("counter", "counter", "object"),
    ("sink", "sink", "object"), ("sofa", "sofa", "object"),
    ("coffee table", "coffee table", "object"), ("tv stand", "tv stand", "object"),
    ("tv", "tv", "object"), ("toilet", "toilet", "object"), ("bedroom", "bedroom", "room"),
    ("kitchen", "kitchen", "room"), ("living room", "living room", "room"),
    ("bathroom", "bathroom", "room"),
)
SCHEDULES = {"parallel": BPConfig(), "sequential": BPConfig(schedule="sequential", damping=0.0)}


@pytest.fixture(scope="module")
def kb():
    """The caption-only KB (knowledge/kb/captions.json): these checks calibrated the caption
    relatedness constants; the default KB mixes in ProcTHOR (tests/test_kb_eval.py scores it)."""
    return load_knowledge_base(knowledge_dir() / "kb" / "captions.json")


def _related(m: RelationMarginals, a: str, b: str) -> float:
    return float(1.0 - m.belief(a, b)[DIS])


@pytest.fixture(scope="module", params=list(SCHEDULES))
def paper_marginals(kb, request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return infer_relation_marginals(
            [Entity(n, n, "room" if kb.vocabulary.get(n).is_room else "object") for n in PAPER],
            kb, SCHEDULES[request.param])


@pytest.fixture(scope="module", params=list(SCHEDULES))
def apartment_marginals(kb, request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return infer_relation_marginals([Entity(*a) for a in APARTMENT], kb,  # type: ignore[arg-type]
                                        SCHEDULES[request.param])


def test_room_probabilities_sum_to_one(kb) -> None:
    """Inverting the odds form gives P(room | object), which sums to 1 over the room types."""
    pi0 = kb.config["outside_room_share"]
    rooms = [c.name for c in kb.vocabulary.rooms()]
    for obj in ("cup", "laptop", "coffee machine", "bed", "sink", "tv stand", "fridge"):
        rho = np.array([1.0 - kb.distribution(obj, r)[DIS] for r in rooms])
        p = pi0 * rho / (1.0 + pi0 - rho)
        assert p.sum() == pytest.approx(1.0, abs=1e-9)
    # the toilet's bathroom probability (0.97) hits the cap MAX_RELATEDNESS = 0.99 (Disjoint 0.01)
    assert kb.distribution("toilet", "bathroom")[DIS] == pytest.approx(0.01, abs=1e-12)


@pytest.mark.parametrize(("obj", "room"), [
    ("cup", "kitchen"), ("toilet", "bathroom"), ("bed", "bedroom"), ("fridge", "kitchen"),
    ("laptop", "office"), ("coffee machine", "kitchen"), ("sofa", "living room"),
])
def test_most_likely_room(kb, obj, room) -> None:
    rooms = [c.name for c in kb.vocabulary.rooms()]
    rel = {r: 1.0 - kb.distribution(obj, r)[DIS] for r in rooms}
    assert max(rel, key=rel.__getitem__) == room


def test_prior_object_pairs(kb) -> None:
    def rel(a, b):
        return 1.0 - kb.distribution(a, b)[DIS]

    assert rel("cup", "table") > 0.9 and rel("laptop", "desk") > 0.9
    assert rel("cup", "kitchen") > rel("cup", "bathroom") > rel("cup", "bedroom")
    assert rel("laptop", "sink") < 0.05 and rel("bed", "fridge") < 0.25
    # issue-2 orderings survive (the shape is unchanged)
    assert kb.distribution("laptop", "desk")[int(Relation.ON)] > kb.distribution("laptop", "desk")[IN]
    assert kb.distribution("bed", "bedroom")[IN] > kb.distribution("bed", "bedroom")[int(Relation.ON)]
    assert kb.distribution("toilet", "bathroom")[IN] > 0.8


def test_paper_entities_cup(paper_marginals) -> None:
    m = paper_marginals
    assert m.converged
    assert _related(m, "cup", "kitchen") > 0.8
    supports = [_related(m, "cup", x) for x in ("coffee table", "desk", "sink", "coffee machine")]
    assert sum(x > NEIGHBOUR_THRESHOLD for x in supports) >= 2
    assert _related(m, "cup", "bed") < NEIGHBOUR_THRESHOLD
    assert _related(m, "cup", "kitchen") > 10 * _related(m, "cup", "bathroom")


def test_paper_entities_laptop(paper_marginals) -> None:
    m = paper_marginals
    assert _related(m, "laptop", "desk") > 0.9
    assert max(_related(m, "laptop", r) for r in ("bedroom", "living room")) > 0.9
    assert _related(m, "laptop", "sink") < 0.01
    assert m.belief("laptop", "desk")[int(Relation.ON)] > m.belief("laptop", "desk")[IN]


def test_paper_entities_coffee_machine(paper_marginals) -> None:
    m = paper_marginals
    assert _related(m, "coffee machine", "kitchen") > 0.9
    assert _related(m, "coffee machine", "sink") > 0.5
    assert _related(m, "coffee machine", "bathroom") < 0.01


def test_apartment_cup(apartment_marginals) -> None:
    m = apartment_marginals
    assert m.converged
    assert _related(m, "cup", "kitchen") > 0.5
    assert _related(m, "cup", "counter") > NEIGHBOUR_THRESHOLD
    for far in ("bed", "sofa", "tv", "toilet", "office chair"):
        assert _related(m, "cup", far) < NEIGHBOUR_THRESHOLD
