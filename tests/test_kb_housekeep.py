"""Housekeep's placement judgements as a source: reader, mapping, conditional table, KB file."""

from __future__ import annotations

import csv
import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import CorpusError, KnowledgeBaseError
from slim_fg.knowledge_base import (
    build_knowledge_base,
    bundled_corpora,
    detect_format,
    load_knowledge_base,
    save_knowledge_base,
)
from slim_fg.knowledge_base.housekeep import (
    ANNOTATORS,
    load_housekeep_mapping,
    load_housekeep_splits,
    mine_housekeep,
    read_housekeep,
)
from slim_fg.knowledge_base.sources import DEFAULT_WEIGHTS, SourceWeights
from slim_fg.knowledge_base.store import kb_from_dict, kb_to_dict
from slim_fg.paths import knowledge_dir
from slim_fg.vocabulary import load_vocabulary

DATA = Path(__file__).parent / "data" / "kb"
TINY = DATA / "housekeep_tiny.csv"
HEADER = "object,room,receptacle,correct,misplaced,implausible,mean_correct_rank"
ONE = SourceWeights({"housekeep": 1.0})


@pytest.fixture(scope="module")
def tiny():
    return build_knowledge_base([TINY], weights=ONE)


def test_detected_from_header(tmp_path: Path) -> None:
    assert detect_format(TINY) == "housekeep"
    bundled = [p for p in bundled_corpora() if detect_format(p) == "housekeep"]
    assert [p.name for p in bundled] == ["placements.csv.gz"]
    assert bundled_corpora(["housekeep"]) == bundled
    short = tmp_path / "no_rank.txt"  # any name; the header decides, without the rank column too
    short.write_text("object,room,receptacle,correct,misplaced,implausible\ncup,kitchen,counter,3,7,0\n")
    assert detect_format(short) == "housekeep"
    captions = tmp_path / "captions.csv"
    captions.write_text("caption,object\na cup on a table,cup\n")
    assert detect_format(captions) == "csv"
    assert detect_format(TINY, text_column="object") == "csv"  # --text-column: a caption CSV


def test_conditional_table_of_real_rows(tiny) -> None:
    votes = tiny.room_support["housekeep"]
    i = tiny.index
    # cup (3 correct + 7 misplaced) and mug (2 + 8) on the kitchen counter add up
    assert votes.plausible[i("cup"), i("kitchen"), i("counter")] == 20
    assert votes.judged[i("cup"), i("kitchen"), i("counter")] == 20
    # top and bottom cabinet -> cabinet: (7 + 1) + (7 + 2) of 20
    assert votes.plausible[i("cup"), i("kitchen"), i("cabinet")] == 17
    assert votes.judged[i("cup"), i("kitchen"), i("cabinet")] == 20
    rooms, supports, plausible, judged = tiny.room_support_table("laptop")
    assert rooms == ("kitchen", "living room", "bedroom", "office")  # class order
    assert supports == tuple(c for c in tiny.classes if c in {"sofa", "fridge", "table"})
    cell = {(r, s): (plausible[a, b], judged[a, b])
            for a, r in enumerate(rooms) for b, s in enumerate(supports)}
    assert cell[("bedroom", "table")] == (9, 10) and cell[("office", "table")] == (10, 10)
    assert cell[("kitchen", "fridge")] == (1, 10) and cell[("living room", "sofa")] == (9, 10)
    assert cell[("bedroom", "sofa")] == (0, 0)  # not judged: no evidence
    # the coffeemaker on the coffee machine (one class) is not a relation; garage and carpet unmapped
    assert votes.judged[i("coffee machine")].sum() == 10
    assert votes.judged[i("cup")].sum() == 20 + 20 + 10
    empty = tiny.room_support_table("sofa")
    assert empty.rooms == () and empty.plausible.shape == (0, 0)


