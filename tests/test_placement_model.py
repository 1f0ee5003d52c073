"""The placement model P(room | object) x P(support | object, room) against brute-force enumeration.

A hand-made KB where the corpus says: cup in the kitchen 0.6, in the bedroom 0.4; given the
bedroom, on the desk 0.8 (Housekeep-style votes). The relation stage must then put the cup on a
bedroom desk with 0.4 x 0.8 = 0.32 (the paper's graph, which multiplies the cup's and the desk's
room beliefs, gives far less), and a target's prior on one instance must not depend on which
other classes the scene holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from slim_fg.knowledge_base.store import RoomSupportVotes
from slim_fg.relation_graph.placement_model import PlacementModel, PlacementModelConfig
from slim_fg.relation_graph.relations import Relation

CLASSES = ("cup", "desk", "table", "kitchen", "bedroom")
ROOMS = {"kitchen", "bedroom"}


@dataclass(frozen=True)
class _Class:
    name: str

    @property
    def is_room(self) -> bool:
        return self.name in ROOMS


@dataclass
class _Vocabulary:
    classes: tuple[_Class, ...] = tuple(_Class(c) for c in CLASSES)


@dataclass
class _KB:
    """The parts of a KnowledgeBase the placement model reads."""

    counts_array: np.ndarray
    room_support: dict[str, Any]
    vocabulary: _Vocabulary = field(default_factory=_Vocabulary)
    source_counts: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def classes(self) -> tuple[str, ...]:
        return CLASSES

    def index(self, name: str) -> int:
        return CLASSES.index(name)

    def distribution(self, a: str, b: str) -> np.ndarray:
        row = np.zeros(6)
        row[Relation.ON] = 0.7
        row[Relation.DISJOINT] = 0.3
        return row


def _kb() -> _KB:
    k = len(CLASSES)
    counts = np.zeros((k, k, 6))
    cup, desk, table, kitchen, bedroom = range(k)
    counts[cup, kitchen, Relation.IN] = 600.0
    counts[cup, bedroom, Relation.IN] = 400.0
    counts[cup, desk, Relation.ON] = 50.0
    counts[cup, table, Relation.ON] = 50.0
    counts[desk, bedroom, Relation.IN] = 100.0
    counts[table, kitchen, Relation.IN] = 100.0
    plausible = np.zeros((k, k, k))
    judged = np.zeros((k, k, k))
    judged[cup, bedroom, desk] = judged[cup, bedroom, table] = 10.0
    plausible[cup, bedroom, desk] = 8.0
    plausible[cup, bedroom, table] = 2.0
    judged[cup, kitchen, table] = 10.0
    plausible[cup, kitchen, table] = 9.0
    return _KB(counts, {"housekeep": RoomSupportVotes(plausible, judged)})


CONFIG = PlacementModelConfig(source_weights={}, support_pseudocount=1e-9, room_pseudocount=1e-9,
                              housekeep_weight=1.0, room_direct_weight=1.0)


def test_rooms_and_supports_follow_the_corpus():
    model = PlacementModel(_kb(), CONFIG)
    assert model.room("cup") == pytest.approx({"kitchen": 0.6, "bedroom": 0.4})
    assert model.support("cup", "bedroom")["desk"] == pytest.approx(0.8)
    assert model.support("cup", "kitchen")["table"] == pytest.approx(1.0)


def test_cup_on_a_bedroom_desk_is_the_product_against_enumeration():
    model = PlacementModel(_kb(), CONFIG)
    presence = {"desk": {"bedroom": 1.0}, "table": {"kitchen": 1.0}}
    rows = model.target_rows("cup", ["desk", "table"], ["kitchen", "bedroom"], presence)
    # brute force: enumerate every (room, support) of the generative model
    p_room = {"kitchen": 0.6, "bedroom": 0.4}
    p_support = {"kitchen": {"desk": 0.0, "table": 1.0}, "bedroom": {"desk": 0.8, "table": 0.2}}
    on_desk = sum(p_room[r] * p_support[r]["desk"] * presence["desk"].get(r, 0.0) for r in p_room)
    assert on_desk == pytest.approx(0.32)
    assert rows["desk"][Relation.ON] + rows["desk"][Relation.IN] == pytest.approx(on_desk, abs=0.01)
    assert rows["bedroom"][Relation.IN] == pytest.approx(0.4)
    assert rows["table"][Relation.ON] == pytest.approx(0.6, abs=0.01)  # kitchen table, 0.6 x 1
    for row in rows.values():
        assert row.sum() == pytest.approx(1.0)


def test_pairwise_part_counts_the_room_once():
    """Without Housekeep: P(s | o, r) proportional to P(s | o) P(r | s) (Bayes), so a desk, which
    stands only in bedrooms, takes all of the cup's support mass given the bedroom."""
    config = PlacementModelConfig(source_weights={}, support_pseudocount=1e-9, room_pseudocount=1e-9,
                                  housekeep_weight=0.0, room_direct_weight=1.0)
    model = PlacementModel(_kb(), config)
    assert model.support("cup", "bedroom")["desk"] == pytest.approx(1.0)
    assert model.support("cup")["desk"] == pytest.approx(0.5)


