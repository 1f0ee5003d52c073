"""Build a knowledge base: corpora -> (chunked, optionally parallel) counts -> scores -> KB.

Input: corpus files (:mod:`slim_fg.knowledge_base.corpus`), a vocabulary and a
:class:`~slim_fg.knowledge_base.relation_counts.KnowledgeConfig`. Output: a
:class:`~slim_fg.knowledge_base.store.KnowledgeBase` with full provenance.

Each corpus belongs to a source (:mod:`slim_fg.knowledge_base.sources`: captions, query counts,
ConceptNet, ProcTHOR, Housekeep); the merged counts are ``sum_s w_s * counts_s`` and each
source's own relation counts are kept in the KB (``source_counts``), so ``kb show`` can say where
a number comes from. A conditional source (Housekeep) also gives its votes on "object on / in
support, given the room" (``room_support``), unweighted.

Records are cut into chunks of :data:`CHUNK_RECORDS`, each chunk is mined on its own (in this
process for ``jobs=1``, in ``jobs`` worker processes otherwise) and the chunk counts are merged
in file order, so every ``jobs`` gives the same counts and the same KB bytes.
"""

from __future__ import annotations

import multiprocessing
import sys
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from itertools import islice
from multiprocessing.context import BaseContext
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import CorpusError, KnowledgeBaseError
from slim_fg.knowledge_base.corpus import (
    CorpusReader,
    CorpusSpec,
    ReadStats,
    TextBlock,
    detect_format,
    file_sha256,
    open_corpus,
    parse_text_block,
)
from slim_fg.knowledge_base.housekeep import (
    DEFAULT_PLAUSIBLE,
    check_plausible,
    load_housekeep_mapping,
    mine_housekeep,
)
from slim_fg.knowledge_base.placement_counts import COUNT_SOURCES, mine_counts
from slim_fg.knowledge_base.procthor import load_procthor_mapping, mine_placements
from slim_fg.knowledge_base.relation_counts import (
    KnowledgeConfig,
    MinedCounts,
    PhraseMatcher,
    mine_captions,
    mine_conceptnet,
    mine_query_counts,
    pair_relation_counts,
    score_relations,
)
from slim_fg.knowledge_base.sources import DEFAULT_WEIGHTS, SOURCE_OF_FORMAT, SOURCES, SourceWeights
from slim_fg.knowledge_base.store import KnowledgeBase, RoomSupportVotes, tool_version
from slim_fg.paths import knowledge_dir
from slim_fg.vocabulary import Vocabulary, load_vocabulary
from slim_fg.workers import guarded_pool, terminate_pool

#: Records per mining chunk (fixed, so that chunking never depends on ``jobs``).
CHUNK_RECORDS = 16384
_MAX_JOBS = 64

ProgressCallback = Callable[[int], None]


def bundled_corpus_dir() -> Path:
    """The folder of the bundled corpus (``knowledge/corpus``)."""
    return knowledge_dir() / "corpus"


def bundled_corpora(sources: Sequence[str] | None = None) -> list[Path]:
    """The bundled corpus files: ``knowledge/corpus/*.gz``, ``knowledge/corpus/procthor/*.json``,
    ``knowledge/corpus/housekeep/*.csv.gz``, then the placement counts ``ithor/*.csv.gz``,
    ``bddl/*.csv`` and ``homes/*.csv``, each group sorted by name; with ``sources``, only the
    files of those sources.

    Raises
    ------
    CorpusError
        If the folder holds no corpus file (of the given sources).
    """
    folder = bundled_corpus_dir()
    files = []
    if folder.is_dir():
        files = sorted(p for p in folder.glob("*.gz") if p.is_file())
        files += sorted(p for p in (folder / "procthor").glob("*.json") if p.is_file())
        files += sorted(p for p in (folder / "housekeep").glob("*.csv.gz") if p.is_file())
        for sub, pattern in (("ithor", "*.csv.gz"), ("bddl", "*.csv"), ("homes", "*.csv")):
            files += sorted(p for p in (folder / sub).glob(pattern) if p.is_file())
    if sources is not None:
        files = [p for p in files if SOURCE_OF_FORMAT[detect_format(p)] in sources]
    if not files:
        wanted = f" of source(s) {', '.join(sources)}" if sources is not None else ""
        raise CorpusError(f"{folder}: no bundled corpus files{wanted} found")
    return files


