"""Held-out data for choosing the KB's constants: ProcTHOR placements and caption relations.

Input: a parsed ProcTHOR ``receptacles.json`` (``{receptacle type: {object type: {"count": n}}}``),
the class mapping (:mod:`slim_fg.knowledge_base.procthor`) and a :class:`KnowledgeBase`. Output:
two half files' contents (:func:`split_receptacles`) and :class:`HeldoutScores`
(:func:`score_heldout`).

This is data for choosing constants (source weights) that is not an evaluation home: the KB is
built from the other sources plus one half of ProcTHOR's receptacle counts and scored on the
placements of the other half.

**Split** (deterministic, per receptacle type): the placements of one receptacle type are taken
as individual instances, object types in file order and each object's ``n`` instances in a row,
and dealt out alternately, instance ``k`` to half ``k % 2``. So a count of 16 gives 8 + 8, a
count of 1 goes to one half only (the other half never saw that pair), and the parity carries
over from one object type to the next, so single placements alternate between the halves.

**Score** of one held-out count ``n`` of (object class o, receptacle class c): the KB's pairwise
distribution (no relation graph, no BP) gives every candidate receptacle class c' the score
``s(c') = B(o, c')[On] + B(o, c')[In]``; candidates are the classes that some receptacle type of
the mapping maps to, except o itself. Then ``p = s(c) / sum_c' s(c')`` (the KB's probability
that o stands on / in c, given that it stands on / in one of them) and ``rank = 1 +`` the number
of other candidates with ``s >= s(c)``. Every placement counts once (weights ``n``): mean
``ln p`` (floored at :data:`MIN_PROBABILITY`), top-1, top-3, mean reciprocal rank.

**Captions held out** (:func:`split_caption_lines`, :func:`caption_heldout_counts`): the same
test on the other real source. The caption lines are dealt out in blocks of
:data:`CAPTION_BLOCK` lines, alternately (COCO lists the five captions of one image within a few
lines of each other, so blocks keep an image in one half except at a block's edge). A held-out
half is mined with the KB's own phrase matcher: its "o on / in c" matches (both directions, as
the KB counts them) are held-out placements of o on the receptacle classes above, and its "o in
r" matches with a room class r are held-out room placements, scored by the same
:func:`score_heldout` with the room classes as candidates (a room's valid relation is In only,
so ``s(r) = B(o, r)[In]``).
"""

from __future__ import annotations

import gzip
import json
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.knowledge_base.procthor import ProcthorMapping
from slim_fg.knowledge_base.relation_counts import (
    KnowledgeConfig,
    PhraseMatcher,
    mine_captions,
    pair_relation_counts,
)
from slim_fg.knowledge_base.store import KnowledgeBase
from slim_fg.vocabulary import Vocabulary

#: Floor of a probability before its logarithm.
MIN_PROBABILITY = 1e-6
#: "top-3" of the held-out accuracy.
TOP_K = 3
#: Caption lines per block of the caption split.
CAPTION_BLOCK = 500

_IN, _ON = 0, 1  # RELATIONS order: In, On, Contain, Support, Proximity, Disjoint


def _entry_count(entry: Any) -> float:
    return float(entry["count"] if isinstance(entry, dict) else entry)