def test_prior_of_an_instance_does_not_depend_on_the_other_classes():
    model = PlacementModel(_kb(), CONFIG)
    alone = model.prior("cup", ["desk"], ["kitchen", "bedroom"])
    both = model.prior("cup", ["desk", "table"], ["kitchen", "bedroom"])
    assert alone.support_probability("desk", "bedroom") == both.support_probability("desk", "bedroom")
    np.testing.assert_allclose(alone.room, both.room)
    # the rooms are renormalised over the scene's rooms (the target is in this home)
    one_room = model.prior("cup", ["desk"], ["bedroom"])
    np.testing.assert_allclose(one_room.room, [1.0])


def test_bundled_kb_laptop_room_ranking_does_not_depend_on_the_entities():
    """The laptop's rooms keep their order on the paper's 13 entities and on the apartment's."""
    from slim_fg.cli.marginals import PAPER_ENTITIES
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.paths import default_scene_path
    from slim_fg.relation_graph.build import make_entities
    from slim_fg.relation_graph.scene_marginals import class_marginals, scene_entities
    from slim_fg.scene.scene_file import load_scene
    from slim_fg.search.episode import resolve_target

    kb = load_knowledge_base()
    paper = ["laptop", *(e for e in PAPER_ENTITIES if e != "laptop")]
    m_paper, _ = class_marginals(list(make_entities(paper, kb.vocabulary)), relation_model="placement")
    scene = load_scene(default_scene_path())
    m_apt, _ = class_marginals(scene_entities(scene, resolve_target(scene, "laptop")), relation_model="placement")
    rooms = ("bedroom", "living room", "kitchen", "bathroom")
    a = [m_paper.belief("laptop", r)[Relation.IN] for r in rooms]
    b = [m_apt.belief("laptop", r)[Relation.IN] for r in rooms]
    assert list(np.argsort(a)) == list(np.argsort(b))
    np.testing.assert_allclose(a, b)


# --- the model conditioned on one home -----------------------------------------------------------
from slim_fg.relation_graph.home_placement import (  # noqa: E402
    HomeModelConfig,
    HomeSupports,
    home_placement,
    room_scores,
)

#: A toy home: a kitchen with two tables, two bedrooms (one with a desk and a table, one with
#: nothing), areas in m^2.
TOY = HomeSupports(
    ids=("t1", "t2", "d1", "t3"),
    classes=("table", "table", "desk", "table"),
    rooms=("k", "k", "b1", "b1"),
    room_classes=("kitchen", "kitchen", "bedroom", "bedroom"),
    area=np.array([1.0, 3.0, 1.0, 1.0]),
    all_rooms=(("k", "kitchen"), ("b1", "bedroom"), ("b2", "bedroom")),
)


