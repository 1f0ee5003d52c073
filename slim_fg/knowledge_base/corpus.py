"""Streaming, gzip-aware corpus readers: the first step of corpus -> counts -> knowledge base.

Input: one corpus file in any of :data:`CORPUS_FORMATS` (plain or gzip-compressed). Output: a
stream of records, in file order, of one of these kinds (:data:`FORMAT_KIND`):

``"captions"``
    ``str`` captions (COCO caption JSON, CSV, TSV, plain text).
``"query-counts"``
    ``(query, count)`` pairs from a search-engine style cache (``query<TAB>count``); the paper's
    frequency #"cup on the table" / #"on the table" is read from such counts directly.
``"conceptnet"``
    ``(start, end, weight)`` triples of English ConceptNet ``AtLocation`` edges
    (``/c/en/x<TAB>/c/en/y<TAB>weight``), the concepts as plain phrases (``"coffee maker"``).
``"placements"``
    :class:`~slim_fg.knowledge_base.procthor.PlacementRecord` s of a ProcTHOR receptacles or
    placement-annotations file (checked whole when the reader is opened).
``"votes"``
    :class:`~slim_fg.knowledge_base.housekeep.HousekeepRecord` s of a Housekeep placements CSV
    (object, room, receptacle and the annotators' votes; checked whole when the reader is opened).
``"counts"``
    :class:`~slim_fg.knowledge_base.placement_counts.CountRecord` s: placements counted in homes
    (AI2-THOR's scenes, BEHAVIOR-1K's activities, scene files; checked whole when opened).

Bad input raises :class:`~slim_fg.errors.CorpusError` naming ``file`` or ``file:line``: an
unreadable, binary, corrupt-gzip or empty file always; a malformed line unless
``skip_bad_lines=True``, in which case the line is skipped and counted in :class:`ReadStats`.
Every file is read line by line, except COCO JSON, which is one JSON document and is parsed whole.
"""

from __future__ import annotations

import csv
import gzip
import json
import math
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

from slim_fg import io_utils
from slim_fg.errors import CorpusError
from slim_fg.knowledge_base.housekeep import HousekeepRecord, looks_like_housekeep, read_housekeep
from slim_fg.knowledge_base.placement_counts import (
    CountRecord,
    looks_like_counts,
    read_counts,
    scene_records,
)
from slim_fg.knowledge_base.procthor import (
    MAX_COUNT,
    PlacementRecord,
    load_procthor_mapping,
    looks_like_procthor,
    parse_procthor_file,
)

CorpusKind = Literal["captions", "query-counts", "conceptnet", "placements", "votes", "counts"]

#: Every format name accepted by ``--format``.
CORPUS_FORMATS: tuple[str, ...] = (
    "coco-json", "csv", "tsv", "text", "query-counts", "conceptnet", "procthor", "housekeep",
    "ithor", "bddl", "home-counts", "scene",
)

#: What kind of records each format yields.
FORMAT_KIND: dict[str, CorpusKind] = {
    "coco-json": "captions",
    "csv": "captions",
    "tsv": "captions",
    "text": "captions",
    "query-counts": "query-counts",
    "conceptnet": "conceptnet",
    "procthor": "placements",
    "housekeep": "votes",
    "ithor": "counts",
    "bddl": "counts",
    "home-counts": "counts",
    "scene": "counts",
}

#: Column names tried, in order, when a CSV corpus is read without ``text_column``.
DEFAULT_TEXT_COLUMNS: tuple[str, ...] = ("caption", "text")

_HEAD_BYTES = 65536
_BINARY_BAD_FRACTION = 0.05
#: Bytes per block of a TSV / text corpus (whole lines; parsed in worker processes).
TEXT_BLOCK_BYTES = 1 << 21
#: Longest corpus line read [bytes]: a caption is ~100 bytes, a ConceptNet edge ~1 kB. A longer
#: line is malformed (skipped and counted with ``skip_bad_lines``) and never held in memory whole.
MAX_LINE_BYTES = 100_000
_MAX_BAD_EXAMPLES = 5
_LONG_LINE = (
    f"line longer than the limit of {MAX_LINE_BYTES} bytes "
    "(slim_fg.knowledge_base.corpus.MAX_LINE_BYTES)"
)
csv.field_size_limit(1 << 24)


