"""Knowledge sources and their weights: which corpus format is which source, and how to mix them.

Input: corpus formats (:data:`~slim_fg.knowledge_base.corpus.CORPUS_FORMATS`) and a weight per
source (``"procthor=1,captions=1,conceptnet=0.5"``). Output: :class:`SourceWeights`, used by
:func:`~slim_fg.knowledge_base.build.build_knowledge_base` to add the sources' raw counts as
``sum_s w_s * counts_s`` before scoring.

A source is a kind of evidence, not a file: the three caption corpora are one source
(``captions``), so their denominators (#"on the table") stay one corpus-level count.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from slim_fg.errors import KnowledgeBaseError

#: Every source name, in the order sources are reported.
SOURCES: tuple[str, ...] = (
    "captions", "query-counts", "conceptnet", "procthor", "housekeep", "ithor", "bddl", "homes",
)

#: The source of each corpus format.
SOURCE_OF_FORMAT: dict[str, str] = {
    "coco-json": "captions",
    "csv": "captions",
    "tsv": "captions",
    "text": "captions",
    "query-counts": "query-counts",
    "conceptnet": "conceptnet",
    "procthor": "procthor",
    "housekeep": "housekeep",
    "ithor": "ithor",
    "bddl": "bddl",
    "home-counts": "homes",
    "scene": "homes",
}


def _check_source(name: str, what: str) -> None:
    if name not in SOURCES:
        raise KnowledgeBaseError(f"{what}: unknown source {name!r}; expected one of {', '.join(SOURCES)}")


@dataclass(frozen=True)
class SourceWeights:
    """A weight per source (relation matches of a source count ``weight`` times); default 1.

    Attributes
    ----------
    weights : source name -> weight >= 0 (unlisted sources weigh 1; 0 drops a source's counts).
    """

    weights: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, value in self.weights.items():
            _check_source(name, "source weight")
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise KnowledgeBaseError(f"weight of source {name!r} must be a finite number >= 0, got {value!r}")
        object.__setattr__(self, "weights", dict(sorted(self.weights.items())))

    def weight(self, source: str) -> float:
        """The weight of ``source`` (1 when not listed)."""
        return float(self.weights.get(source, 1.0))

    @classmethod
    def parse(cls, text: str) -> SourceWeights:
        """Parse ``"procthor=1,captions=1,conceptnet=0.5"``.

        Raises
        ------
        KnowledgeBaseError
            On a malformed item, an unknown source or a bad weight (the message quotes the item).
        """
        weights: dict[str, float] = {}
        for item in (part.strip() for part in text.split(",")):
            if not item:
                continue
            name, sep, value = item.partition("=")
            try:
                number = float(value)
            except ValueError:
                number = math.nan
            if not sep or not math.isfinite(number):
                raise KnowledgeBaseError(f"--weight: expected SOURCE=NUMBER, got {item!r}")
            weights[name.strip()] = number
        return cls(weights)


def parse_sources(text: str) -> tuple[str, ...]:
    """Parse ``"captions,conceptnet"`` into source names (checked, duplicates removed, in order).

    Raises
    ------
    KnowledgeBaseError
        On an unknown source or an empty list.
    """
    names = tuple(dict.fromkeys(part.strip() for part in text.split(",") if part.strip()))
    if not names:
        raise KnowledgeBaseError(f"--sources: expected a comma-separated list of {', '.join(SOURCES)}")
    for name in names:
        _check_source(name, "--sources")
    return names


#: The weights of the bundled default KB, chosen on held-out corpus data (ProcTHOR placements,
#: caption supports and caption rooms, each predicted from the other half; the best criterion of
#: tools/choose_kb_weights.py; docs/knowledge_base.md), never on a scene file. Housekeep weighs
#: 0 until its weight is chosen on held-out data (its train objects): its pairwise counts are
#: kept per source for reference, and its conditional table (``KnowledgeBase.room_support``),
#: which no weight scales, is in the KB all the same. The placement counts of homes (``ithor``,
#: ``bddl``, ``homes``) weigh 0 in the pairwise distribution (F_CS, the landmarks' relation
#: graph): they enter the placement model (its own source weights, PlacementModelConfig), which
#: is where "where does the object stand" is answered; so the KB's pairs stay those of issue 21.
DEFAULT_WEIGHTS = SourceWeights({
    "bddl": 0.0, "captions": 1.0, "conceptnet": 0.0, "homes": 0.0, "housekeep": 0.0, "ithor": 0.0, "procthor": 0.5,
})
#: The weights of the first combined default KB (chosen on the apartment only), for comparisons.
APARTMENT_WEIGHTS = SourceWeights({"captions": 1.0, "conceptnet": 0.5, "procthor": 0.25})

__all__ = [
    "APARTMENT_WEIGHTS",
    "DEFAULT_WEIGHTS",
    "SOURCES",
    "SOURCE_OF_FORMAT",
    "SourceWeights",
    "parse_sources",
]