def _brute_force_rejection(model: PlacementModel) -> dict[str, float]:
    """Enumerate "pick (r, c) from P(r | cup) P(c | cup, r), a room of class r uniformly, an
    instance of c there uniformly; start again if there is none" and condition on success."""
    mass = dict.fromkeys(TOY.ids, 0.0)
    for r in ("kitchen", "bedroom"):
        rooms = [rid for rid, rc in TOY.all_rooms if rc == r]
        for c, p_c in model.support("cup", r).items():
            p = model.room("cup")[r] * p_c
            for rid in rooms:
                here = [k for k in range(len(TOY)) if TOY.rooms[k] == rid and TOY.classes[k] == c]
                for k in here:
                    mass[TOY.ids[k]] += p / len(rooms) / len(here)
    total = sum(mass.values())
    return {k: v / total for k, v in mass.items()}


def test_home_model_is_the_rejection_sampler_at_kappa_0():
    model = PlacementModel(_kb(), CONFIG)
    p = home_placement(model, "cup", TOY, HomeModelConfig(instance_exponent=0.0, temperature=1.0))
    expected = _brute_force_rejection(model)
    np.testing.assert_allclose(p, [expected[i] for i in TOY.ids], rtol=1e-12)
    assert p.sum() == pytest.approx(1.0)
    # by hand: kitchen 0.6 x table 1 split over 2 tables; bedroom 0.4 x (desk 0.8 | table 0.2) / 2 rooms
    raw = np.array([0.3, 0.3, 0.4 * 0.8 / 2, 0.4 * 0.2 / 2])
    np.testing.assert_allclose(p, raw / raw.sum())


def test_home_model_instances_and_sizes():
    model = PlacementModel(_kb(), CONFIG)
    per_instance = home_placement(model, "cup", TOY, HomeModelConfig(instance_exponent=1.0, temperature=1.0))
    raw = np.array([0.6, 0.6, 0.4 * 0.8, 0.4 * 0.2])  # every instance a place of its own
    np.testing.assert_allclose(per_instance, raw / raw.sum())
    sized = home_placement(model, "cup", TOY, HomeModelConfig(instance_exponent=1.0, size_exponent=1.0, temperature=1.0))
    # the home's tables have mean area 5/3: each weighs its area / (5/3); the desk is alone
    raw = np.array([0.6 * 0.6, 0.6 * 1.8, 0.4 * 0.8, 0.4 * 0.2 * 0.6])
    np.testing.assert_allclose(sized, raw / raw.sum())
    hot = home_placement(model, "cup", TOY, HomeModelConfig(instance_exponent=1.0, temperature=2.0))
    np.testing.assert_allclose(hot, np.sqrt(per_instance) / np.sqrt(per_instance).sum())
    rooms = room_scores(per_instance, TOY, ("kitchen", "bedroom"))
    assert rooms["kitchen"] + rooms["bedroom"] == pytest.approx(1.0)
    assert home_placement(model, "cup", TOY, exclude="t1")[0] == 0.0


def test_home_model_room_follows_the_supports_the_home_has():
    """A home whose only desk is in the bedroom and whose kitchen has none: the laptop-like
    preference for desks moves the room toward the bedroom (what no class-level model can do)."""
    model = PlacementModel(_kb(), CONFIG)
    no_kitchen_table = HomeSupports(("d1",), ("desk",), ("b1",), ("bedroom",), np.ones(1),
                                    (("k", "kitchen"), ("b1", "bedroom")))
    p = home_placement(model, "cup", no_kitchen_table)
    assert room_scores(p, no_kitchen_table, ("kitchen", "bedroom")) == {"kitchen": 0.0, "bedroom": 1.0}


