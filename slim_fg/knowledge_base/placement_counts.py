"""Placements counted in homes as a corpus: AI2-THOR scenes, BEHAVIOR-1K activities, scene files.

Input, one file at a time (each read whole; all are small):

``ithor`` (source ``ithor``)
    AI2-THOR's hand-built scenes, ``placements.csv``: ``group,scene,object,support,all_parents,room``,
    one row per object resting on a receptacle (AI2-THOR type names; ``room`` empty in the
    RoboTHOR apartments). Types map through ``knowledge/procthor_classes.yaml`` (the same
    AI2-THOR names as ProcTHOR's tables, receptacle relation On / In included), rooms through
    ``knowledge/ithor_classes.yaml``.
``bddl`` (source ``bddl``)
    Counts derived from BEHAVIOR-1K's activity definitions (``tools/make_bddl_counts.py``):
    ``object_synset,relation,support_synset,room,count`` (``ontop`` / ``inside``), mapped through
    ``knowledge/bddl_classes.yaml``.
``home-counts`` (source ``homes``)
    Counts from scene files, vocabulary classes already: ``object,relation,support,room,count``
    (relation ``On`` / ``In``; a row with an empty support says only that an object stands in a
    room, e.g. a landmark). ``tools/make_home_counts.py`` writes it from scene files.
``scene`` (source ``homes``)
    A scene file itself (``.yaml``): every own placement of a target, every small object
    (``small_objects``) and every small landmark on a support, with the room of its position;
    and every landmark once "In" its room.

Output: :class:`CountRecord` s and :class:`~.relation_counts.MinedCounts` (:func:`mine_counts`):
``n`` placements of o on / in s in a room of class r add ``n`` matches "o On s" (or In) and
``n`` to #"on s"; ``n`` matches "o In r" and ``n`` to #"in r"; and ``n`` to the conditional
table ``room_support_plausible[o, r, s]`` (the placement counts given the room; ``judged`` is
filled in by the build as the room's total, so plausible / judged = the share on s). Names
without a vocabulary class are counted in ``MinedCounts.unmapped`` (``object:Statue``,
``support:floor.n.01``, ``room:garage``), listed by ``slim-fg -v kb build``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from slim_fg.errors import CorpusError
from slim_fg.knowledge_base.relation_counts import P_IN, P_ON, MinedCounts
from slim_fg.paths import knowledge_dir
from slim_fg.vocabulary import Vocabulary

#: Header of each CSV format.
HEADERS: dict[str, tuple[str, ...]] = {
    "ithor": ("group", "scene", "object", "support", "all_parents", "room"),
    "bddl": ("object_synset", "relation", "support_synset", "room", "count"),
    "home-counts": ("object", "relation", "support", "room", "count"),
}
#: Formats of this module and their sources.
COUNT_FORMAT_SOURCE: dict[str, str] = {"ithor": "ithor", "bddl": "bddl", "home-counts": "homes", "scene": "homes"}
#: Sources whose conditional table holds placement counts (not votes).
COUNT_SOURCES: tuple[str, ...] = ("bddl", "homes", "ithor")
#: Support classes a scene's object stands *in* (the others: on).
IN_SUPPORTS: frozenset[str] = frozenset(
    {"fridge", "cabinet", "sink", "microwave", "oven", "dishwasher", "bathtub", "washing machine"}
)
_RELATIONS = {"On": "On", "In": "In", "ontop": "On", "inside": "In"}


@dataclass(frozen=True)
class CountRecord:
    """``count`` placements of ``obj`` on / in ``support`` (``relation``) in room ``room``.

    Names are the source's own (mapped when mined); ``support`` or ``room`` may be empty.
    """

    obj: str
    relation: str
    support: str
    room: str
    count: float


def looks_like_counts(first_line: str) -> str | None:
    """The format whose header ``first_line`` is, else None."""
    fields = tuple(f.strip() for f in next(csv.reader([first_line.lstrip("\ufeff")]), []))
    for fmt, header in HEADERS.items():
        if fields == header:
            return fmt
    return None


@dataclass(frozen=True)
class CountMapping:
    """Source names -> vocabulary classes (``None``: no class) and receptacle relations."""

    classes: dict[str, str | None]
    rooms: dict[str, str | None]
    receptacles: dict[str, str]
    source: str


def _table(data: Any, key: str, path: str) -> dict[str, Any]:
    table = data.get(key) if isinstance(data, dict) else None
    if not isinstance(table, dict):
        raise CorpusError(f"{path}:{key}: expected a table")
    for name, value in table.items():
        if value is not None and not isinstance(value, str):
            raise CorpusError(f"{path}:{key}.{name}: expected a class name or null, got {value!r}")
    return table


@cache
def load_count_mapping(fmt: str) -> CountMapping:
    """The bundled mapping of a count format (identity for ``home-counts`` / ``scene``).

    Raises
    ------
    CorpusError
        If a mapping file is unreadable or malformed (names file and key).
    """
    if fmt in ("home-counts", "scene"):
        return CountMapping({}, {}, {}, "")
    name = "ithor_classes.yaml" if fmt == "ithor" else "bddl_classes.yaml"
    path = knowledge_dir() / name
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise CorpusError(f"{path}: cannot read the class mapping ({exc})") from exc
    rooms = _table(data, "rooms", str(path))
    if fmt == "ithor":
        from slim_fg.knowledge_base.procthor import load_procthor_mapping

        thor = load_procthor_mapping()
        return CountMapping(dict(thor.classes), rooms, dict(thor.receptacles), str(path))
    return CountMapping(_table(data, "classes", str(path)), rooms, {}, str(path))


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 <= value <= 1e12):
        raise CorpusError(f"{where}: expected a count >= 0, got {text!r:.40}")
    return value


def read_counts(path: Path, fmt: str, lines: Iterable[tuple[int, str]]) -> list[CountRecord]:
    """Check one CSV count file (``ithor``, ``bddl``, ``home-counts``) and return its records.

    Raises
    ------
    CorpusError
        ``FILE:LINE: reason`` for a wrong header, field count, relation or count.
    """
    header = HEADERS[fmt]
    records: list[CountRecord] = []
    it = iter(lines)
    first = next(it, None)
    if first is None or looks_like_counts(first[1]) != fmt:
        raise CorpusError(f"{path}:1: expected the header {','.join(header)}")
    for lineno, line in it:
        if not line.strip():
            continue
        fields = next(csv.reader([line]))
        if len(fields) != len(header):
            raise CorpusError(f"{path}:{lineno}: expected {len(header)} fields, got {len(fields)}")
        row = dict(zip(header, (f.strip() for f in fields)))
        if fmt == "ithor":
            records.append(CountRecord(row["object"], "", row["support"], row["room"], 1.0))
            continue
        relation = _RELATIONS.get(row["relation"])
        if relation is None:
            raise CorpusError(f"{path}:{lineno}: unknown relation {row['relation']!r} (On, In, ontop, inside)")
        obj = row["object"] if fmt == "home-counts" else row["object_synset"]
        support = row["support"] if fmt == "home-counts" else row["support_synset"]
        if not obj:
            raise CorpusError(f"{path}:{lineno}: empty object")
        records.append(CountRecord(obj, relation, support, row["room"], _number(row["count"], f"{path}:{lineno}")))
    if not records:
        raise CorpusError(f"{path}: empty corpus: no placement counts found")
    return records


def scene_records(path: Path) -> list[CountRecord]:
    """The :class:`CountRecord` s of one scene file (see the module docstring)."""
    from slim_fg.errors import SceneError
    from slim_fg.scene.scene_file import load_scene

    try:
        scene = load_scene(path)
    except SceneError as exc:
        raise CorpusError(str(exc)) from exc
    return home_records(scene)


def home_records(scene: Any) -> list[CountRecord]:
    """Placements of a :class:`~slim_fg.scene.model.Scene` (targets' own placements, small
    objects, small landmarks on a support) and each landmark's room, as records."""
    from slim_fg.vocabulary import load_vocabulary

    vocab = load_vocabulary()
    by_id = {o.id: o.class_name for o in scene.objects}
    where: list[tuple[str, Any, str | None]] = []  # (class, position, support id)
    placed: set[str] = set()  # small landmarks counted as placements (their room once, there)
    for obj in scene.objects:
        if obj.is_target:
            where += [(obj.class_name, p.center, p.support) for p in obj.placements if not p.added]
        elif obj.support is not None and vocab.get(obj.class_name).size_class == "small":
            where.append((obj.class_name, obj.box.center, obj.support))
            placed.add(obj.id)
    for small in getattr(scene, "small_objects", ()) or ():
        where.append((small.class_name, small.position, small.support))
    landmarks = [o for o in scene.objects if not o.is_target and o.id not in placed]
    points = [w[1] for w in where] + [o.box.center for o in landmarks]
    rooms = scene.room_at(np.array(points)[:, :2]) if points and scene.rooms else np.full(len(points), -1)
    room_of = [scene.rooms[int(k)].class_name if k >= 0 else "" for k in rooms]
    records = []
    for (cls, _, support), room in zip(where, room_of):
        support_class = by_id.get(support or "", "")
        relation = "In" if support_class in IN_SUPPORTS else "On"
        records.append(CountRecord(cls, relation, support_class, room, 1.0))
    for obj, room in zip(landmarks, room_of[len(where):]):
        if room:
            records.append(CountRecord(obj.class_name, "In", "", room, 1.0))
    return records