def split_receptacles(data: Mapping[str, Mapping[str, Any]]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The two halves of a (checked) receptacles.json object, same structure, ``{"count": n}``.

    Counts must be whole numbers (they are placement instances); object types with no instance
    in a half are left out of it, receptacle types with none are left out too.

    Raises
    ------
    ValueError
        If a count is not a non-negative whole number.
    """
    halves: tuple[dict[str, Any], dict[str, Any]] = ({}, {})
    for receptacle, objects in data.items():
        k = 0  # instances dealt so far for this receptacle type
        parts: tuple[dict[str, Any], dict[str, Any]] = ({}, {})
        for obj, entry in objects.items():
            n = _entry_count(entry)
            if n < 0 or not float(n).is_integer():
                raise ValueError(f"{receptacle}.{obj}: a placement count must be a whole number, got {n!r}")
            first = (int(n) + (k % 2 == 0)) // 2  # instances k, k+2, ... go to half 0
            for half, m in zip(parts, (first, int(n) - first), strict=True):
                if m:
                    half[obj] = {"count": m}
            k += int(n)
        for half, part in zip(halves, parts, strict=True):
            if part:
                half[receptacle] = part
    return halves


def split_caption_lines(lines: Sequence[str], block: int = CAPTION_BLOCK) -> tuple[list[str], list[str]]:
    """The two halves of a caption corpus: blocks of ``block`` lines dealt out alternately."""
    if block < 1:
        raise ValueError(f"block must be >= 1, got {block}")
    halves: tuple[list[str], list[str]] = ([], [])
    for i, line in enumerate(lines):
        halves[(i // block) % 2].append(line)
    return halves


def caption_heldout_counts(
    captions: Iterable[str],
    vocabulary: Vocabulary,
    candidates: Sequence[str],
    config: KnowledgeConfig | None = None,
) -> tuple[dict[tuple[str, str], float], dict[tuple[str, str], float]]:
    """Held-out placements in captions: ``(supports, rooms)``, each ``(object, class) -> matches``.

    ``supports``: for every object class o and candidate receptacle class c (c != o), the "o in
    c" + "o on c" matches (with "c containing / topped with o"); ``rooms``: for every object class
    o and room class r, the "o in r" matches. Pairs with no match are left out.
    """
    cfg = config if config is not None else KnowledgeConfig()
    matcher = PhraseMatcher.build(vocabulary.classes, max_gap=cfg.max_gap_words)
    names = [c.name for c in vocabulary.classes]
    counts = pair_relation_counts(mine_captions(matcher, captions), len(names))
    wanted = set(candidates)
    supports: dict[tuple[str, str], float] = {}
    rooms: dict[tuple[str, str], float] = {}
    for i, info in enumerate(vocabulary.classes):
        if info.category != "object":
            continue
        for j, other in enumerate(vocabulary.classes):
            if i == j:
                continue
            n_in, n_on = float(counts[i, j, _IN]), float(counts[i, j, _ON])
            if other.category == "room" and n_in > 0:
                rooms[(info.name, other.name)] = n_in
            elif other.name in wanted and n_in + n_on > 0:
                supports[(info.name, other.name)] = n_in + n_on
    return dict(sorted(supports.items())), dict(sorted(rooms.items()))


def receptacle_candidates(mapping: ProcthorMapping) -> tuple[str, ...]:
    """The vocabulary classes that some receptacle type of ``mapping`` maps to (sorted)."""
    return tuple(sorted({c for r in mapping.receptacles if (c := mapping.classes.get(r)) is not None}))


def heldout_counts(data: Mapping[str, Mapping[str, Any]], mapping: ProcthorMapping) -> dict[tuple[str, str], float]:
    """(object class, receptacle class) -> placements, mapped types only, same class skipped."""
    counts: dict[tuple[str, str], float] = defaultdict(float)
    for receptacle, objects in data.items():
        c = mapping.classes.get(receptacle)
        for obj, entry in objects.items():
            o = mapping.classes.get(obj)
            if c is None or o is None or o == c:
                continue
            counts[(o, c)] += _entry_count(entry)
    return dict(sorted(counts.items()))


@dataclass(frozen=True)
class HeldoutScores:
    """Placement-weighted scores of a KB on held-out (object, receptacle) counts.

    Attributes
    ----------
    mean_log_p : mean ln p of the true receptacle class (see the module docstring).
    top1, top3, mrr : share ranked first / in the top 3, mean reciprocal rank.
    placements : held-out placements scored (sum of counts); pairs : distinct (object, receptacle).
    """

    mean_log_p: float
    top1: float
    top3: float
    mrr: float
    placements: float
    pairs: int


def score_heldout(kb: KnowledgeBase, counts: Mapping[tuple[str, str], float], candidates: tuple[str, ...]) -> HeldoutScores:
    """Score ``kb`` on held-out ``counts`` ranked among ``candidates`` (see the module docstring).

    Raises
    ------
    ValueError
        If there is no held-out placement, or a true receptacle is not a candidate.
    KnowledgeBaseError
        If a class is not in the KB.
    """
    total = sum(counts.values())
    if total <= 0:
        raise ValueError("no held-out placement to score")
    log_p = top1 = top3 = rr = 0.0
    for (obj, truth), n in counts.items():
        if truth not in candidates:
            raise ValueError(f"held-out receptacle class {truth!r} is not a candidate")
        scores = {c: float(kb.distribution(obj, c)[[_IN, _ON]].sum()) for c in candidates if c != obj}
        s_true = scores[truth]
        norm = sum(scores.values())
        p = s_true / norm if norm > 0 else 0.0
        rank = 1 + sum(1 for c, s in scores.items() if c != truth and s >= s_true)
        log_p += n * math.log(max(p, MIN_PROBABILITY))
        top1 += n * (rank == 1)
        top3 += n * (rank <= TOP_K)
        rr += n / rank
    return HeldoutScores(
        mean_log_p=log_p / total,
        top1=top1 / total,
        top3=top3 / total,
        mrr=rr / total,
        placements=float(total),
        pairs=len(counts),
    )


def mean_scores(parts: list[HeldoutScores]) -> HeldoutScores:
    """Placement-weighted mean of several :class:`HeldoutScores` (e.g. both split directions)."""
    w = np.array([s.placements for s in parts])

    def avg(name: str) -> float:
        return float(np.dot(w, [getattr(s, name) for s in parts]) / w.sum())

    return HeldoutScores(avg("mean_log_p"), avg("top1"), avg("top3"), avg("mrr"), float(w.sum()),
                         sum(s.pairs for s in parts))


@dataclass(frozen=True)
class HeldoutHalves:
    """Both held-out splits of the bundled corpora, their halves written to a folder.

    Attributes
    ----------
    receptacles, captions, others : the bundled ProcTHOR receptacles file, caption corpora and
        every other corpus file.
    procthor_halves : the two receptacle halves (files); ``procthor_tests[k]``: the placements of
        half k, (object, receptacle) -> count.
    caption_halves : the caption corpora's two halves (files per corpus); ``caption_tests[k]``:
        half k's ``(supports, rooms)`` counts (:func:`caption_heldout_counts`).
    candidates : the receptacle classes (:func:`receptacle_candidates`).
    """

    receptacles: Path
    captions: list[Path]
    others: list[Path]
    procthor_halves: list[Path]
    procthor_tests: list[dict[tuple[str, str], float]]
    caption_halves: tuple[list[Path], list[Path]]
    caption_tests: list[tuple[dict[tuple[str, str], float], dict[tuple[str, str], float]]]
    candidates: tuple[str, ...]


def write_heldout_halves(
    folder: Path, files: Sequence[Path], vocabulary: Vocabulary, mapping: ProcthorMapping
) -> HeldoutHalves:
    """Split the bundled ``files`` (ProcTHOR per receptacle type, captions in blocks) into halves
    written under ``folder``, with each half's held-out counts."""
    receptacles = next(p for p in files if p.name == "receptacles.json")
    captions = [p for p in files if p.name.endswith("captions.txt.gz")]
    others = [p for p in files if p != receptacles and p not in captions]
    candidates = receptacle_candidates(mapping)
    halves = split_receptacles(json.loads(receptacles.read_text(encoding="utf-8")))
    procthor_halves = []
    for k, half in enumerate(halves):
        path = folder / f"receptacles_half{k}.json"
        path.write_text(json.dumps(half, allow_nan=False), encoding="utf-8")
        procthor_halves.append(path)
    caption_halves: tuple[list[Path], list[Path]] = ([], [])
    caption_lines: tuple[list[str], list[str]] = ([], [])
    for corpus in captions:
        with gzip.open(corpus, "rt", encoding="utf-8") as handle:
            parts = split_caption_lines(handle.read().splitlines())
        for k, lines in enumerate(parts):
            path = folder / f"{corpus.name.removesuffix('.txt.gz')}_half{k}.txt.gz"
            with gzip.open(path, "wt", encoding="utf-8") as handle:
                handle.write("\n".join(lines) + "\n")
            caption_halves[k].append(path)
            caption_lines[k].extend(lines)
    return HeldoutHalves(
        receptacles, captions, others, procthor_halves,
        [heldout_counts(half, mapping) for half in halves],
        caption_halves,
        [caption_heldout_counts(lines, vocabulary, candidates) for lines in caption_lines],
        candidates,
    )


__all__ = [
    "CAPTION_BLOCK",
    "HeldoutHalves",
    "HeldoutScores",
    "caption_heldout_counts",
    "heldout_counts",
    "mean_scores",
    "receptacle_candidates",
    "score_heldout",
    "split_caption_lines",
    "split_receptacles",
    "write_heldout_halves",
]