@dataclass(frozen=True)
class CorpusSpec:
    """One corpus file and how to read it.

    Attributes
    ----------
    path : the file (``.gz`` or plain).
    format : one of :data:`CORPUS_FORMATS`, or ``None`` to detect it from the file.
    text_column : CSV column holding the caption; ``None`` tries :data:`DEFAULT_TEXT_COLUMNS`.
    """

    path: Path
    format: str | None = None
    text_column: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        if self.format is not None and self.format not in CORPUS_FORMATS:
            raise CorpusError(
                f"{self.path}: unknown corpus format {self.format!r}; "
                f"expected one of {', '.join(CORPUS_FORMATS)}"
            )


@dataclass
class ReadStats:
    """What reading one corpus file did (filled in while its records stream).

    Attributes
    ----------
    lines_read : physical lines (JSON: annotation entries) read.
    lines_skipped : malformed lines skipped (only with ``skip_bad_lines``).
    records : records yielded.
    bad_examples : the first few ``file:line: reason`` messages of skipped lines.
    """

    lines_read: int = 0
    lines_skipped: int = 0
    records: int = 0
    bad_examples: list[str] = field(default_factory=list)


def _open_binary(path: Path) -> IO[bytes]:
    try:
        handle: IO[bytes] = open(path, "rb")
        magic = handle.read(2)
        handle.seek(0)
    except OSError as exc:
        raise CorpusError(f"{path}: cannot read corpus ({exc.strerror or exc})") from exc
    if magic == b"\x1f\x8b":
        handle.close()
        return gzip.open(path, "rb")  # type: ignore[return-value]
    return handle


def _read_head(path: Path) -> bytes:
    """The first :data:`_HEAD_BYTES` bytes of the (decompressed) file."""
    try:
        with _open_binary(path) as handle:
            return handle.read(_HEAD_BYTES)
    except (OSError, EOFError, zlib.error) as exc:
        raise CorpusError(f"{path}: corrupt or unreadable gzip data ({exc})") from exc


def _check_text_head(path: Path, head: bytes) -> str:
    if not head.strip():
        raise CorpusError(f"{path}: empty corpus file (no text)")
    if b"\x00" in head:
        raise CorpusError(f"{path}: binary file (NUL bytes), not a text corpus")
    text = head.decode("utf-8", errors="replace")
    bad = text.count("\ufffd")
    # A multi-byte character cut at the end of the head is fine; a few bad bytes are bad lines
    # (reported by line); many mean the file is not text at all.
    if bad > max(2, _BINARY_BAD_FRACTION * len(text)):
        raise CorpusError(
            f"{path}: binary or non-UTF-8 file ({bad} undecodable bytes in the first "
            f"{len(head)} bytes), not a text corpus"
        )
    return text


def _is_number(text: str) -> bool:
    try:
        value = float(text)
    except ValueError:
        return False
    return math.isfinite(value)


def _stem_suffix(path: Path) -> str:
    suffixes = [s.lower() for s in path.suffixes]
    if suffixes and suffixes[-1] == ".gz":
        suffixes = suffixes[:-1]
    return suffixes[-1] if suffixes else ""


def detect_format(path: str | Path, text_column: str | None = None) -> str:
    """Guess the format of a corpus file from its name and first lines.

    Rules, in order: a JSON object shaped like a ProcTHOR file (``{"Type": {"Type": {"count"``
    or a first key ``instances`` / ``inKitchens`` ...) -> ``procthor``; ``.json`` or a first character ``{``/``[`` -> ``coco-json``; the
    header ``object,room,receptacle,correct,misplaced,implausible[,mean_correct_rank]`` (without
    ``text_column``) -> ``housekeep``; a first line
    ``/c/..<TAB>/c/..<TAB>weight`` -> ``conceptnet``; ``text<TAB>number`` (or the header
    ``query<TAB>count``) -> ``query-counts``; ``.csv``, or a comma-separated header naming the
    text column -> ``csv``; any other line with a tab -> ``tsv``; else ``text``.

    Raises
    ------
    CorpusError
        If the file cannot be read, is empty or is binary.
    """
    path = Path(path)
    text = _check_text_head(path, _read_head(path))
    stripped = text.lstrip("\ufeff \t\r\n")
    suffix = _stem_suffix(path)
    if looks_like_procthor(stripped):
        return "procthor"
    if suffix in (".yaml", ".yml"):
        return "scene"
    if suffix == ".json" or stripped[:1] in ("{", "["):
        return "coco-json"
    first = stripped.splitlines()[0] if stripped else ""
    if text_column is None and looks_like_housekeep(first):
        return "housekeep"
    counts_format = looks_like_counts(first) if text_column is None else None
    if counts_format is not None:
        return counts_format
    fields = first.split("\t")
    if len(fields) == 3 and fields[0].startswith("/c/") and fields[1].startswith("/c/"):
        return "conceptnet"
    if len(fields) == 2 and (
        _is_number(fields[1].strip()) or [f.strip().lower() for f in fields] == ["query", "count"]
    ):
        return "query-counts"
    if suffix in (".csv", ".tsv") and text_column is not None:
        return "csv"
    if suffix == ".csv":
        return "csv"
    wanted = {text_column.lower()} if text_column else set(DEFAULT_TEXT_COLUMNS)
    delimiter = "\t" if "\t" in first else ","
    header = next(csv.reader([first], delimiter=delimiter), [])
    if len(header) > 1 and wanted & {h.strip().lower() for h in header}:
        return "csv"
    if text_column is not None:
        raise CorpusError(
            f"{path}:1: --text-column {text_column!r} given but the first line is not a CSV header "
            f"with that column (got {first[:80]!r})"
        )
    if len(fields) > 1:
        return "tsv"
    return "text"


