"""How often small household objects stand on the floor, mined from the bundled captions.

Prints, for every small movable class of the vocabulary, the caption matches "X on floor" and
"X on <furniture>" (the KB's own phrase matcher, with "floor" added as one more class), and the
pooled floor share. ``AgentConfig.top_share`` (the share of a small target's uniform belief on
furniture tops, not the floor) is 1 minus that share, rounded to two decimals; see
docs/search.md. No scene file is read.

    python tools/floor_share.py [--corpus FILE ...]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from slim_fg.knowledge_base.corpus import open_corpus
from slim_fg.knowledge_base.relation_counts import (
    P_ON,
    P_SUPPORT,
    MinedCounts,
    PhraseMatcher,
    mine_captions,
)
from slim_fg.vocabulary import ClassInfo, load_vocabulary

CORPUS_DIR = Path(__file__).resolve().parents[1] / "knowledge" / "corpus"
CAPTIONS = (
    "coco_train2017_subset_captions.txt.gz",
    "coco_val2017_captions.txt.gz",
    "gcc_validation_captions.txt.gz",
)
FLOOR = ClassInfo("floor", "object", "large", (1.0, 1.0, 0.01), False, ("floor", "floors"))


def floor_counts(paths: Sequence[Path]) -> dict[str, tuple[float, float]]:
    """Per small movable class with any match: (matches on the floor, matches on furniture)."""
    classes = (*load_vocabulary().classes, FLOOR)
    floor = len(classes) - 1
    matcher = PhraseMatcher.build(classes)
    mined = MinedCounts()
    for path in paths:
        mined.merge(mine_captions(matcher, open_corpus(path).records()))
    furniture = [i for i, c in enumerate(classes[:-1]) if not c.is_room and c.size_class != "small"]
    result: dict[str, tuple[float, float]] = {}
    for i, info in enumerate(classes[:-1]):
        if info.is_room or info.size_class != "small" or not info.movable:
            continue
        on_floor = mined.matches[(P_ON, i, floor)] + mined.matches[(P_SUPPORT, floor, i)]
        on_furniture = sum(
            mined.matches[(P_ON, i, j)] + mined.matches[(P_SUPPORT, j, i)] for j in furniture
        )
        if on_floor + on_furniture > 0:
            result[info.name] = (float(on_floor), float(on_furniture))
    return result


def pooled_floor_share(counts: dict[str, tuple[float, float]]) -> float:
    """Floor matches over all floor + furniture matches, pooled over the classes."""
    floor = sum(f for f, _ in counts.values())
    total = sum(f + t for f, t in counts.values())
    return floor / total if total else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--corpus", nargs="*", type=Path, default=[CORPUS_DIR / n for n in CAPTIONS])
    args = parser.parse_args()
    counts = floor_counts(args.corpus)
    print(f"{'class':18} {'on floor':>8} {'on furniture':>12} {'floor share':>11}")
    for name, (on_floor, on_furniture) in counts.items():
        print(f"{name:18} {on_floor:8.0f} {on_furniture:12.0f} {on_floor / (on_floor + on_furniture):11.3f}")
    share = pooled_floor_share(counts)
    floor = sum(f for f, _ in counts.values())
    furniture = sum(t for _, t in counts.values())
    print(f"{'pooled':18} {floor:8.0f} {furniture:12.0f} {share:11.3f}")
    print(f"top share (AgentConfig.top_share): {1.0 - share:.2f}")


if __name__ == "__main__":
    main()
