"""Held-out ProcTHOR placements and caption relations: the deterministic splits and the score."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from slim_fg.knowledge_base import build_knowledge_base
from slim_fg.knowledge_base.heldout import (
    caption_heldout_counts,
    heldout_counts,
    mean_scores,
    receptacle_candidates,
    score_heldout,
    split_caption_lines,
    split_receptacles,
)
from slim_fg.knowledge_base.procthor import load_procthor_mapping
from slim_fg.knowledge_base.sources import SourceWeights
from slim_fg.vocabulary import load_vocabulary

DATA = Path(__file__).parent / "data" / "kb"
REC = DATA / "procthor_receptacles_tiny.json"
ANN = DATA / "procthor_annotations_tiny.json"


def test_split_deals_instances_alternately_per_receptacle() -> None:
    data = json.loads(REC.read_text())
    a, b = split_receptacles(data)
    # CounterTop: Cup 16 (instances 0-15) -> 8/8, Mug 13 (16-28) -> 7/6, CoffeeMachine 27 (29-55) -> 13/14
    assert a["CounterTop"] == {"Cup": {"count": 8}, "Mug": {"count": 7}, "CoffeeMachine": {"count": 13},
                               "Apple": {"count": 3}}
    assert b["CounterTop"]["CoffeeMachine"] == {"count": 14} and b["CounterTop"]["Apple"] == {"count": 2}
    # Fridge: Apple 5 -> 3/2, WineBottle 1 is instance 5 -> the second half only
    assert a["Fridge"] == {"Apple": {"count": 3}}
    assert b["Fridge"] == {"Apple": {"count": 2}, "WineBottle": {"count": 1}}
    for receptacle, objects in data.items():
        for obj, entry in objects.items():
            got = sum(h.get(receptacle, {}).get(obj, {"count": 0})["count"] for h in (a, b))
            assert got == entry["count"]
    assert split_receptacles(data) == (a, b)  # deterministic
    with pytest.raises(ValueError, match=r"Desk\.Cup"):
        split_receptacles({"Desk": {"Cup": {"count": 1.5}}})


def test_heldout_counts_map_types_and_score_exactly() -> None:
    mapping = load_procthor_mapping()
    counts = heldout_counts(json.loads(REC.read_text()), mapping)
    assert counts[("cup", "counter")] == 29  # Cup + Mug
    assert counts[("laptop", "desk")] == 33 and ("apple", "counter") not in counts
    candidates = receptacle_candidates(mapping)
    assert {"counter", "desk", "fridge", "sink", "cabinet"} <= set(candidates) and "cup" not in candidates

    kb = build_knowledge_base([REC, ANN], weights=SourceWeights({"procthor": 1.0}))
    one = {("laptop", "desk"): 2.0}
    s = score_heldout(kb, one, candidates)
    support = {c: kb.distribution("laptop", c)[0] + kb.distribution("laptop", c)[1] for c in candidates}
    assert s.mean_log_p == pytest.approx(math.log(support["desk"] / sum(support.values())))
    assert s.top1 == 1.0 and s.mrr == 1.0 and s.placements == 2.0 and s.pairs == 1
    both = mean_scores([s, score_heldout(kb, {("cup", "desk"): 6.0}, candidates)])
    assert both.placements == 8.0 and both.pairs == 2
    with pytest.raises(ValueError, match="no held-out"):
        score_heldout(kb, {}, candidates)


def test_training_on_the_heldout_half_scores_better() -> None:
    """The score measures what it should: ProcTHOR counts of the test pairs raise the held-out log p."""
    mapping = load_procthor_mapping()
    candidates = receptacle_candidates(mapping)
    test = heldout_counts(json.loads(REC.read_text()), mapping)
    with_counts = build_knowledge_base([REC, ANN, DATA / "sentences.txt"])
    without = build_knowledge_base([ANN, DATA / "sentences.txt"])
    assert score_heldout(with_counts, test, candidates).mean_log_p > score_heldout(without, test, candidates).mean_log_p


def test_caption_split_keeps_blocks_whole_and_every_line_once() -> None:
    lines = [f"caption {i}" for i in range(12)]
    a, b = split_caption_lines(lines, block=5)
    assert a == lines[0:5] + lines[10:12] and b == lines[5:10]
    assert sorted(a + b, key=lines.index) == lines
    assert split_caption_lines(lines) == (lines, [])  # default block: 500 lines
    with pytest.raises(ValueError, match="block"):
        split_caption_lines(lines, block=0)


def test_caption_heldout_counts_supports_and_rooms() -> None:
    """Matches as the KB counts them: "on" / "in" a receptacle are supports, "in" a room a room."""
    vocab = load_vocabulary()
    candidates = receptacle_candidates(load_procthor_mapping())
    captions = [
        "a cup on the dining table next to a laptop",
        "a cup sitting on a kitchen counter",
        "a laptop on a desk in the bedroom",
        "a cup in the kitchen",
        "a kitchen counter with a cup on it",
    ]
    supports, rooms = caption_heldout_counts(captions, vocab, candidates)
    assert supports[("cup", "counter")] == 2  # "cup ... on a counter" and "counter with a cup on it"
    assert supports[("laptop", "desk")] == 1 and supports[("cup", "dining table")] == 1
    assert rooms[("cup", "kitchen")] == 1
    assert all(c in candidates for _, c in supports)
    assert all(vocab.get(r).category == "room" for _, r in rooms)
    # scored like the ProcTHOR placements, with the room classes as the candidates
    kb = build_knowledge_base([DATA / "sentences.txt"])
    room_classes = tuple(c.name for c in vocab.classes if c.category == "room")
    s = score_heldout(kb, rooms, room_classes)
    want = 0.0
    for (obj, room), n in rooms.items():
        p_in = {r: kb.distribution(obj, r)[0] for r in room_classes}
        want += n * math.log(max(p_in[room] / sum(p_in.values()), 1e-6))
    assert s.mean_log_p == pytest.approx(want / sum(rooms.values()))
