"""Placement counts of homes as KB sources: AI2-THOR scenes, BEHAVIOR-1K activities, scene files."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import CorpusError
from slim_fg.knowledge_base import build_knowledge_base, detect_format
from slim_fg.knowledge_base.placement_counts import home_records, write_home_counts
from slim_fg.knowledge_base.sources import SourceWeights
from slim_fg.scene.scene_file import load_scene

DATA = Path(__file__).parent / "data" / "kb"
ITHOR = DATA / "ithor_tiny.csv"
BDDL = DATA / "bddl_tiny.csv"
SCENE = DATA / "kb_eval_scene.yaml"
ALL_ONE = SourceWeights({"ithor": 1.0, "bddl": 1.0, "homes": 1.0})


def test_formats_detected_from_header_and_suffix() -> None:
    assert detect_format(ITHOR) == "ithor"
    assert detect_format(BDDL) == "bddl"
    assert detect_format(SCENE) == "scene"


def test_ithor_counts_by_hand() -> None:
    kb = build_knowledge_base([ITHOR], weights=ALL_ONE)
    # Mug rows: SideTable (bedroom), DiningTable, CounterTop, CoffeeMachine (kitchen), DiningTable (robothor)
    assert kb.counts("cup", "dining table")["On"] == 1 + 1 + 1  # Mug x2 (kitchen, robothor) + Cup
    assert kb.counts("cup", "sink")["In"] == 1  # SinkBasin holds In
    assert kb.counts("laptop", "desk")["On"] == 2
    assert kb.counts("cup", "kitchen")["In"] == 5 and kb.counts("cup", "bedroom")["In"] == 1
    assert kb.counts("laptop", "living room")["In"] == 1  # the robothor laptop has no room
    unmapped = kb.provenance["corpora"][0]["unmapped"]
    assert unmapped == {"object:Statue": 2}
    table = kb.room_support_table("cup", source="ithor")
    r, s = table.rooms.index("kitchen"), table.supports.index("dining table")
    assert table.plausible[r, s] == 2 and table.judged[r, s] == 5  # of 5 kitchen cups, 2 on tables


def test_bddl_counts_and_unmapped() -> None:
    kb = build_knowledge_base([BDDL], weights=ALL_ONE)
    assert kb.counts("cup", "counter")["On"] == 13 and kb.counts("cup", "cabinet")["In"] == 4
    assert kb.counts("coffee machine", "counter")["On"] == 8
    assert kb.counts("laptop", "bed")["On"] == 1  # childs_room has no class: support counted, room not
    assert kb.counts("cup", "kitchen")["In"] == 17 and kb.counts("cup", "dining room")["In"] == 2
    unmapped = kb.provenance["corpora"][0]["unmapped"]
    assert unmapped["support:carton.n.02"] == 2 and unmapped["room:grocery_store"] == 1
    assert "object:rag.n.01" not in unmapped  # not in the tiny file


def test_scene_file_counts_equal_written_counts(tmp_path: Path) -> None:
    scene = load_scene(SCENE)
    records = home_records(scene)
    own = [(o.class_name, p.support) for o in scene.targets() for p in o.placements if not p.added]
    assert sum(1 for r in records if r.support) >= len([s for _, s in own if s])
    out = tmp_path / "homes.csv"
    write_home_counts(records, out)
    assert detect_format(out) == "home-counts"
    a = build_knowledge_base([SCENE], weights=ALL_ONE)
    b = build_knowledge_base([out], weights=ALL_ONE)
    assert np.array_equal(a.source_counts["homes"], b.source_counts["homes"])
    assert np.array_equal(a.room_support["homes"].plausible, b.room_support["homes"].plausible)


def test_same_file_twice_counts_once() -> None:
    once = build_knowledge_base([ITHOR], weights=ALL_ONE)
    twice = build_knowledge_base([ITHOR, ITHOR], weights=ALL_ONE)
    assert np.array_equal(once.source_counts["ithor"], twice.source_counts["ithor"])
    assert twice.provenance["corpora"][1].get("duplicate_of") == ITHOR.name


def test_bad_count_file(tmp_path: Path) -> None:
    bad = tmp_path / "c.csv"
    bad.write_text("object,relation,support,room,count\ncup,Beside,table,kitchen,1\n")
    with pytest.raises(CorpusError, match=r"c.csv:2: unknown relation 'Beside'"):
        build_knowledge_base([bad])
    bad.write_text("object,relation,support,room,count\ncup,On,table,kitchen,-1\n")
    with pytest.raises(CorpusError, match=r"c.csv:2: expected a count >= 0"):
        build_knowledge_base([bad])


def test_unmapped_names_only_under_verbose(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "kb.json"
    assert main(["kb", "build", str(ITHOR), str(BDDL), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "Statue" not in captured.err and "slim-fg -v kb build lists them" in captured.out
    assert main(["-v", "kb", "build", str(ITHOR), "--out", str(out)]) == 0
    assert "object:Statue 2" in capsys.readouterr().err


def test_bddl_parser_reads_init_and_room_chain() -> None:
    spec = importlib.util.spec_from_file_location("make_bddl_counts", Path(__file__).parents[1] / "tools" / "make_bddl_counts.py")
    assert spec is not None and spec.loader is not None
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    text = """(define (problem x-0) (:objects a - b)
      (:init (ontop mug.n.04_1 tray.n.01_1) (ontop tray.n.01_1 countertop.n.01_1)
             (inside apple.n.01_1 electric_refrigerator.n.01_1) (not (ontop rag.n.01_1 sink.n.01_1))
             (inroom countertop.n.01_1 kitchen) (inroom electric_refrigerator.n.01_1 kitchen))
      (:goal (and (ontop ?mug.n.04_1 ?sink.n.01_1))))"""
    assert sorted(tool.placements(text)) == [
        ("apple.n.01", "inside", "electric_refrigerator.n.01", "kitchen"),
        ("mug.n.04", "ontop", "tray.n.01", "kitchen"),
        ("tray.n.01", "ontop", "countertop.n.01", "kitchen"),
    ]


def test_build_adds_own_homes_to_the_bundled_corpus(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from slim_fg.knowledge_base import bundled_corpora, load_knowledge_base

    out = tmp_path / "kb.json"
    assert main(["kb", "build", "--sources", "homes", "--add", str(SCENE), "--out", str(out)]) == 0
    kb = load_knowledge_base(out)
    files = [c["file"] for c in kb.provenance["corpora"]]
    assert files == [*(p.name for p in bundled_corpora(("homes",))), SCENE.name]
    alone = build_knowledge_base(bundled_corpora(("homes",)), weights=ALL_ONE)
    own = build_knowledge_base([SCENE], weights=ALL_ONE)
    np.testing.assert_allclose(kb.source_counts["homes"], alone.source_counts["homes"] + own.source_counts["homes"],
                               rtol=1e-9)
    assert main(["kb", "build", "--add", str(SCENE), "--format", "scene", "--out", str(out)]) == 2


def test_per_room_table_of_two_files_of_one_source(tmp_path: Path) -> None:
    """judged = all placements of the object in that room type, summed over the source's files."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("object,relation,support,room,count\ncup,On,desk,bedroom,3\ncup,On,table,bedroom,1\n")
    b.write_text("object,relation,support,room,count\ncup,On,coffee table,bedroom,4\n")
    kb = build_knowledge_base([a, b], weights=ALL_ONE)
    table = kb.room_support_table("cup", source="homes")
    r = table.rooms.index("bedroom")
    shares = {s: table.plausible[r, k] / table.judged[r, k] for k, s in enumerate(table.supports)}
    assert shares == {"desk": 3 / 8, "table": 1 / 8, "coffee table": 4 / 8}
    assert kb.counts("cup", "bedroom")["In"] == 8 and kb.counts("cup", "desk")["On"] == 3


def test_a_small_landmark_on_a_support_counts_its_room_once() -> None:
    scene = load_scene(SCENE)  # the laptop stands on the bedroom desk
    laptop = [r for r in home_records(scene) if r.obj == "laptop"]
    assert laptop == [type(laptop[0])("laptop", "On", "desk", "bedroom", 1.0)]
    kb = build_knowledge_base([SCENE], weights=ALL_ONE)
    assert kb.counts("laptop", "bedroom")["In"] == 1 and kb.counts("desk", "bedroom")["In"] == 1