def mine_counts(vocabulary: Vocabulary, fmt: str, records: Iterable[CountRecord]) -> MinedCounts:
    """Relation counts and the conditional table of count records (see the module docstring).

    Raises
    ------
    CorpusError
        If a mapping names a class that is not in ``vocabulary``, or an iTHOR receptacle type
        has no relation (On / In) in ``knowledge/procthor_classes.yaml``.
    """
    mapping = load_count_mapping(fmt)
    index = {name: i for i, name in enumerate(vocabulary.names)}
    identity = fmt in ("home-counts", "scene")

    def resolve(table: dict[str, str | None], kind: str, name: str, counts: MinedCounts, n: float) -> int | None:
        if not name:
            return None
        cls = name if identity else table.get(name)
        if cls is None or (identity and cls not in index):
            counts.unmapped[f"{kind}:{name}"] += n  # type: ignore[assignment]
            return None
        if cls not in index:
            raise CorpusError(f"{mapping.source}: {name}: {cls!r} is not a vocabulary class")
        return index[cls]

    counts = MinedCounts()
    for rec in records:
        counts.captions += 1
        if rec.count == 0:
            continue
        o = resolve(mapping.classes, "object", rec.obj, counts, rec.count)
        s = resolve(mapping.classes, "support", rec.support, counts, rec.count)
        r = resolve(mapping.rooms, "room", rec.room, counts, rec.count)
        if r is not None and not vocabulary.classes[r].is_room:
            raise CorpusError(f"{mapping.source or fmt}: room {rec.room!r} maps to {vocabulary.names[r]!r}, not a room")
        if o is None or o == s:
            continue
        if s is not None:
            relation = rec.relation or mapping.receptacles.get(rec.support)
            if relation is None:
                raise CorpusError(f"knowledge/procthor_classes.yaml: receptacles.{rec.support}: no relation (On or In)")
            pattern = P_ON if relation == "On" else P_IN
            counts.matches[(pattern, o, s)] += rec.count  # type: ignore[assignment]
            counts.denominators[(pattern, s)] += rec.count  # type: ignore[assignment]
            if r is not None:
                counts.room_support_plausible[(o, r, s)] += rec.count  # type: ignore[assignment]
        if r is not None:
            counts.matches[(P_IN, o, r)] += rec.count  # type: ignore[assignment]
            counts.denominators[(P_IN, r)] += rec.count  # type: ignore[assignment]
    return counts


def write_home_counts(records: Iterable[CountRecord], path: Path) -> int:
    """Write records summed by (object, relation, support, room) as a ``home-counts`` CSV
    (sorted; atomically). Returns the number of rows."""
    from collections import Counter

    from slim_fg.io_utils import atomic_write

    total: Counter[tuple[str, str, str, str]] = Counter()
    for rec in records:
        total[(rec.obj, rec.relation if rec.support else "In", rec.support, rec.room)] += rec.count  # type: ignore[assignment]
    with atomic_write(path, "w") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(HEADERS["home-counts"])
        for key in sorted(total):
            n = total[key]
            writer.writerow([*key, int(n) if float(n).is_integer() else n])
    return len(total)


def iter_scene_records(paths: Iterable[Path]) -> Iterator[CountRecord]:
    """The records of several scene files, in order."""
    for path in paths:
        yield from scene_records(path)


__all__ = [
    "COUNT_FORMAT_SOURCE",
    "COUNT_SOURCES",
    "HEADERS",
    "CountMapping",
    "CountRecord",
    "home_records",
    "iter_scene_records",
    "load_count_mapping",
    "looks_like_counts",
    "mine_counts",
    "read_counts",
    "scene_records",
    "write_home_counts",
]
