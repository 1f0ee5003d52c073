"""ProcTHOR placement statistics as a corpus, source weights and per-source counts."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from slim_fg.cli.main import main
from slim_fg.errors import KnowledgeBaseError
from slim_fg.knowledge_base import (
    build_knowledge_base,
    detect_format,
    load_knowledge_base,
    save_knowledge_base,
)
from slim_fg.knowledge_base.sources import SourceWeights, parse_sources

DATA = Path(__file__).parent / "data" / "kb"
REC = DATA / "procthor_receptacles_tiny.json"
ANN = DATA / "procthor_annotations_tiny.json"
ONE = SourceWeights({"procthor": 1.0})


def test_detected_from_content() -> None:
    assert detect_format(REC) == "procthor"
    assert detect_format(ANN) == "procthor"
    assert detect_format(DATA / "coco_tiny.json") == "coco-json"


def test_exact_counts_and_inverses() -> None:
    kb = build_knowledge_base([REC, ANN], weights=ONE)
    cup_counter = kb.counts("cup", "counter")
    assert cup_counter["On"] == 16 + 13  # Cup and Mug are both "cup"
    assert kb.counts("counter", "cup")["Support"] == 29
    assert kb.counts("coffee machine", "counter")["On"] == 27
    assert kb.counts("laptop", "desk")["On"] == 33 and kb.counts("cup", "desk")["On"] == 6
    assert kb.counts("bottle", "fridge")["In"] == 1  # Fridge holds In
    assert kb.counts("fridge", "bottle")["Contain"] == 1
    # rooms: instances * score / 2; Mug 5 instances, bedroom score 1 -> 2.5
    assert kb.counts("cup", "kitchen")["In"] == 31 + 5
    assert kb.counts("cup", "bedroom")["In"] == 2.5
    assert kb.counts("laptop", "living room")["In"] == 31 and kb.counts("laptop", "kitchen")["In"] == 0
    unmapped = {c["file"]: c.get("unmapped") for c in kb.provenance["corpora"]}
    assert unmapped == {REC.name: {"Apple": 10}, ANN.name: {"Apple": 31}}


def test_weights_scale_counts_and_show_sources(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    kb = build_knowledge_base([REC, ANN, DATA / "sentences.txt"], weights=SourceWeights({"procthor": 2.0}))
    assert kb.counts("cup", "counter")["On"] >= 58
    path = save_knowledge_base(kb, tmp_path / "kb.json")
    again = load_knowledge_base(path)
    parts = again.pair_record("mug", "counter")["sources"]
    assert parts["procthor"]["weight"] == 2.0 and parts["procthor"]["counts"]["On"] == 29
    assert parts["procthor"]["share"] + parts["captions"]["share"] == pytest.approx(1.0)
    assert main(["kb", "show", str(path), "--pair", "cup", "counter"]) == 0
    out = capsys.readouterr().out
    assert "procthor     weight 2, share" in out and "captions" in out


def test_weight_and_sources_parsing() -> None:
    assert SourceWeights.parse("procthor=1,captions=1,conceptnet=0.5").weight("conceptnet") == 0.5
    assert SourceWeights.parse("procthor=2").weight("captions") == 1.0
    with pytest.raises(KnowledgeBaseError, match="unknown source 'pictures'"):
        SourceWeights.parse("pictures=1")
    with pytest.raises(KnowledgeBaseError, match="SOURCE=NUMBER"):
        SourceWeights.parse("procthor=lots")
    with pytest.raises(KnowledgeBaseError, match="unknown source"):
        parse_sources("captions,tv")


def test_sources_filter_cli(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    assert main(["kb", "build", str(REC), str(DATA / "sentences.txt"), "--sources", "procthor", "--out", str(out)]) == 0
    assert [c["file"] for c in load_knowledge_base(out).provenance["corpora"]] == [REC.name]


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        ({"CounterTop": [1, 2]}, ":CounterTop: expected an object of object types"),
        ({"CounterTop": {"Cup": {"count": -3}}}, ":CounterTop.Cup.count: expected a non-negative number"),
        ({"CounterTop": {"Cup": {"count": "many"}}}, ":CounterTop.Cup.count: expected a non-negative number"),
        ({"Windowsill": {"Cup": {"count": 2}}}, ":Windowsill: unknown receptacle relation"),
        ({"instances": {"Cup": 3}, "inKitchens": {"Cup": 5}, "inLivingRooms": {}, "inBedrooms": {},
          "inBathrooms": {}}, ":inKitchens.Cup: expected a non-negative number in [0, 2]"),
        ({"instances": {"Cup": 3}, "inKitchens": {"Cup": 1}}, ":inLivingRooms: expected an object of room scores"),
    ],
)
def test_bad_procthor_file(tmp_path: Path, capsys: pytest.CaptureFixture[str], payload: object, message: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(payload))
    out = tmp_path / "kb.json"
    assert main(["kb", "build", str(bad), "--format", "procthor", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad) + message in err
    assert not out.exists()
