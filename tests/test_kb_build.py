"""End-to-end: bundled corpus -> default KB, determinism, jobs, file format, CLI."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import KnowledgeBaseError
from slim_fg.knowledge_base import build as build_module
from slim_fg.knowledge_base import (
    build_knowledge_base,
    bundled_corpora,
    load_knowledge_base,
    save_knowledge_base,
)
from slim_fg.paths import default_kb_path
from slim_fg.relation_graph.relations import RELATIONS, invert_distribution

DATA = Path(__file__).parent / "data" / "kb"
R = {label: k for k, label in enumerate(RELATIONS)}


def test_bundled_build_reproduces_default_kb(tmp_path: Path) -> None:
    out = tmp_path / "x.json"  # the name comes from the sources, not from the path
    assert main(["kb", "build", "--out", str(out)]) == 0
    assert out.read_bytes() == default_kb_path().read_bytes(), (
        "knowledge/kb/default.json is stale (vocabulary, corpus or mining changed): "
        "rebuild it with `slim-fg kb build --out knowledge/kb/default.json`"
    )


def test_default_kb_orderings() -> None:
    kb = load_knowledge_base()
    laptop_desk = kb.distribution("laptop", "desk")
    assert laptop_desk[R["On"]] > laptop_desk[R["In"]]
    bed_bedroom = kb.distribution("bed", "bedroom")
    assert bed_bedroom[R["In"]] > bed_bedroom[R["On"]]
    toilet = kb.distribution("toilet", "bathroom")
    assert int(np.argmax(toilet)) == R["In"]
    assert int(np.argmax(kb.distribution("bathroom", "toilet"))) == R["Contain"]
    cup_table = kb.distribution("cup", "table")
    assert cup_table[R["On"]] > max(cup_table[R["In"]], cup_table[R["Proximity"]])
    # coffee machine is rare in COCO: the back-off still ranks the kitchen first among rooms
    rooms = ["kitchen", "bedroom", "bathroom", "living room"]
    coffee = [kb.distribution("coffee machine", r)[R["In"]] for r in rooms]
    assert int(np.argmax(coffee)) == 0
    assert kb.distribution("laptop", "sink")[R["Disjoint"]] > 0.9


def test_default_kb_is_complete_and_inverse() -> None:
    kb = load_knowledge_base()
    dist = kb.distribution_matrix()
    off = ~np.eye(len(kb.classes), dtype=bool)
    np.testing.assert_allclose(dist.sum(axis=-1)[off], 1.0, atol=1e-9)
    np.testing.assert_array_equal(dist.transpose(1, 0, 2), invert_distribution(dist))
    np.testing.assert_array_equal(kb.distribution("Couch", "TV"), invert_distribution(kb.distribution("tv", "sofa")))
    assert kb.vocabulary.canonical("coffee maker") == "coffee machine"
    # 3 caption files, ConceptNet, the two ProcTHOR files, Housekeep, AI2-THOR's placements,
    # BEHAVIOR-1K's counts and the ProcTHOR probe homes' counts (all bundled sources)
    assert len(kb.provenance["corpora"]) == len(bundled_corpora()) >= 9
    with pytest.raises(KnowledgeBaseError, match="same class"):
        kb.distribution("mug", "cup")


def test_jobs_two_equals_jobs_one_and_determinism(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from slim_fg.knowledge_base import corpus as corpus_module

    monkeypatch.setattr(build_module, "CHUNK_RECORDS", 37)  # many chunks
    monkeypatch.setattr(corpus_module, "TEXT_BLOCK_BYTES", 97)  # many text blocks
    corpora = [DATA / "coco_tiny.json", DATA / "sentences.txt", DATA / "queries.tsv", DATA / "conceptnet_tiny.tsv"]
    csv_spec = build_module.CorpusSpec(DATA / "coco_val2017_prompts.csv", text_column="prompt")
    one = build_knowledge_base([*corpora, csv_spec], jobs=1)
    two = build_knowledge_base([*corpora, csv_spec], jobs=2)
    save_knowledge_base(one, tmp_path / "one.json")
    save_knowledge_base(two, tmp_path / "two.json")
    again = build_knowledge_base([*corpora, csv_spec], jobs=1)
    save_knowledge_base(again, tmp_path / "again.json")
    assert (tmp_path / "one.json").read_bytes() == (tmp_path / "two.json").read_bytes()
    assert (tmp_path / "one.json").read_bytes() == (tmp_path / "again.json").read_bytes()


def test_save_load_round_trip(tmp_path: Path) -> None:
    kb = build_knowledge_base([DATA / "sentences.txt"], name="tiny")
    path = save_knowledge_base(kb, tmp_path / "kb.json")
    loaded = load_knowledge_base(path)
    assert loaded.name == "tiny" and loaded.classes == kb.classes
    # the file keeps 10 significant digits (SIGNIFICANT_DIGITS); counts here are whole numbers
    np.testing.assert_allclose(loaded.distribution_array, kb.distribution_array, rtol=1e-9, atol=1e-10)
    np.testing.assert_array_equal(loaded.counts_array, kb.counts_array)
    save_knowledge_base(loaded, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()
    data = json.loads(path.read_text())
    assert data["schema_version"] == 1 and data["relations"] == list(RELATIONS)
    prov = data["provenance"]["corpora"][0]
    assert prov["file"] == "sentences.txt" and prov["lines_read"] == 14 and len(prov["sha256"]) == 64
    assert data["vocabulary"]["sha256"] == kb.vocabulary_sha256 != ""


def test_cli_show_pair_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kb", "show", "--pair", "Mugs", "table", "--json"]) == 0
    out = capsys.readouterr().out
    record = json.loads(out)
    assert out.count("\n") == 1
    # "sources": each source's own counts and share (issue 11), after the merged numbers
    assert list(record) == ["subject", "object", "frequencies", "counts", "support", "sources"]
    assert {"captions", "conceptnet", "procthor", "housekeep", "ithor", "bddl"} <= set(record["sources"])
    assert record["subject"] == "cup" and record["object"] == "table"
    assert list(record["frequencies"]) == list(RELATIONS)
    kb = load_knowledge_base()
    assert record["frequencies"]["On"] == kb.distribution("cup", "table")[R["On"]]
    assert record["support"] == kb.support("cup", "table") > 0
    assert main(["kb", "show", "--limit", "3"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[1].split()[:3] == ["subject", "object", "In"] and table[5].startswith("notes: ")
    assert all(line.startswith("       ") for line in table[6:])


def test_cli_build_prompt_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A real caption CSV whose caption column is named 'prompt'."""
    out = tmp_path / "p.json"
    args = ["kb", "build", str(DATA / "coco_val2017_prompts.csv"), "--text-column", "prompt"]
    assert main([*args, "--out", str(out)]) == 0
    kb = load_knowledge_base(out)
    assert kb.name == "coco_val2017_prompts"  # from the corpus, not from --out
    assert kb.provenance["corpora"][0]["records"] == 400
    toilet = kb.distribution("toilet", "bathroom")
    assert toilet[R["In"]] > toilet[R["Proximity"]] > toilet[R["On"]] == 0
    sink = kb.distribution("sink", "kitchen")
    assert sink[R["In"]] > sink[R["Proximity"]]
    assert main([*args, "--jobs", "2", "--out", str(tmp_path / "p2.json")]) == 0
    assert (tmp_path / "p2.json").read_bytes().replace(b'"p2"', b'"p"') == out.read_bytes()