def file_sha256(path: str | Path) -> str:
    """SHA-256 of the file's bytes as stored (compressed bytes for ``.gz``)."""
    try:
        return io_utils.file_sha256(path)
    except OSError as exc:
        raise CorpusError(f"{path}: cannot read corpus ({exc.strerror or exc})") from exc


class CorpusReader:
    """Streams the records of one corpus file (see the module docstring for the kinds).

    Parameters
    ----------
    spec : the file, its format (``None`` = detect) and CSV text column.
    skip_bad_lines : skip and count malformed lines instead of raising.

    Attributes
    ----------
    path, format, kind, stats : the file, the resolved format, its record kind, and the
        :class:`ReadStats` filled in as :meth:`records` is consumed.
    """

    def __init__(self, spec: CorpusSpec, *, skip_bad_lines: bool = False) -> None:
        self.spec = spec
        self.path = spec.path
        self.skip_bad_lines = skip_bad_lines
        head_text = _check_text_head(self.path, _read_head(self.path))
        del head_text
        self.format = spec.format or detect_format(self.path, spec.text_column)
        if spec.text_column is not None and self.format != "csv":
            raise CorpusError(
                f"{self.path}: --text-column applies to CSV corpora only (format is {self.format})"
            )
        self.kind: CorpusKind = FORMAT_KIND[self.format]
        self.stats = ReadStats()
        # ProcTHOR and Housekeep files are small and checked whole here, so a bad one fails
        # before any mining.
        self._placements: list[PlacementRecord] = (
            parse_procthor_file(self.path, self._read_all(), load_procthor_mapping())
            if self.format == "procthor"
            else []
        )
        self._votes: list[HousekeepRecord] = (
            read_housekeep(self.path, self._lines(), self._bad) if self.format == "housekeep" else []
        )
        self._counts: list[CountRecord] = []
        if self.format == "scene":
            self._counts = scene_records(self.path)
        elif self.kind == "counts":
            self._counts = read_counts(self.path, self.format, self._lines())

    # ----------------------------------------------------------------- helpers
    def _bad(self, where: str, reason: str) -> None:
        message = f"{self.path}:{where}: {reason}"
        if not self.skip_bad_lines:
            raise CorpusError(message + " (use --skip-bad-lines to skip such lines)")
        self.stats.lines_skipped += 1
        if len(self.stats.bad_examples) < _MAX_BAD_EXAMPLES:
            self.stats.bad_examples.append(message)

    def _lines(self, keep_newline: bool = False) -> Iterator[tuple[int, str]]:
        """(line number, decoded line) for every physical line; bad bytes -> bad line."""
        handle = _open_binary(self.path)
        lineno = 0
        try:
            while True:
                raw = handle.readline(MAX_LINE_BYTES + 1)
                if not raw:
                    break
                lineno += 1
                self.stats.lines_read += 1
                if len(raw) > MAX_LINE_BYTES:
                    while raw and not raw.endswith(b"\n"):  # drop the rest of the line
                        raw = handle.readline(1 << 20)
                    self._bad(str(lineno), _LONG_LINE)
                    continue
                if b"\x00" in raw:
                    self._bad(str(lineno), "NUL byte (binary data)")
                    continue
                try:
                    line = raw.decode("utf-8")
                except UnicodeDecodeError as exc:
                    self._bad(str(lineno), f"not valid UTF-8 ({exc.reason} at byte {exc.start})")
                    continue
                if lineno == 1 and line.startswith("\ufeff"):
                    line = line[1:]
                yield lineno, (line if keep_newline else line.rstrip("\r\n"))
        except (OSError, EOFError, zlib.error) as exc:
            raise CorpusError(f"{self.path}:{lineno + 1}: corrupt or truncated data ({exc})") from exc
        finally:
            handle.close()

    # ----------------------------------------------------------------- records
    def records(self) -> Iterator[Any]:
        """Yield the file's records in order; see the module docstring for their types.

        Raises
        ------
        CorpusError
            On a malformed line (unless ``skip_bad_lines``), or if the file holds no record.
        """
        reader = {
            "coco-json": self._coco_json,
            "csv": self._csv,
            "tsv": self._text,
            "text": self._text,
            "query-counts": self._query_counts,
            "conceptnet": self._conceptnet,
            "procthor": self._procthor,
            "housekeep": self._housekeep,
            "ithor": self._count_records,
            "bddl": self._count_records,
            "home-counts": self._count_records,
            "scene": self._count_records,
        }[self.format]
        for record in reader():
            self.stats.records += 1
            yield record
        if self.stats.records == 0:
            raise self.empty_error()

    def _text(self) -> Iterator[str]:
        for block in self.text_blocks():
            captions, stats = parse_text_block(block)
            self.merge_stats(stats)
            self.stats.records -= len(captions)  # records() counts them as they are yielded
            yield from captions

    def text_blocks(self) -> Iterator[TextBlock]:
        """The file cut into :class:`TextBlock` s of whole lines (TSV and text formats).

        Parse each with :func:`parse_text_block` (here or in a worker process), then add its
        :class:`ReadStats` with :meth:`merge_stats`.
        """
        handle = _open_binary(self.path)
        first_line = 1
        rest = b""
        try:
            while True:
                data = handle.read(TEXT_BLOCK_BYTES)
                if not data:
                    break
                data = rest + data
                cut = data.rfind(b"\n") + 1
                if cut == 0 and len(data) > MAX_LINE_BYTES:
                    # a line over the limit: pass on its head (a bad line), drop the rest
                    head, rest = data[: MAX_LINE_BYTES + 1], b""
                    while True:
                        more = handle.read(TEXT_BLOCK_BYTES)
                        newline = more.find(b"\n")
                        if not more or newline >= 0:
                            break
                    if not more:
                        rest = head
                        break
                    yield TextBlock(str(self.path), first_line, head + b"\n", self.skip_bad_lines)
                    first_line += 1
                    rest = more[newline + 1 :]
                    continue
                if cut == 0:
                    rest = data
                    continue
                block, rest = data[:cut], data[cut:]
                yield TextBlock(str(self.path), first_line, block, self.skip_bad_lines)
                first_line += block.count(b"\n")
            if rest:
                yield TextBlock(str(self.path), first_line, rest, self.skip_bad_lines)
        except (OSError, EOFError, zlib.error) as exc:
            raise CorpusError(
                f"{self.path}:{first_line}: corrupt or truncated data ({exc})"
            ) from exc
        finally:
            handle.close()

    def merge_stats(self, stats: ReadStats) -> None:
        """Add the statistics of one parsed block to this reader's :attr:`stats`."""
        self.stats.lines_read += stats.lines_read
        self.stats.lines_skipped += stats.lines_skipped
        self.stats.records += stats.records
        room = _MAX_BAD_EXAMPLES - len(self.stats.bad_examples)
        self.stats.bad_examples.extend(stats.bad_examples[: max(room, 0)])

    def empty_error(self) -> CorpusError:
        """The error for a file that yielded no record."""
        what = {
            "captions": "captions",
            "query-counts": "query counts",
            "conceptnet": "edges",
            "placements": "placement counts",
            "votes": "placement judgements",
            "counts": "placement counts",
        }
        return CorpusError(
            f"{self.path}: empty corpus: no {what[self.kind]} found "
            f"({self.stats.lines_read} lines read, {self.stats.lines_skipped} skipped, "
            f"format {self.format})"
        )

    def _csv(self) -> Iterator[str]:
        lines = self._lines(keep_newline=True)
        numbered = ((n, line) for n, line in lines)
        first = next(numbered, None)
        if first is None:
            return
        header_line = first[1]
        delimiter = "\t" if "\t" in header_line and "," not in header_line else ","
        line_numbers: list[int] = []

        def body() -> Iterator[str]:
            for n, line in numbered:
                line_numbers.append(n)
                yield line

        header = next(csv.reader([header_line], delimiter=delimiter), [])
        names = [h.strip() for h in header]
        lowered = [h.lower() for h in names]
        wanted = [self.spec.text_column] if self.spec.text_column else list(DEFAULT_TEXT_COLUMNS)
        column = next((lowered.index(w.lower()) for w in wanted if w.lower() in lowered), None)
        if column is None:
            raise CorpusError(
                f"{self.path}:1: no text column named {' or '.join(repr(w) for w in wanted)}; "
                f"columns are {', '.join(repr(n) for n in names)} (choose one with --text-column)"
            )
        try:
            for row in csv.reader(body(), delimiter=delimiter):
                lineno = line_numbers[-1] if line_numbers else 2
                if not row or (len(row) == 1 and not row[0].strip()):
                    continue
                if len(row) != len(names):
                    self._bad(str(lineno), f"expected {len(names)} fields, got {len(row)}")
                    continue
                caption = row[column].strip()
                if not caption:
                    self._bad(str(lineno), f"empty {names[column]!r} field")
                    continue
                yield " ".join(caption.split())
        except csv.Error as exc:
            lineno = line_numbers[-1] if line_numbers else 1
            raise CorpusError(f"{self.path}:{lineno}: malformed CSV ({exc})") from exc

    def _read_all(self) -> bytes:
        """The whole (decompressed) file."""
        handle = _open_binary(self.path)
        try:
            return handle.read()
        except (OSError, EOFError, zlib.error) as exc:
            raise CorpusError(f"{self.path}: corrupt or truncated data ({exc})") from exc
        finally:
            handle.close()

    def _procthor(self) -> Iterator[PlacementRecord]:
        self.stats.lines_read = len(self._placements)
        yield from self._placements

    def _housekeep(self) -> Iterator[HousekeepRecord]:
        yield from self._votes

    def _count_records(self) -> Iterator[CountRecord]:
        yield from self._counts

    def _coco_json(self) -> Iterator[str]:
        raw = self._read_all()
        try:
            data = json.loads(raw.decode("utf-8-sig"))
        except UnicodeDecodeError as exc:
            raise CorpusError(f"{self.path}: not valid UTF-8 (byte {exc.start})") from exc
        except json.JSONDecodeError as exc:
            raise CorpusError(
                f"{self.path}:{exc.lineno}: not valid JSON ({exc.msg}, column {exc.colno})"
            ) from exc
        if isinstance(data, dict):
            entries = data.get("annotations")
            where = "annotations"
            if not isinstance(entries, list):
                raise CorpusError(
                    f"{self.path}: expected a COCO caption file (an object with an "
                    f"'annotations' list), got keys {sorted(data)[:8]}"
                )
        elif isinstance(data, list):
            entries, where = data, ""
        else:
            raise CorpusError(f"{self.path}: expected a JSON object or list, got {type(data).__name__}")
        for i, entry in enumerate(entries):
            self.stats.lines_read += 1
            caption = entry.get("caption") if isinstance(entry, dict) else entry
            if not isinstance(caption, str) or not caption.strip():
                self._bad(f"{where}[{i}]", f"expected a non-empty 'caption' string, got {caption!r:.60}")
                continue
            yield " ".join(caption.split())

    def _query_counts(self) -> Iterator[tuple[str, float]]:
        for lineno, line in self._lines():
            if not line.strip():
                continue
            fields = line.split("\t")
            if len(fields) != 2:
                self._bad(str(lineno), f"expected 'query<TAB>count', got {len(fields)} field(s)")
                continue
            query, count_text = fields[0].strip(), fields[1].strip()
            if lineno == 1 and [query.lower(), count_text.lower()] == ["query", "count"]:
                continue
            try:
                count = float(count_text)
            except ValueError:
                count = math.nan
            if not (math.isfinite(count) and 0 <= count <= MAX_COUNT):
                self._bad(str(lineno), f"count must be a non-negative number, got "
                          f"{count_text!r} (at most {MAX_COUNT:g})")
                continue
            if not query:
                self._bad(str(lineno), "empty query")
                continue
            yield query, (int(count) if count.is_integer() else count)

    def _conceptnet(self) -> Iterator[tuple[str, str, float]]:
        for lineno, line in self._lines():
            if not line.strip():
                continue
            fields = line.split("\t")
            if len(fields) != 3:
                self._bad(str(lineno), f"expected '/c/en/x<TAB>/c/en/y<TAB>weight', got {len(fields)} field(s)")
                continue
            start, end, weight_text = (f.strip() for f in fields)
            if not (start.startswith("/c/") and end.startswith("/c/")):
                self._bad(str(lineno), "concepts must be ConceptNet URIs like /c/en/cup")
                continue
            try:
                weight = float(weight_text)
            except ValueError:
                weight = math.nan
            if not (math.isfinite(weight) and 0 <= weight <= MAX_COUNT):
                self._bad(str(lineno), f"weight must be a non-negative number, got "
                          f"{weight_text!r} (at most {MAX_COUNT:g})")
                continue
            start_parts, end_parts = start.split("/"), end.split("/")
            if len(start_parts) < 4 or len(end_parts) < 4 or not start_parts[3] or not end_parts[3]:
                self._bad(str(lineno), "concept URI without a term")
                continue
            if start_parts[2] != "en" or end_parts[2] != "en":
                continue  # another language: valid, but not ours
            yield start_parts[3].replace("_", " "), end_parts[3].replace("_", " "), weight


