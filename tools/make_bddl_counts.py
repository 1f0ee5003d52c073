"""Count the placements stated by BEHAVIOR-1K's activity definitions (the ``bddl`` package).

Usage::

    pip download bddl==3.6.0 --no-deps -d /tmp/bddl && python tools/make_bddl_counts.py /tmp/bddl/bddl-3.6.0.tar.gz

Reads every ``activity_definitions/*/problem0.bddl`` of the sdist (one initial state per activity),
takes the ``(ontop X Y)`` and ``(inside X Y)`` atoms of its ``(:init ...)`` section (negated atoms
are skipped), and gives each placement the room of its support chain (``(inroom Y room)`` of Y,
else of what Y stands on, ...; empty if none). Writes
``knowledge/corpus/bddl/placements.csv`` (``object_synset,relation,support_synset,room,count``,
WordNet synsets as BDDL spells them, sorted) and copies the package's MIT ``LICENSE`` beside it.
The package itself is not committed; the class mapping is ``knowledge/bddl_classes.yaml``.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
import tarfile
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT_DIR = ROOT / "knowledge" / "corpus" / "bddl"
_ATOM = re.compile(r"\(\s*(ontop|inside|inroom)\s+([^\s()]+)\s+([^\s()]+)\s*\)")
_NOT = re.compile(r"\(\s*not\s*\([^()]*\)\s*\)")
_INSTANCE = re.compile(r"^(.+\.n\.\d+)_\d+$")


def synset(instance: str) -> str:
    """``mug.n.04_1`` -> ``mug.n.04`` (a name without an instance suffix is kept)."""
    match = _INSTANCE.match(instance)
    return match.group(1) if match else instance


def init_section(text: str) -> str:
    """The ``(:init ...)`` block of a BDDL problem (balanced parentheses), '' if none."""
    start = text.find("(:init")
    if start < 0:
        return ""
    depth = 0
    for k in range(start, len(text)):
        depth += {"(": 1, ")": -1}.get(text[k], 0)
        if depth == 0:
            return text[start : k + 1]
    raise ValueError("unbalanced parentheses in (:init ...)")


def placements(text: str) -> list[tuple[str, str, str, str]]:
    """(object synset, relation, support synset, room) of every ontop / inside atom."""
    init = _NOT.sub(" ", init_section(text))
    on: dict[str, tuple[str, str]] = {}
    room: dict[str, str] = {}
    atoms = _ATOM.findall(init)
    for relation, x, y in atoms:
        if relation == "inroom":
            room[x] = y
        else:
            on[x] = (relation, y)

    def room_of(name: str, depth: int = 0) -> str:
        if name in room or depth > 20:
            return room.get(name, "")
        return room_of(on[name][1], depth + 1) if name in on else ""

    return [(synset(x), rel, synset(y), room_of(y)) for x, (rel, y) in on.items()]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sdist", type=Path, help="bddl-3.6.0.tar.gz")
    parser.add_argument("--out-dir", type=Path, default=OUT_DIR)
    args = parser.parse_args(argv)
    counts: Counter[tuple[str, str, str, str]] = Counter()
    files = 0
    with tarfile.open(args.sdist) as tar:
        licence = None
        for member in sorted(tar.getmembers(), key=lambda m: m.name):
            parts = member.name.split("/")
            if len(parts) == 2 and parts[1] == "LICENSE":
                licence = tar.extractfile(member).read()  # type: ignore[union-attr]
            if member.name.endswith("/problem0.bddl") and "/activity_definitions/" in member.name:
                text = tar.extractfile(member).read().decode("utf-8")  # type: ignore[union-attr]
                counts.update(placements(text))
                files += 1
    args.out_dir.mkdir(parents=True, exist_ok=True)
    with open(args.out_dir / "placements.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["object_synset", "relation", "support_synset", "room", "count"])
        for key in sorted(counts):
            writer.writerow([*key, counts[key]])
    if licence is not None:
        (args.out_dir / "LICENSE").write_bytes(licence)
    print(f"{files} problem0.bddl files, {sum(counts.values())} placements, {len(counts)} rows "
          f"-> {args.out_dir / 'placements.csv'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