def default_kb_name(
    corpora: Sequence[str | Path],
    weights: SourceWeights = DEFAULT_WEIGHTS,
    format: str | None = None,
    text_column: str | None = None,
    housekeep_plausible: str = DEFAULT_PLAUSIBLE,
) -> str:
    """The name of a KB built from ``corpora`` with ``weights``, when none is given.

    It says what the KB is made of, never where it is written: ``"default"`` for every bundled
    corpus at the default weights, the sources joined by ``+`` for a subset of the bundled ones
    (``"captions"``), the file stems for other corpora (``"coco_val2017_prompts"``); weights other
    than the default are appended (``"captions+procthor weights captions=1,procthor=1"``), and
    a Housekeep plausibility other than the default (``"default housekeep plausible=correct"``).
    """
    paths = [Path(p) for p in corpora]
    kinds = {SOURCE_OF_FORMAT[format or detect_format(p, text_column)] for p in paths}
    used = [s for s in SOURCES if s in kinds]
    bundled = bundled_corpus_dir().resolve()
    if all(p.resolve().is_relative_to(bundled) for p in paths) and paths == [
        Path(p) for p in bundled_corpora(used)
    ]:
        everything = [Path(p) for p in bundled_corpora()]
        if paths == everything and weights == DEFAULT_WEIGHTS:
            if housekeep_plausible == DEFAULT_PLAUSIBLE:
                return "default"
            return f"default housekeep plausible={housekeep_plausible}"
        name = "+".join(used)
    else:
        name = "+".join(p.name.split(".")[0] for p in paths)
    if any(weights.weight(s) != DEFAULT_WEIGHTS.weight(s) for s in used):
        name += " weights " + ",".join(f"{s}={weights.weight(s):g}" for s in used)
    if "housekeep" in used and housekeep_plausible != DEFAULT_PLAUSIBLE:
        name += f" housekeep plausible={housekeep_plausible}"
    return name


# --------------------------------------------------------------------------- workers
_WORKER: dict[str, Any] = {}


def _init_worker(matcher: PhraseMatcher, vocabulary: Vocabulary) -> None:
    _WORKER["matcher"] = matcher
    _WORKER["vocabulary"] = vocabulary


def _mine_chunk(kind: str, chunk: list[Any]) -> MinedCounts:
    return _mine(kind, chunk, _WORKER["matcher"], _WORKER["vocabulary"])


def _mine_block(block: TextBlock, matcher: PhraseMatcher | None = None) -> tuple[MinedCounts, ReadStats]:
    captions, stats = parse_text_block(block)
    return mine_captions(matcher or _WORKER["matcher"], captions), stats


def _mine(kind: str, chunk: list[Any], matcher: PhraseMatcher, vocabulary: Vocabulary) -> MinedCounts:
    if kind == "captions":
        return mine_captions(matcher, chunk)
    if kind == "query-counts":
        return mine_query_counts(matcher, chunk)
    if kind == "placements":
        return mine_placements(vocabulary, load_procthor_mapping(), chunk)
    return mine_conceptnet(vocabulary, chunk)


def _chunks(records: Iterator[Any]) -> Iterator[list[Any]]:
    while True:
        chunk = list(islice(records, CHUNK_RECORDS))
        if not chunk:
            return
        yield chunk


def _mine_reader(
    reader: CorpusReader,
    matcher: PhraseMatcher,
    vocabulary: Vocabulary,
    pool: ProcessPoolExecutor | None,
    jobs: int,
    progress: ProgressCallback | None,
    housekeep_plausible: str = DEFAULT_PLAUSIBLE,
) -> MinedCounts:
    total = MinedCounts()
    kind = reader.kind
    if reader.format in ("text", "tsv"):
        # Reading, decoding and mining all happen per block (in the workers when jobs > 1).
        blocks: deque[Future[tuple[MinedCounts, ReadStats]]] = deque()

        def _collect(result: tuple[MinedCounts, ReadStats]) -> None:
            counts, stats = result
            total.merge(counts)
            reader.merge_stats(stats)
            if progress is not None:
                progress(stats.records)

        for block in reader.text_blocks():
            if pool is None:
                _collect(_mine_block(block, matcher))
                continue
            blocks.append(pool.submit(_mine_block, block))
            while len(blocks) > 2 * jobs:
                _collect(blocks.popleft().result())
        while blocks:
            _collect(blocks.popleft().result())
        if reader.stats.records == 0:
            raise reader.empty_error()
        return total
    if kind == "counts":
        records = list(reader.records())
        if progress is not None:
            progress(len(records))
        return mine_counts(vocabulary, reader.format, records)
    if kind == "votes":
        # One whole file at once: "support In room" counts each listed pair once.
        records = list(reader.records())
        counts = mine_housekeep(vocabulary, load_housekeep_mapping(), records, housekeep_plausible)
        if progress is not None:
            progress(len(records))
        return counts
    if pool is None or kind in ("conceptnet", "placements"):
        for chunk in _chunks(reader.records()):
            total.merge(_mine(kind, chunk, matcher, vocabulary))
            if progress is not None:
                progress(len(chunk))
        return total
    pending: deque[tuple[Future[MinedCounts], int]] = deque()
    for chunk in _chunks(reader.records()):
        pending.append((pool.submit(_mine_chunk, kind, chunk), len(chunk)))
        while len(pending) > 2 * jobs:
            future, n = pending.popleft()
            total.merge(future.result())
            if progress is not None:
                progress(n)
    while pending:
        future, n = pending.popleft()
        total.merge(future.result())
        if progress is not None:
            progress(n)
    return total