def test_counted_placements_given_the_room_and_no_double_counting():
    """Count sources sharpen P(s | o, r); ProcTHOR's receptacle counts and AI2-THOR's placements
    (counted from the same rooms) never both count."""
    kb = _kb()
    k = len(CLASSES)
    cup, desk, table, kitchen, bedroom = range(k)
    n = np.zeros((k, k, k))
    n[cup, bedroom, table] = 30.0
    kb.room_support["ithor"] = RoomSupportVotes(n, np.where(n > 0, 30.0, 0.0))
    config = PlacementModelConfig(source_weights={}, support_pseudocount=1e-9, room_pseudocount=1e-9,
                                  housekeep_weight=0.0, conditional_weights={"ithor": 1.0},
                                  conditional_pseudocount=10.0)
    model = PlacementModel(kb, config)
    # (30 placements on the table + 10 x P_pair(table | cup, bedroom) = 0) / (30 + 10)
    assert model.support("cup", "bedroom")["table"] == pytest.approx(30.0 / 40.0)
    assert model.support("cup", "bedroom")["desk"] == pytest.approx(10.0 / 40.0)
    # the same pairwise counts under the names procthor and ithor: with both weighed, once
    pair = np.zeros((k, k, 6))
    pair[cup, desk, Relation.ON] = 40.0
    pair[cup, kitchen, Relation.IN] = 5.0
    both = _KB(np.zeros((k, k, 6)), {}, source_counts={"procthor": pair, "ithor": pair})
    alone = _KB(np.zeros((k, k, 6)), {}, source_counts={"ithor": pair})
    weights = {"procthor": 1.0, "ithor": 1.0}
    m_both = PlacementModel(both, PlacementModelConfig(source_weights=weights))
    m_alone = PlacementModel(alone, PlacementModelConfig(source_weights=weights))
    np.testing.assert_allclose(m_both.support_given_object, m_alone.support_given_object)
    assert not np.allclose(m_both.direct_room, m_alone.direct_room)  # the room scores are another table
    np.testing.assert_allclose(PlacementModel(both, PlacementModelConfig(source_weights=weights).without(["ithor"]))
                               .support_given_object, m_alone.support_given_object)


def test_explain_covers_the_counted_homes_and_the_home_model():
    """``kb marginals --explain``: each source's weight in the KB and in the placement model, the
    placements counted per room type, and step 5 equal to the home model on the entities' home."""
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.relation_graph.explain import explain_support
    from slim_fg.relation_graph.home_placement import DEFAULT_HOME_CONFIG

    kb = load_knowledge_base()
    rooms, supports = ["kitchen", "bedroom"], ["desk", "counter"]
    text = explain_support(kb, "cup", "desk", rooms, supports=supports)
    model = PlacementModel(kb)
    assert text.sources["homes"]["weight"] == 0 and text.sources["homes"]["model_weight"] == 4
    table = kb.room_support_table("cup", source="homes")
    r, s = table.rooms.index("bedroom"), table.supports.index("desk")
    assert text.counted["bedroom"]["homes"] == 4 * table.plausible[r, s]  # weighted: homes weigh 4
    cells = [(c, room) for c in ("desk", "counter") for room in rooms]
    home = HomeSupports(tuple(f"{c}@{room}" for c, room in cells), tuple(c for c, _ in cells),
                        tuple(room for _, room in cells), tuple(room for _, room in cells), np.ones(4),
                        (("kitchen", "kitchen"), ("bedroom", "bedroom")))
    p = home_placement(model, "cup", home, DEFAULT_HOME_CONFIG)
    assert text.home == pytest.approx({"kitchen": p[0], "bedroom": p[1]})
    lines = "\n".join(text.lines())
    assert "homes       weight 0 (placement model 4)" in lines and "counted in bedrooms (x weight): homes" in lines
    assert "its receptacle counts come from the same iTHOR rooms" in lines and lines.count("\n5. In one home") == 1


def test_home_prior_gives_the_belief_stage_the_home_models_instance_mass():
    from slim_fg.relation_graph.home_placement import home_prior

    model = PlacementModel(_kb(), CONFIG)
    config = HomeModelConfig(instance_exponent=1.0, temperature=1.0)
    p = home_placement(model, "cup", TOY, config)
    prior = home_prior(model, "cup", TOY, config, rest=0.2)
    for k in range(len(TOY)):  # the belief stage: P(r) P(c | r) / n(c, r)
        r, c = TOY.room_classes[k], TOY.classes[k]
        n = sum(1 for j in range(len(TOY)) if TOY.room_classes[j] == r and TOY.classes[j] == c)
        assert prior.room_probability(r) * prior.support_probability(c, r) / n == pytest.approx(0.8 * p[k])
    with pytest.raises(ValueError, match="rest"):
        home_prior(model, "cup", TOY, config, rest=1.0)