@dataclass(frozen=True)
class TextBlock:
    """Whole lines of a TSV / text corpus, to be parsed by :func:`parse_text_block`.

    Attributes
    ----------
    path : the corpus file (for messages).
    first_line : line number of the first line in ``data`` (1-based).
    data : the raw (decompressed) bytes, ending with a newline unless at end of file.
    skip_bad_lines : skip and count malformed lines instead of raising.
    """

    path: str
    first_line: int
    data: bytes
    skip_bad_lines: bool


def parse_text_block(block: TextBlock) -> tuple[list[str], ReadStats]:
    """Captions (first tab-separated field, stripped) of a block, and its statistics.

    Blank lines are ignored. A line with a NUL byte, invalid UTF-8 or an empty first field is
    malformed: :class:`CorpusError` naming ``file:line``, or skipped and counted.

    Raises
    ------
    CorpusError
        On a malformed line unless ``block.skip_bad_lines``.
    """
    stats = ReadStats()
    data = block.data
    n_lines = data.count(b"\n") + (0 if data.endswith(b"\n") else 1)
    stats.lines_read = n_lines
    text: str | None = None
    too_long = len(data) > MAX_LINE_BYTES and max(map(len, data.split(b"\n"))) > MAX_LINE_BYTES
    if b"\x00" not in data and not too_long:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            text = None
    if text is not None:
        if block.first_line == 1 and text.startswith("\ufeff"):
            text = text[1:]
        lines = text.split("\n")
        if lines and lines[-1] == "":
            lines.pop()
        if "\t" not in text:
            captions = [c for c in (line.strip() for line in lines) if c]
            stats.records = len(captions)
            return captions, stats
        firsts = [line.split("\t", 1)[0].strip() for line in lines]
        if all(firsts):
            stats.records = len(firsts)
            return firsts, stats
    # Slow path: line by line, to name the bad line.
    captions = []
    for offset, raw in enumerate(data.split(b"\n")[:n_lines]):
        lineno = block.first_line + offset
        reason = None
        line = ""
        if len(raw) > MAX_LINE_BYTES:
            reason = _LONG_LINE
        elif b"\x00" in raw:
            reason = "NUL byte (binary data)"
        else:
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                reason = f"not valid UTF-8 ({exc.reason} at byte {exc.start})"
        if reason is None:
            if lineno == 1 and line.startswith("\ufeff"):
                line = line[1:]
            if not line.strip():
                continue
            caption = line.split("\t", 1)[0].strip()
            if caption:
                captions.append(caption)
                continue
            reason = "empty caption (the caption must be the first field)"
        message = f"{block.path}:{lineno}: {reason}"
        if not block.skip_bad_lines:
            raise CorpusError(message + " (use --skip-bad-lines to skip such lines)")
        stats.lines_skipped += 1
        if len(stats.bad_examples) < _MAX_BAD_EXAMPLES:
            stats.bad_examples.append(message)
    stats.records = len(captions)
    return captions, stats


def open_corpus(
    path: str | Path | CorpusSpec,
    *,
    format: str | None = None,
    text_column: str | None = None,
    skip_bad_lines: bool = False,
) -> CorpusReader:
    """A :class:`CorpusReader` for ``path`` (format detected unless given).

    Raises
    ------
    CorpusError
        If the file cannot be read, is empty or binary, or the format is unknown.
    """
    spec = path if isinstance(path, CorpusSpec) else CorpusSpec(Path(path), format, text_column)
    return CorpusReader(spec, skip_bad_lines=skip_bad_lines)