def _mp_context() -> BaseContext:
    """``fork`` on Linux (no re-import of ``__main__``, fast start), ``spawn`` elsewhere."""
    if sys.platform == "linux":
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("spawn")


def _as_spec(item: str | Path | CorpusSpec, fmt: str | None, text_column: str | None) -> CorpusSpec:
    if isinstance(item, CorpusSpec):
        return item
    return CorpusSpec(Path(item), fmt, text_column)


def build_knowledge_base(
    corpora: Sequence[str | Path | CorpusSpec],
    *,
    vocabulary: Vocabulary | str | Path | None = None,
    config: KnowledgeConfig = KnowledgeConfig(),  # noqa: B008 - frozen, immutable default
    jobs: int = 1,
    format: str | None = None,
    text_column: str | None = None,
    skip_bad_lines: bool = False,
    name: str = "default",
    progress: ProgressCallback | None = None,
    weights: SourceWeights = DEFAULT_WEIGHTS,
    housekeep_plausible: str = DEFAULT_PLAUSIBLE,
) -> KnowledgeBase:
    """Mine ``corpora`` and return the knowledge base.

    Parameters
    ----------
    corpora : corpus files (or :class:`CorpusSpec` with a per-file format / text column).
    vocabulary : a :class:`Vocabulary`, a vocabulary file, or ``None`` for the bundled one.
    config : mining and smoothing settings.
    jobs : worker processes for caption and query-count corpora (1 = this process only); the
        result does not depend on it.
    format, text_column : applied to every plain path in ``corpora`` (``None`` = detect / default).
    skip_bad_lines : skip and count malformed lines instead of raising.
    name : the KB's name.
    progress : called with the number of records after each chunk.
    weights : the weight of each source (:class:`SourceWeights`); the KB's counts are
        ``sum_s w_s * counts_s``. A source with one corpus kind and weight 1 is unchanged.
    housekeep_plausible : which Housekeep votes count as plausible: ``"correct+misplaced"``
        (default; misplaced = a plausible place to find an untidy object) or ``"correct"``
        (:data:`~slim_fg.knowledge_base.housekeep.PLAUSIBLE_MODES`); recorded per Housekeep
        corpus in the provenance (``plausible``).

    Raises
    ------
    CorpusError
        If a corpus is unreadable, binary, empty or has a malformed line.
    VocabularyError
        If the vocabulary file is malformed.
    KnowledgeBaseError
        If ``jobs`` or the corpus list is invalid.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= _MAX_JOBS:
        raise KnowledgeBaseError(f"jobs must be an integer in [1, {_MAX_JOBS}], got {jobs!r}")
    if not corpora:
        raise CorpusError("no corpus given (pass at least one corpus file)")
    check_plausible(housekeep_plausible)
    vocab = vocabulary if isinstance(vocabulary, Vocabulary) else load_vocabulary(vocabulary)
    specs = [_as_spec(c, format, text_column) for c in corpora]
    # Open every corpus first, so that a bad file fails before any mining.
    readers = [open_corpus(spec, skip_bad_lines=skip_bad_lines) for spec in specs]
    matcher = PhraseMatcher.build(vocab.classes, max_gap=config.max_gap_words)
    per_source: dict[str, MinedCounts] = {}
    corpus_info = []
    pool: ProcessPoolExecutor | None = None
    try:
        if jobs > 1:
            pool = guarded_pool(jobs, _init_worker, (matcher, vocab), _mp_context())
        seen: dict[str, str] = {}
        for reader in readers:
            digest = file_sha256(reader.path)
            if digest in seen:  # the same bytes twice: one source's evidence, counted once
                corpus_info.append({"file": reader.path.name, "format": reader.format, "sha256": digest,
                                    "lines_read": 0, "lines_skipped": 0, "records": 0,
                                    "duplicate_of": seen[digest]})
                continue
            seen[digest] = reader.path.name
            try:
                mined = _mine_reader(reader, matcher, vocab, pool, jobs, progress, housekeep_plausible)
            except BrokenProcessPool as exc:
                raise KnowledgeBaseError(
                    f"{reader.path}: a mining worker process died ({exc}); retry with jobs=1"
                ) from exc
            per_source.setdefault(SOURCE_OF_FORMAT[reader.format], MinedCounts()).merge(mined)
            info: dict[str, Any] = {
                "file": reader.path.name,
                "format": reader.format,
                "sha256": digest,
                "lines_read": reader.stats.lines_read,
                "lines_skipped": reader.stats.lines_skipped,
                "records": reader.stats.records,
            }
            if reader.kind == "votes":
                info["plausible"] = housekeep_plausible
            if reader.kind in ("placements", "votes", "counts"):
                info["unmapped"] = {k: _plain(v) for k, v in sorted(mined.unmapped.items())}
            corpus_info.append(info)
    except BaseException:
        if pool is not None:  # an error or Ctrl-C: end the workers now, do not wait for them
            terminate_pool(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    total = MinedCounts()
    for source in sorted(per_source):  # a fixed order: the same bytes for any corpus order
        total.merge(per_source[source].scaled(weights.weight(source)))
    scores = score_relations(total, vocab, config)
    provenance = {
        "tool": "slim-fg",
        "tool_version": tool_version(),
        "captions": total.captions,
        "corpora": corpus_info,
        "sources": {s: {"weight": weights.weight(s)} for s in sorted(per_source)},
    }
    k = len(vocab)
    source_counts = {s: _source_relation_counts(per_source[s], k) for s in sorted(per_source)}
    for s in COUNT_SOURCES:  # placement counts: judged = the (object, room)'s total placements
        if s in per_source:
            _fill_judged(per_source[s])
    room_support = {
        s: _room_support_votes(per_source[s], k) for s in sorted(per_source) if per_source[s].room_support_judged
    }
    return KnowledgeBase(
        name=name,
        vocabulary=vocab,
        counts_array=scores.counts,
        frequencies_array=scores.frequencies,
        distribution_array=scores.distribution,
        support_array=scores.support,
        mentions=scores.mentions,
        denominators=scores.denominators,
        config=config.to_dict(),
        provenance=provenance,
        vocabulary_sha256=vocab.sha256,
        source_counts=source_counts,
        room_support=room_support,
    )


def _fill_judged(mined: MinedCounts) -> None:
    """For a placement-count source: ``judged[o, r, s]`` = all placements of o in rooms of class
    r (so plausible / judged is the share on s), for every s that holds some."""
    totals: dict[tuple[int, int], float] = {}
    for (o, r, _), n in mined.room_support_plausible.items():
        totals[(o, r)] = totals.get((o, r), 0.0) + n
    mined.room_support_judged.clear()
    for (o, r, s), n in mined.room_support_plausible.items():
        if n > 0:
            mined.room_support_judged[(o, r, s)] = totals[(o, r)]  # type: ignore[assignment]


def _room_support_votes(mined: MinedCounts, k: int) -> RoomSupportVotes:
    """(K, K, K) plausible and judged votes of one source, ``[object, room, support]``."""
    plausible = np.zeros((k, k, k))
    judged = np.zeros((k, k, k))
    for (o, r, s), n in mined.room_support_judged.items():
        judged[o, r, s] = n
        plausible[o, r, s] = mined.room_support_plausible[(o, r, s)]
    return RoomSupportVotes(plausible, judged)


def _source_relation_counts(mined: MinedCounts, k: int) -> NDArray[np.float64]:
    """(K, K, 6) one source's relation counts; ConceptNet "i AtLocation j" weight as In(i, j)."""
    counts = pair_relation_counts(mined, k)
    for (x, y), w in sorted(mined.conceptnet.items()):
        counts[x, y, 0] += w
        counts[y, x, 2] += w
    return counts


def _plain(value: float) -> int | float:
    return int(value) if float(value).is_integer() else float(value)


def iter_records(paths: Iterable[str | Path], **kwargs: Any) -> Iterator[Any]:
    """All records of ``paths`` in order (a convenience for tools and tests)."""
    for path in paths:
        yield from open_corpus(path, **kwargs).records()


__all__ = [
    "CHUNK_RECORDS",
    "build_knowledge_base",
    "bundled_corpora",
    "bundled_corpus_dir",
    "default_kb_name",
    "iter_records",
]