def _fails(argv: list[str], capsys: pytest.CaptureFixture[str], pattern: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and pattern in err, err


def test_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.json"
    build = ["kb", "build", "--out", str(out)]
    binary = tmp_path / "b.txt"
    binary.write_bytes(b"\x00\x01\x02" * 100)
    _fails([*build, str(binary)], capsys, "binary file")
    empty = tmp_path / "e.txt"
    empty.write_text("")
    _fails([*build, str(empty)], capsys, "empty corpus")
    _fails([*build, str(tmp_path / "missing.txt")], capsys, "cannot read corpus")
    broken = tmp_path / "broken.csv"
    shutil.copy(DATA / "coco_val2017_prompts.csv", broken)
    with broken.open("a") as handle:
        handle.write('9,"unterminated\n')
    _fails([*build, str(broken), "--text-column", "prompt"], capsys, "broken.csv:402:")
    _fails([*build, str(broken), "--text-column", "caption"], capsys, "no text column named 'caption'")
    assert not out.exists()
    assert main([*build, str(broken), "--text-column", "prompt", "--skip-bad-lines"]) == 0
    assert "skipped 1 malformed line(s) of broken.csv" in capsys.readouterr().err
    assert load_knowledge_base(out).provenance["corpora"][0]["lines_skipped"] == 1
    out.unlink()

    vocab = tmp_path / "v.yaml"
    vocab.write_text("schema_version: 1\nclasses:\n  - {name: cup, category: thing, size_class: small, size_m: [1, 1, 1]}\n")
    _fails([*build, str(DATA / "sentences.txt"), "--vocabulary", str(vocab)], capsys, "classes[0].category")
    assert not out.exists()

    _fails(["kb", "show", "--pair", "cup", "spaceship"], capsys, "unknown class 'spaceship'")
    bad_kb = tmp_path / "bad.json"
    bad_kb.write_text('{"format": "slim-fg knowledge base", "schema_version": 1,')
    _fails(["kb", "show", str(bad_kb)], capsys, "bad.json:1: not valid JSON")
    data = json.loads(default_kb_path().read_text())
    data["pairs"][3]["distribution"][0] += 0.5
    bad_kb.write_text(json.dumps(data))
    _fails(["kb", "show", str(bad_kb)], capsys, "pairs[3].distribution: must sum to 1")
    data["schema_version"] = 99
    bad_kb.write_text(json.dumps(data))
    _fails(["kb", "show", str(bad_kb)], capsys, "schema_version")
    _fails(["kb", "show", str(binary)], capsys, "b.txt")


def test_subset_vocabulary_and_bad_settings(tmp_path: Path) -> None:
    from slim_fg.knowledge_base import KnowledgeConfig
    from slim_fg.vocabulary import load_vocabulary

    vocab = load_vocabulary().subset(["cup", "table", "kitchen"])
    corpus = tmp_path / "c.txt"
    # "plate" is not a class of this vocabulary, so "a cup and a plate on the table" has no
    # class right before "on": only "mugs on the kitchen table" counts for (cup, table).
    corpus.write_text("a cup and a plate on the table\nmugs on the kitchen table\n")
    kb = build_knowledge_base([corpus], vocabulary=vocab)
    assert kb.classes == ("cup", "table", "kitchen")
    assert kb.counts("cup", "table")["On"] == 1
    assert kb.denominators[:, kb.index("table")].tolist() == [0, 2, 0]
    with pytest.raises(KnowledgeBaseError, match="in the vocabulary but not in knowledge base"):
        kb.distribution("sofa", "cup")
    with pytest.raises(KnowledgeBaseError, match="jobs must be an integer"):
        build_knowledge_base([DATA / "sentences.txt"], jobs=0)
    with pytest.raises(KnowledgeBaseError, match="mention_rate"):
        KnowledgeConfig(mention_rate=0.0)


def test_caption_only_kb_reproducible(tmp_path: Path) -> None:
    """knowledge/kb/captions.json is `kb build --sources captions` (the KB before ProcTHOR, minus ConceptNet)."""
    out = tmp_path / "x.json"
    assert main(["kb", "build", "--sources", "captions", "--out", str(out)]) == 0
    assert out.read_bytes() == (default_kb_path().parent / "captions.json").read_bytes(), (
        "knowledge/kb/captions.json is stale: rebuild it with "
        "`slim-fg kb build --sources captions --out knowledge/kb/captions.json`"
    )


def test_kb_name_comes_from_its_sources_not_its_path(tmp_path: Path) -> None:
    from slim_fg.knowledge_base.build import bundled_corpora, default_kb_name
    from slim_fg.knowledge_base.sources import SourceWeights

    assert default_kb_name(bundled_corpora()) == "default"
    assert default_kb_name(bundled_corpora(), housekeep_plausible="correct") == "default housekeep plausible=correct"
    assert default_kb_name(bundled_corpora(("captions",))) == "captions"
    assert default_kb_name(bundled_corpora(("captions", "procthor"))) == "captions+procthor"
    mixed = SourceWeights({"procthor": 1, "captions": 1, "conceptnet": 0.5})  # housekeep unlisted: 1
    assert default_kb_name(bundled_corpora(("captions", "conceptnet", "procthor", "housekeep")), mixed) == (
        "captions+conceptnet+procthor+housekeep weights captions=1,conceptnet=0.5,procthor=1,housekeep=1"
    )
    no_housekeep = SourceWeights({"procthor": 1, "captions": 1, "conceptnet": 0.5, "housekeep": 0})
    assert default_kb_name(bundled_corpora(("captions", "conceptnet", "procthor")), no_housekeep) == (
        "captions+conceptnet+procthor weights captions=1,conceptnet=0.5,procthor=1"
    )
    assert default_kb_name([DATA / "sentences.txt"]) == "sentences"
    out = tmp_path / "my_kb.json"
    assert main(["kb", "build", str(DATA / "sentences.txt"), "--name", "mine", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["name"] == "mine"


def test_kb_file_numbers_do_not_depend_on_the_last_bits() -> None:
    """Floats are written to 10 significant digits: a 1-ulp difference (another numpy's
    summation order) writes the same bytes, and reading loses at most 5e-10 relative."""
    from slim_fg.knowledge_base.store import SIGNIFICANT_DIGITS, _json_number

    assert SIGNIFICANT_DIGITS == 10
    for value in (0.27210350405519285, 0.00605771349896635, 369.5, 1 / 3, 2.5e-7):
        assert _json_number(value) == _json_number(np.nextafter(value, 1.0))
        assert _json_number(value) == _json_number(np.nextafter(value, 0.0))
        assert abs(_json_number(value) - value) <= 5e-10 * abs(value)
    assert _json_number(0.27210350405519285) == 0.2721035041
    assert _json_number(3.0) == 3 and isinstance(_json_number(3.0), int)
    assert _json_number(2.99999999999997) == 3
