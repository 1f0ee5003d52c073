"""Corpus readers: every format, gzip, detection, and every kind of bad input (file:line)."""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import pytest

from slim_fg.errors import CorpusError
from slim_fg.knowledge_base.corpus import detect_format, open_corpus

DATA = Path(__file__).parent / "data" / "kb"


def _records(path: Path, **kwargs: object) -> list:
    return list(open_corpus(path, **kwargs).records())  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("name", "fmt", "n", "first"),
    [
        ("coco_tiny.json", "coco-json", 30, "An office cubicle with multiple computers in it"),
        ("sentences.txt", "text", 14, "A laptop computer sitting on top of a wooden desk."),
        ("queries.tsv", "query-counts", 9, ("cup on the table", 120)),
        ("conceptnet_tiny.tsv", "conceptnet", 4, ("coffee maker", "kitchen", 2.0)),
    ],
)
def test_formats_are_detected_and_read(name: str, fmt: str, n: int, first: object, tmp_path: Path) -> None:
    path = DATA / name
    assert detect_format(path) == fmt
    records = _records(path)
    assert len(records) == n and records[0] == first
    gz = tmp_path / (name + ".gz")
    gz.write_bytes(gzip.compress(path.read_bytes()))
    assert detect_format(gz) == fmt
    assert _records(gz) == records


def test_csv_text_column(tmp_path: Path) -> None:
    path = DATA / "coco_val2017_prompts.csv"
    with pytest.raises(CorpusError, match=r"coco_val2017_prompts.csv:1: .*'caption' or 'text'.*'prompt'"):
        _records(path)  # no caption/text column: says which columns there are
    records = _records(path, text_column="prompt")
    assert len(records) == 400 and records[0] == "An office cubicle with multiple computers in it"
    plain = tmp_path / "c.csv"
    plain.write_text('id,caption\n1,"A cup, on a table"\n2,"two\nlines"\n')
    assert detect_format(plain) == "csv"
    assert _records(plain) == ["A cup, on a table", "two lines"]


def test_tsv_caption_first(tmp_path: Path) -> None:
    path = tmp_path / "c.tsv"
    path.write_text("a cup on a table\thttp://x/1.jpg\n\nbed in a bedroom\thttp://x/2.jpg\n")
    assert detect_format(path) == "tsv"
    assert _records(path) == ["a cup on a table", "bed in a bedroom"]


def test_unreadable_missing_and_directory(tmp_path: Path) -> None:
    with pytest.raises(CorpusError, match=r"missing\.txt: cannot read corpus"):
        open_corpus(tmp_path / "missing.txt")
    with pytest.raises(CorpusError, match="cannot read corpus"):
        open_corpus(tmp_path)


def test_binary_and_empty(tmp_path: Path) -> None:
    binary = tmp_path / "b.txt"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(CorpusError, match=r"b.txt: binary file"):
        open_corpus(binary)
    latin = tmp_path / "l.txt"
    latin.write_bytes(b"\xff\xfe\xfa caf\xe9 on a table\n")
    with pytest.raises(CorpusError, match=r"l.txt: binary or non-UTF-8"):
        open_corpus(latin)
    for content in (b"", b"  \n\n"):
        empty = tmp_path / "e.txt"
        empty.write_bytes(content)
        with pytest.raises(CorpusError, match=r"e.txt: empty corpus"):
            open_corpus(empty)
    header_only = tmp_path / "h.csv"
    header_only.write_text("id,caption\n")
    with pytest.raises(CorpusError, match=r"h.csv: empty corpus: no captions"):
        _records(header_only)
    gz = tmp_path / "t.txt.gz"
    gz.write_bytes(gzip.compress(b"a cup on a table\n" * 1000)[:60])
    with pytest.raises(CorpusError, match=r"t.txt.gz.*(corrupt|truncated)"):
        _records(gz)


def test_malformed_lines_name_file_and_line(tmp_path: Path) -> None:
    queries = tmp_path / "q.tsv"
    queries.write_text("cup on the table\t12\non the table\t30\ncup in the sink\tmany\nsink\t4\n")
    with pytest.raises(CorpusError, match=r"q.tsv:3: count must be a non-negative number, got 'many'"):
        _records(queries, format="query-counts")
    reader = open_corpus(queries, format="query-counts", skip_bad_lines=True)
    assert list(reader.records()) == [("cup on the table", 12), ("on the table", 30), ("sink", 4)]
    assert (reader.stats.lines_read, reader.stats.lines_skipped, reader.stats.records) == (4, 1, 3)
    assert reader.stats.bad_examples[0].startswith(f"{queries}:3:")

    edges = tmp_path / "e.tsv"
    edges.write_text("/c/en/cup\t/c/en/table\t1.0\n/c/en/cup\t/c/en/sink\n")
    with pytest.raises(CorpusError, match=r"e.tsv:2: expected '/c/en/x<TAB>/c/en/y<TAB>weight'"):
        _records(edges, format="conceptnet")

    text = tmp_path / "t.txt"
    text.write_bytes(b"a cup on a table\nbad \xff byte\na bed in a bedroom\n")
    with pytest.raises(CorpusError, match=r"t.txt:2: not valid UTF-8"):
        _records(text)
    assert len(_records(text, skip_bad_lines=True)) == 2

    broken_csv = tmp_path / "p.csv"
    shutil.copy(DATA / "coco_val2017_prompts.csv", broken_csv)
    with broken_csv.open("a") as handle:
        handle.write("1,only two fields\n")
    with pytest.raises(CorpusError, match=r"p.csv:402: expected 3 fields, got 2"):
        _records(broken_csv, text_column="prompt")
    assert len(_records(broken_csv, text_column="prompt", skip_bad_lines=True)) == 400

    bad_json = tmp_path / "c.json"
    bad_json.write_text('{"annotations": [\n{"caption": "a cup"},\n{"caption": 3}\n]}')
    with pytest.raises(CorpusError, match=r"c.json:annotations\[1\]: expected a non-empty 'caption'"):
        _records(bad_json)
    bad_json.write_text('{"annotations": [\n{"caption": "a cup"},\n{"caption" "x"}]}')
    with pytest.raises(CorpusError, match=r"c.json:3: not valid JSON"):
        _records(bad_json)


def test_unknown_format_and_misplaced_text_column(tmp_path: Path) -> None:
    with pytest.raises(CorpusError, match="unknown corpus format 'xml'"):
        open_corpus(DATA / "sentences.txt", format="xml")
    with pytest.raises(CorpusError, match="--text-column applies to CSV corpora only"):
        open_corpus(DATA / "sentences.txt", format="text", text_column="prompt")


def test_small_blocks_keep_lines_and_line_numbers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Text corpora are cut into byte blocks; a block edge must never split a line or shift
    the line numbers of error messages."""
    from slim_fg.knowledge_base import corpus as corpus_module

    lines = [f"caption number {i} of a cup on a table" for i in range(200)]
    path = tmp_path / "c.txt"
    path.write_text("\n".join(lines))  # no final newline
    expected = _records(path)
    monkeypatch.setattr(corpus_module, "TEXT_BLOCK_BYTES", 50)
    assert _records(path) == expected == lines
    lines[150] = "\tno caption before the tab"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CorpusError, match=r"c.txt:151: empty caption"):
        _records(path)
    reader = open_corpus(path, skip_bad_lines=True)
    assert len(list(reader.records())) == 199
    assert (reader.stats.lines_read, reader.stats.lines_skipped) == (200, 1)