def test_pairwise_counts_of_real_rows(tiny) -> None:
    kb = tiny
    assert kb.counts("cup", "counter")["On"] == pytest.approx(2.0)  # 20 votes / 10
    assert kb.counts("cup", "cabinet")["In"] == pytest.approx(1.7)  # cabinets hold In
    assert kb.counts("cabinet", "cup")["Contain"] == pytest.approx(1.7)
    assert kb.counts("laptop", "table")["On"] == pytest.approx(1.9)
    assert kb.counts("laptop", "fridge")["In"] == pytest.approx(0.1)
    # "support In room" once per listed (room, receptacle) pair; no "object In room"
    assert kb.counts("cabinet", "kitchen")["In"] == 2  # top_cabinet and bottom_cabinet
    assert kb.counts("table", "bedroom")["In"] == 1 and kb.counts("table", "office")["In"] == 1
    assert kb.counts("bathtub", "bathroom")["In"] == 1  # listed by an unmapped object's row
    assert kb.counts("cup", "kitchen")["In"] == 0 and kb.counts("laptop", "bedroom")["In"] == 0
    assert kb.counts("coffee machine", "counter")["On"] == pytest.approx(1.0)
    info = kb.provenance["corpora"][0]
    assert info["format"] == "housekeep" and info["records"] == 14 and info["plausible"] == "correct+misplaced"
    assert info["unmapped"] == {"object:action_figure": 1, "receptacle:carpet": 1, "room:garage": 1}
    # at the default weight (0) the pairwise counts are kept per source only
    zero = build_knowledge_base([TINY])
    assert zero.counts("cup", "counter")["On"] == 0
    assert zero.source_counts["housekeep"][zero.index("cup"), zero.index("counter"), 1] == pytest.approx(2.0)
    np.testing.assert_array_equal(zero.room_support["housekeep"].plausible, tiny.room_support["housekeep"].plausible)


def test_plausible_correct_only(tmp_path: Path) -> None:
    kb = build_knowledge_base([TINY], weights=ONE, housekeep_plausible="correct")
    i = kb.index
    assert kb.room_support["housekeep"].plausible[i("cup"), i("kitchen"), i("counter")] == 3 + 2
    assert kb.counts("cup", "counter")["On"] == pytest.approx(0.5)
    with pytest.raises(CorpusError, match="plausibility 'tidy'"):
        build_knowledge_base([TINY], housekeep_plausible="tidy")
    out = tmp_path / "c.json"
    assert main(["kb", "build", str(TINY), "--housekeep-plausible", "correct", "--out", str(out)]) == 0
    again = load_knowledge_base(out)
    assert again.provenance["corpora"][0]["plausible"] == "correct"
    assert again.name == "housekeep_tiny housekeep plausible=correct"


def test_fewer_votes_than_annotators_are_not_judged(tmp_path: Path) -> None:
    path = tmp_path / "h.csv"
    path.write_text(f"{HEADER}\ncup,kitchen,counter,3,2,0,\n")
    kb = build_knowledge_base([path], weights=ONE)
    rooms, supports, plausible, judged = kb.room_support_table("cup")
    assert (rooms, supports, plausible.tolist(), judged.tolist()) == (("kitchen",), ("counter",), [[5]], [[5]])
    assert kb.counts("cup", "counter")["On"] == pytest.approx(5 / ANNOTATORS)


