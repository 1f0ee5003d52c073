"""How often small household objects stand on the floor, mined from the bundled captions.

Prints, for every small movable class of the vocabulary, the caption matches "X on floor" and
"X on <furniture>" (the KB's own phrase matcher, with "floor" added as one more class), and the
pooled floor share. ``AgentConfig.top_share`` (the share of a target's prior on furniture tops,
not the floor) is 1 minus that share, rounded; see docs/search.md. No scene file is read.

    python tools/floor_share.py [--corpus FILE ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from slim_fg.knowledge_base.corpus import open_corpus
from slim_fg.knowledge_base.relation_counts import P_ON, P_SUPPORT, PhraseMatcher, mine_captions
from slim_fg.vocabulary import ClassInfo, load_vocabulary

CORPUS_DIR = Path(__file__).resolve().parents[1] / "knowledge" / "corpus"
CAPTIONS = ("coco_train2017_subset_captions.txt.gz", "coco_val2017_captions.txt.gz",
            "gcc_validation_captions.txt.gz")
FLOOR = ClassInfo("floor", "object", "large", (1.0, 1.0, 0.01), False, ("floor", "floors"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", nargs="*", type=Path,
                        default=[CORPUS_DIR / name for name in CAPTIONS])
    args = parser.parse_args()
    classes = (*load_vocabulary().classes, FLOOR)
    floor = len(classes) - 1
    matcher = PhraseMatcher.build(classes)
    mined = None
    for path in args.corpus:
        counts = mine_captions(matcher, open_corpus(path).records())
        if mined is None:
            mined = counts
        else:
            mined.merge(counts)
    assert mined is not None
    furniture = {i for i, c in enumerate(classes[:-1]) if not c.is_room and c.size_class != "small"}
    total_floor = total_surface = 0.0
    print(f"{'class':18} {'on floor':>8} {'on furniture':>12} {'floor share':>11}")
    for i, info in enumerate(classes[:-1]):
        if info.is_room or info.size_class != "small" or not info.movable:
            continue
        on_floor = mined.matches[(P_ON, i, floor)] + mined.matches[(P_SUPPORT, floor, i)]
        on_furniture = sum(
            mined.matches[(P_ON, i, j)] + mined.matches[(P_SUPPORT, j, i)] for j in furniture
        )
        if on_floor + on_furniture == 0:
            continue
        total_floor += on_floor
        total_surface += on_floor + on_furniture
        print(f"{info.name:18} {on_floor:8.0f} {on_furniture:12.0f} {on_floor / (on_floor + on_furniture):11.3f}")
    print(f"{'pooled':18} {total_floor:8.0f} {total_surface - total_floor:12.0f} "
          f"{total_floor / total_surface:11.3f}")


if __name__ == "__main__":
    main()
