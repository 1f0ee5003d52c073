"""Count the placements of a set of homes into a ``home-counts`` file (a KB source, ``homes``).

Usage::

    python tools/make_home_counts.py /tmp/procthor/probe/*.yaml --out knowledge/corpus/homes/procthor_probe.csv
    python tools/make_home_counts.py ../shared/homes/procthor/probe.jsonl.gz --out ...   # imported in memory

Each home gives its targets' own placements, its ``small_objects`` and its small landmarks on a
support (class, relation, support class, room class) and every landmark once in its room
(:func:`slim_fg.knowledge_base.placement_counts.home_records`); the counts are summed over the
homes. A ``.jsonl.gz`` ProcTHOR file is imported house by house with
:func:`slim_fg.scene.procthor.import_procthor` (no placement test: every instance counts), so
the houses themselves never need to be written. Only the probe homes may feed the bundled KB,
never the dev homes (docs/knowledge_base.md).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slim_fg.knowledge_base.placement_counts import home_records, write_home_counts  # noqa: E402


def load_homes(paths: Sequence[str | Path]) -> Iterator[Any]:
    """Scenes of scene files, or of every house of ProcTHOR ``.jsonl(.gz)`` files (in order)."""
    from slim_fg.scene.scene_file import load_scene

    for raw in paths:
        path = Path(raw)
        if path.name.endswith((".jsonl", ".jsonl.gz")):
            from slim_fg.scene.procthor import import_procthor, parse_house, read_houses

            for lineno, text in read_houses(path):
                where = f"{path}:{lineno}"
                house = parse_house(text, where)
                yield import_procthor(house, where=where, name=f"{path.name.split('.')[0]}_{lineno:03d}",
                                      validate=False).scene
        else:
            yield load_scene(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("homes", nargs="+", help="scene files or ProcTHOR .jsonl.gz files")
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args(argv)
    records = []
    n = 0
    for scene in load_homes(args.homes):
        records += home_records(scene)
        n += 1
    rows = write_home_counts(records, args.out)
    placed = sum(r.count for r in records if r.support)
    print(f"{n} homes, {placed:g} placements, {rows} rows -> {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
