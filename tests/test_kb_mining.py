"""Mining rules on hand-written sentences: exact counts, denominators, inverses, invalid pairs."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from slim_fg.knowledge_base import build_knowledge_base, valid_relations
from slim_fg.knowledge_base.corpus import open_corpus
from slim_fg.knowledge_base.relation_counts import (
    P_CONTAIN,
    P_IN,
    P_ON,
    P_PROX,
    P_SUPPORT,
    PhraseMatcher,
    mine_captions,
    mine_conceptnet,
    mine_query_counts,
)
from slim_fg.relation_graph.relations import INVERSE_INDEX, RELATIONS, invert_distribution
from slim_fg.vocabulary import load_vocabulary

DATA = Path(__file__).parent / "data" / "kb"
VOCAB = load_vocabulary()
MATCHER = PhraseMatcher.build(VOCAB.classes)
IDX = {n: i for i, n in enumerate(VOCAB.names)}
PATTERN = {"In": P_IN, "On": P_ON, "Proximity": P_PROX, "Contain": P_CONTAIN, "Support": P_SUPPORT}


def _named(counter: Counter) -> dict:
    out = {}
    for key, n in counter.items():
        if len(key) == 3:
            p, x, y = key
            name = next(k for k, v in PATTERN.items() if v == p)
            out[(name, VOCAB.names[x], VOCAB.names[y])] = n
        else:
            p, y = key
            name = next(k for k, v in PATTERN.items() if v == p)
            out[(name, VOCAB.names[y])] = n
    return out


def test_exact_counts_on_hand_written_sentences() -> None:
    captions = list(open_corpus(DATA / "sentences.txt").records())
    mined = mine_captions(MATCHER, captions)
    assert mined.captions == 14
    assert _named(mined.matches) == {
        ("On", "laptop", "desk"): 1,  # "laptop computer" (multi-word synonym), "on top of", gap
        ("Proximity", "coffee machine", "fridge"): 1,  # case, hyphen, plural synonym, "!"
        ("On", "cup", "table"): 1,  # subject list "a cup and a plate"
        ("On", "plate", "table"): 1,
        ("Contain", "kitchen", "oven"): 1,  # "ROOM with X, Y and Z"
        ("Contain", "kitchen", "fridge"): 1,
        ("Contain", "kitchen", "sink"): 1,
        ("Support", "table", "laptop"): 1,  # "table with a laptop on it"
        ("In", "sofa", "living room"): 1,  # couch = sofa, multi-word room
        ("On", "book", "shelf"): 1,  # plurals "books", "shelves"
        ("In", "cup", "microwave"): 1,  # mug = cup, "is inside"
        ("Proximity", "coffee table", "sofa"): 1,  # "in front of" is not "in"
        ("Contain", "bathroom", "toilet"): 1,
        ("Proximity", "sink", "toilet"): 1,
        ("On", "laptop", "kitchen"): 1,  # mined, zeroed later as invalid
    }
    # every "REL Y" counts, with or without a vocabulary subject ("a dog sleeping on the bed",
    # and "a cup. on the table" where the full stop ends the pattern)
    assert _named(mined.denominators) == {
        ("On", "desk"): 1,
        ("Proximity", "fridge"): 1,
        ("On", "table"): 2,
        ("In", "living room"): 1,
        ("On", "shelf"): 1,
        ("On", "bed"): 1,
        ("In", "microwave"): 1,
        ("Proximity", "sofa"): 1,
        ("Proximity", "toilet"): 1,
        ("On", "kitchen"): 1,
    }
    assert mined.mentions[IDX["cup"]] == 3
    assert mined.mentions[IDX["table"]] == 3
    assert mined.cooccurrence[tuple(sorted((IDX["cup"], IDX["table"])))] == 2


def test_longest_phrase_first_and_whole_words() -> None:
    names = VOCAB.names
    mentioned, _, _ = MATCHER.analyze("A coffee table, a tablet and a cupboard")
    assert [names[c] for c in mentioned] == ["coffee table", "cabinet"]  # not table, not cup
    mentioned, matches, _ = MATCHER.analyze("a Dining Table in the dining room")
    assert [(names[x], names[y]) for _, x, y in matches] == [("dining table", "dining room")]


def test_query_count_cache() -> None:
    mined = mine_query_counts(MATCHER, open_corpus(DATA / "queries.tsv").records())
    cup, table, desk, laptop = IDX["cup"], IDX["table"], IDX["desk"], IDX["laptop"]
    assert mined.matches == Counter(
        {(P_ON, cup, table): 120, (P_IN, cup, table): 3, (P_ON, laptop, desk): 40}
    )
    assert mined.denominators == Counter({(P_ON, table): 1000, (P_IN, table): 50, (P_ON, desk): 90})
    assert mined.mentions == Counter({cup: 5000, table: 9000})
    assert mined.cooccurrence == Counter({(cup, table): 800})


def test_query_counts_give_the_papers_frequency(tmp_path: Path) -> None:
    kb = build_knowledge_base([DATA / "queries.tsv"])
    freq = kb.frequencies("cup", "table")
    assert freq["On"] == 120 / 1000  # #"cup on the table" / #"on the table"
    assert freq["In"] == 3 / 50
    assert kb.frequencies("table", "cup")["Support"] == 120 / 1000  # inverse relation
    assert kb.counts("table", "cup") == {
        "In": 0, "On": 0, "Contain": 3, "Support": 120, "Proximity": 0, "Disjoint": 5000 - 800,
    }
    assert kb.support("cup", "table") == 123


def test_conceptnet_edges() -> None:
    mined = mine_conceptnet(VOCAB, open_corpus(DATA / "conceptnet_tiny.tsv").records())
    assert mined.captions == 4  # the French edge is skipped as another language
    assert mined.conceptnet == Counter(
        {
            (IDX["coffee machine"], IDX["kitchen"]): 2.0,
            (IDX["cup"], IDX["cabinet"]): 1.0,  # "/n" sense suffix dropped, cupboard = cabinet
            (IDX["cup"], IDX["kitchen"]): 0.5,  # plural "mugs"
        }
    )


def test_denominators_and_frequencies(tmp_path: Path) -> None:
    corpus = tmp_path / "c.txt"
    corpus.write_text(
        "a cup on the table\nA cup on a table.\na plate on the table\na dog on the table\n"
        "a cup in the sink\na kitchen with a sink\n"
    )
    kb = build_knowledge_base([corpus])
    assert kb.frequencies("cup", "table")["On"] == 2 / 4
    assert kb.frequencies("plate", "table")["On"] == 1 / 4
    assert kb.frequencies("table", "cup")["Support"] == 2 / 4
    assert kb.frequencies("cup", "sink")["In"] == 1.0
    # "kitchen with a sink" counts as "sink in kitchen" in numerator and denominator
    assert kb.frequencies("sink", "kitchen")["In"] == 1.0
    assert kb.counts("kitchen", "sink")["Contain"] == 1
    i = kb.index("table")
    assert kb.denominators[:, i].tolist() == [0, 4, 0]


def test_invalid_expressions_are_zeroed(tmp_path: Path) -> None:
    corpus = tmp_path / "c.txt"
    corpus.write_text("a laptop on the kitchen\n" * 5 + "a kitchen in the bedroom\n" * 3)
    kb = build_knowledge_base([corpus])
    assert kb.counts("laptop", "kitchen")["On"] == 5  # raw counts are kept
    assert kb.frequencies("laptop", "kitchen")["On"] == 0.0
    assert kb.distribution("laptop", "kitchen")[RELATIONS.index("On")] == 0.0
    assert kb.distribution("kitchen", "laptop")[RELATIONS.index("Support")] == 0.0
    assert kb.counts("kitchen", "bedroom")["In"] == 3
    d = kb.distribution("kitchen", "bedroom")
    assert d[RELATIONS.index("In")] == d[RELATIONS.index("Contain")] == 0.0
    assert d[RELATIONS.index("On")] == d[RELATIONS.index("Support")] == 0.0


@pytest.mark.parametrize(
    ("subject", "obj", "expected"),
    [
        ("laptop", "kitchen", [True, False, False, False, True, True]),
        ("kitchen", "laptop", [False, False, True, False, True, True]),
        ("kitchen", "bedroom", [False, False, False, False, True, True]),
        ("cup", "table", [True, True, False, True, True, True]),
        ("bed", "cup", [False, False, True, True, True, True]),
        ("sofa", "cup", [False, False, True, True, True, True]),
        ("cup", "sofa", [True, True, False, False, True, True]),
    ],
)
def test_valid_relations_rule(subject: str, obj: str, expected: list[bool]) -> None:
    mask = valid_relations(VOCAB.get(subject), VOCAB.get(obj))
    assert mask.tolist() == expected
    assert valid_relations(VOCAB.get(obj), VOCAB.get(subject)).tolist() == mask[INVERSE_INDEX].tolist()


def test_every_pair_is_a_proper_distribution_and_inverse(tmp_path: Path) -> None:
    kb = build_knowledge_base([DATA / "sentences.txt"])
    names = kb.classes
    dist = kb.distribution_matrix()
    off = ~np.eye(len(names), dtype=bool)
    assert np.all(dist >= 0)
    np.testing.assert_allclose(dist.sum(axis=-1)[off], 1.0, atol=1e-12)
    np.testing.assert_array_equal(dist.transpose(1, 0, 2), invert_distribution(dist))
    np.testing.assert_array_equal(kb.counts_array.transpose(1, 0, 2)[..., :5], kb.counts_array[..., INVERSE_INDEX][..., :5])
    # a pair that never occurs still gets a proper, smoothed distribution
    d = kb.distribution("toothbrush", "scissors")
    assert d.sum() == pytest.approx(1.0) and np.all(d[[0, 1, 2, 3, 4]] > 0)
    assert kb.support("toothbrush", "scissors") == 0
