"""Held-out ProcTHOR placements: the deterministic split and the score (tools/choose_kb_weights.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from slim_fg.knowledge_base import build_knowledge_base
from slim_fg.knowledge_base.heldout import (
    heldout_counts,
    mean_scores,
    receptacle_candidates,
    score_heldout,
    split_receptacles,
)
from slim_fg.knowledge_base.procthor import load_procthor_mapping
from slim_fg.knowledge_base.sources import SourceWeights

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