def test_cli_build_reports_unmapped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "k.json"
    assert main(["-v", "kb", "build", str(TINY), "--format", "housekeep", "--out", str(out)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1
    assert err[0].startswith("slim-fg kb build: housekeep_tiny.csv: 3 name(s) without a vocabulary class")
    assert "object:action_figure 1" in err[0] and "receptacle:carpet 1" in err[0] and "room:garage 1" in err[0]
    assert load_knowledge_base(out).room_support_table("cup").judged.sum() == 50


BAD_ROWS = [
    ("cup,kitchen,counter,-3,7,0,3.33", "correct is negative (-3)"),
    ("cup,kitchen,counter,3,7.5,0,3.33", "misplaced must be a non-negative integer vote count, got '7.5'"),
    ("cup,kitchen,counter,3,seven,0,3.33", "misplaced must be a non-negative integer vote count, got 'seven'"),
    ("cup,kitchen,counter,3,7,1,3.33", "11 votes (correct 3 + misplaced 7 + implausible 1), more than the 10"),
    ("cup,kitchen,counter,3,7,0", "expected 7 fields"),
    ("cup,,counter,3,7,0,3.33", "empty 'room' field"),
    ("cup,kitchen,counter,,7,0,3.33", "correct must be a non-negative integer vote count, got ''"),
    ("cup,kitchen,counter,0,0,0,", "no votes"),
    ("cup,kitchen,counter,3,7,0,first", "mean_correct_rank must be empty or a number >= 0"),
    ("mug,kitchen,counter,2,8,0,4.00", "duplicate row for object 'mug', room 'kitchen', receptacle 'counter' (first on line 3)"),
]


@pytest.mark.parametrize("detect", [False, True], ids=["format", "detected"])
@pytest.mark.parametrize(("row", "message"), BAD_ROWS)
def test_bad_row(tmp_path: Path, capsys: pytest.CaptureFixture[str], row: str, message: str, detect: bool) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(f"{HEADER}\ncup,kitchen,top_cabinet,7,1,2,2.14\nmug,kitchen,counter,2,8,0,4.00\n{row}\n")
    out = tmp_path / "x.json"
    argv = ["kb", "build", str(bad), "--out", str(out)] + ([] if detect else ["--format", "housekeep"])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{bad}:4: " in err and message in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    "header",
    ["object,room,receptacle,correct,misplaced,implausible,mean_rank",
     "room,object,receptacle,correct,misplaced,implausible,mean_correct_rank",
     "object,room,receptacle,votes"],
)
def test_wrong_header(tmp_path: Path, capsys: pytest.CaptureFixture[str], header: str) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(f"{header}\ncup,kitchen,counter,3,7,0,3.33\n")
    out = tmp_path / "x.json"
    assert main(["kb", "build", str(bad), "--format", "housekeep", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{bad}:1: not a Housekeep placements file" in err
    assert not out.exists()


def test_skip_bad_lines(tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(f"{HEADER}\ncup,kitchen,counter,3,7,0,3.33\ncup,kitchen,sink,-1,7,0,\n")
    kb = build_knowledge_base([bad], weights=ONE, skip_bad_lines=True)
    info = kb.provenance["corpora"][0]
    assert (info["records"], info["lines_skipped"]) == (1, 1)


def test_mapping_errors(tmp_path: Path) -> None:
    vocab = load_vocabulary()
    records = read_housekeep(TINY, enumerate(TINY.read_text().splitlines(), 1), _raise)
    bad = tmp_path / "m.yaml"
    bad.write_text("objects: {cup: cup}\nrooms: {kitchen: kitchen}\nreceptacles: {counter: [counter, On]}\n")
    with pytest.raises(CorpusError, match=r"m.yaml:receptacles.counter: expected \[class"):
        load_housekeep_mapping(bad)
    for text, message in [
        ("objects: {cup: mug cup}\nrooms: {}\nreceptacles: {}\n", "objects.cup: 'mug cup' is not a vocabulary class"),
        ("objects: {cup: kitchen}\nrooms: {}\nreceptacles: {}\n", "objects.cup: 'kitchen' is not an object class"),
        ("objects: {}\nrooms: {kitchen: counter}\nreceptacles: {}\n", "rooms.kitchen: 'counter' is not a room class"),
    ]:
        path = tmp_path / f"m{len(message)}.yaml"
        path.write_text(text)
        with pytest.raises(CorpusError, match=message):
            mine_housekeep(vocab, load_housekeep_mapping(path), records)


def _raise(where: str, reason: str) -> None:
    raise CorpusError(f"{where}: {reason}")


def test_bundled_mapping_covers_the_targets() -> None:
    mapping = load_housekeep_mapping()
    vocab = load_vocabulary()
    assert mapping.objects["cup"] == mapping.objects["mug"] == "cup"
    assert mapping.objects["laptop"] == "laptop" and mapping.objects["coffeemaker"] == "coffee machine"
    assert mapping.receptacles["counter"] == ("counter", "On") and mapping.receptacles["fridge"] == ("fridge", "In")
    assert mapping.rooms["home_office"] == "office" and mapping.rooms["childs_room"] is None
    for cls in [*mapping.objects.values(), *mapping.rooms.values(), *(e[0] for e in mapping.receptacles.values() if e)]:
        assert cls is None or cls in vocab.names
    # every name of the bundled file is listed (mapped or an explicit null), except objects
    with gzip.open(knowledge_dir() / "corpus/housekeep/placements.csv.gz", "rt", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert {r["room"] for r in rows} == set(mapping.rooms)
    assert {r["receptacle"] for r in rows} == set(mapping.receptacles)
    assert set(mapping.objects) <= {r["object"] for r in rows}


def test_bundled_kb_holds_the_table_of_the_csv() -> None:
    kb = load_knowledge_base()
    with gzip.open(knowledge_dir() / "corpus/housekeep/placements.csv.gz", "rt", encoding="utf-8") as handle:
        rows = {(r["object"], r["room"], r["receptacle"]): r for r in csv.DictReader(handle)}

    def plausible(*key: str) -> int:
        return int(rows[key]["correct"]) + int(rows[key]["misplaced"])

    votes = kb.room_support["housekeep"]
    i = kb.index
    assert votes.plausible[i("cup"), i("kitchen"), i("counter")] == (
        plausible("cup", "kitchen", "counter") + plausible("mug", "kitchen", "counter"))
    assert votes.judged[i("cup"), i("kitchen"), i("counter")] == 20
    assert votes.plausible[i("laptop"), i("bedroom"), i("table")] == (
        plausible("laptop", "bedroom", "table") + plausible("laptop", "bedroom", "console_table"))
    assert votes.plausible[i("coffee machine"), i("kitchen"), i("counter")] == plausible("coffeemaker", "kitchen", "counter")
    rooms, supports, p, j = kb.room_support_table("mug")
    assert "kitchen" in rooms and "desk" not in supports and p.shape == j.shape == (len(rooms), len(supports))
    assert kb.provenance["sources"]["housekeep"] == {"weight": 0.0}
    assert DEFAULT_WEIGHTS.weight("housekeep") == 0.0
    with pytest.raises(KnowledgeBaseError, match="is a room"):
        kb.room_support_table("kitchen")
    with pytest.raises(KnowledgeBaseError, match="no room-support votes of source 'housekeep'"):
        load_knowledge_base(knowledge_dir() / "kb" / "captions.json").room_support_table("cup")


def test_weight_zero_leaves_the_pairwise_kb_unchanged() -> None:
    bundled = json.loads((knowledge_dir() / "kb" / "default.json").read_text(encoding="utf-8"))
    without = kb_to_dict(build_knowledge_base([p for p in bundled_corpora() if detect_format(p) != "housekeep"]))
    for key in ("pairs", "class_stats", "config"):
        assert bundled[key] == without[key], key
    assert [r for r in bundled["source_counts"] if r["source"] != "housekeep"] == without["source_counts"]


def test_room_support_round_trip_and_checks(tiny, tmp_path: Path) -> None:
    path = save_knowledge_base(tiny, tmp_path / "kb.json")
    again = load_knowledge_base(path)
    for name in ("plausible", "judged"):
        np.testing.assert_array_equal(getattr(again.room_support["housekeep"], name),
                                      getattr(tiny.room_support["housekeep"], name))
    data = json.loads(path.read_text())
    rows = data["room_support_votes"]
    assert rows[0] == {"source": "housekeep", "object": "coffee machine", "room": "kitchen", "support": "counter",
                       "plausible": 10, "judged": 10}  # one row per judged triple, class order
    assert len(rows) == int((tiny.room_support["housekeep"].judged > 0).sum())
    assert kb_to_dict(kb_from_dict(data)) == data
    for change, message in [
        ({"plausible": 30}, "plausible: 30 plausible votes of 10 judged"),
        ({"room": "counter"}, "room: 'counter' is not a room class"),
        ({"support": "kitchen"}, "support: 'kitchen' is not an object class"),
        ({"object": "teapot"}, "object: expected a class of the KB"),
        ({"judged": 0, "plausible": 0}, "judged: expected a number > 0"),
        ({"judged": -1}, "judged: expected a list of 1 non-negative numbers"),
    ]:
        broken = json.loads(path.read_text())
        broken["room_support_votes"][0].update(change)
        with pytest.raises(KnowledgeBaseError, match=f"room_support_votes\\[0\\].{message}"):
            kb_from_dict(broken, "kb.json")
    dup = json.loads(path.read_text())
    dup["room_support_votes"].append(dup["room_support_votes"][0])
    with pytest.raises(KnowledgeBaseError, match="duplicate"):
        kb_from_dict(dup, "kb.json")


def test_splits() -> None:
    splits = load_housekeep_splits()
    assert len(splits.objects) == 269
    assert splits.of_object("cup") == "test" and splits.of_object("laptop") == "train"
    assert splits.names_of_class("cup") == {"cup": "test", "mug": "test"}
    assert splits.of_class("laptop") == {"train"} and splits.of_class("coffee machine") == {"train"}
    assert splits.of_class("sofa") == frozenset()
    assert "laptop" in splits.classes("train") and "cup" in splits.classes("test")
    with pytest.raises(CorpusError, match="not a Housekeep object"):
        splits.of_object("sofa")


def test_show_notes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kb", "show", "--pair", "cup", "desk"]) == 0
    out = capsys.readouterr().out
    assert "notes: bddl and conceptnet and homes and housekeep and ithor weight 0: listed for reference, not counted" in out
    assert "homes and ithor enter the placement model instead" in out
    assert "fractional counts: a count is the sum of weight x source count (procthor 0.5)" in out
    assert "Housekeep counts votes / 10" in out
    assert "housekeep also holds conditional votes" in out
