"""ProcTHOR placement statistics as a corpus: structured counts -> relation counts.

Input: the two ProcTHOR database files (Allen Institute for AI, Apache-2.0; bundled in
``knowledge/corpus/procthor``) and the class mapping ``knowledge/procthor_classes.yaml``:

``receptacles.json``
    ``{receptacle type: {object type: {"count": n, ...}}}``: how many times each object type
    stands on or in a receptacle of that type in the hand-built AI2-THOR rooms.
``placement-annotations.json``
    ``{"instances": {type: n}, "inKitchens": {type: 0|1|2}, "inLivingRooms": ..., ...}``: how many
    instances of a type exist and how well it belongs in each room type (0 never, 2 usually;
    ``null`` = not annotated, skipped).

Output: :class:`PlacementRecord` s (reader) and :class:`~.relation_counts.MinedCounts`
(:func:`mine_placements`): ``n`` placements of object o on receptacle r add ``n`` matches
"o On r" (or "o In r", by the receptacle type, see the mapping) and ``n`` to the denominator
#"on r" (#"in r"); a room score ``s`` adds ``instances * s / 2`` matches "o In room". The inverse
relations (Support, Contain) follow from the counts as for every corpus. AI2-THOR types without a
vocabulary class are counted in ``MinedCounts.unmapped`` (reported by ``slim-fg kb build``).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any, Literal

import yaml

from slim_fg.errors import CorpusError
from slim_fg.knowledge_base.relation_counts import P_IN, P_ON, MinedCounts
from slim_fg.paths import knowledge_dir
from slim_fg.vocabulary import Vocabulary

PlacementKind = Literal["On", "In", "room"]
#: Receptacle relations a mapping may name.
RECEPTACLE_RELATIONS: tuple[str, ...] = ("On", "In")
#: The room-score keys of placement-annotations.json.
ROOM_KEYS: tuple[str, ...] = ("inKitchens", "inLivingRooms", "inBedrooms", "inBathrooms")
#: Largest room score (0 never, 1 sometimes, 2 usually); a score s counts as s / MAX of the
#: type's instances placed in that room type.
MAX_ROOM_SCORE = 2.0

_RECEPTACLES_HEAD = re.compile(r'^\{\s*"[^"]+"\s*:\s*\{\s*"[^"]+"\s*:\s*(\{\s*"count"|[0-9])')
_ANNOTATIONS_HEAD = re.compile(r'^\{\s*"(instances|in(Kitchens|LivingRooms|Bedrooms|Bathrooms))"\s*:')


def default_mapping_path() -> Path:
    """The bundled AI2-THOR -> vocabulary mapping (``knowledge/procthor_classes.yaml``)."""
    return knowledge_dir() / "procthor_classes.yaml"


def looks_like_procthor(head: str) -> bool:
    """True if the start of a JSON file is a ProcTHOR receptacles or annotations file."""
    text = head.lstrip("\ufeff \t\r\n")
    return bool(_RECEPTACLES_HEAD.match(text) or _ANNOTATIONS_HEAD.match(text))


@dataclass(frozen=True)
class PlacementRecord:
    """One ProcTHOR statistic.

    Attributes
    ----------
    kind : ``"On"`` / ``"In"`` (object on / in a receptacle type) or ``"room"``.
    obj : AI2-THOR object type (``"Cup"``).
    place : receptacle type (``"CounterTop"``) or room-score key (``"inKitchens"``).
    count : placements (receptacles) or ``instances * score / 2`` (rooms), >= 0.
    """

    kind: PlacementKind
    obj: str
    place: str
    count: float


@dataclass(frozen=True)
class ProcthorMapping:
    """AI2-THOR names -> vocabulary (see ``knowledge/procthor_classes.yaml``).

    Attributes
    ----------
    classes : type -> canonical class, or ``None`` for a type with no vocabulary class.
    receptacles : receptacle type -> ``"On"`` or ``"In"``.
    rooms : room-score key -> room class.
    source : the mapping file (for messages).
    """

    classes: Mapping[str, str | None]
    receptacles: Mapping[str, str]
    rooms: Mapping[str, str]
    source: str


def _mapping_error(source: str, key: str, message: str) -> CorpusError:
    return CorpusError(f"{source}:{key}: {message}")


@cache
def _load_mapping(path: str) -> ProcthorMapping:
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise CorpusError(f"{path}: cannot read the ProcTHOR class mapping ({exc})") from exc
    if not isinstance(data, dict):
        raise CorpusError(f"{path}: expected a mapping with classes, receptacles and rooms")
    tables: dict[str, dict[str, Any]] = {}
    for key in ("classes", "receptacles", "rooms"):
        table = data.get(key)
        if not isinstance(table, dict):
            raise _mapping_error(path, key, f"expected a table, got {type(table).__name__}")
        tables[key] = table
    for name, cls in tables["classes"].items():
        if cls is not None and not isinstance(cls, str):
            raise _mapping_error(path, f"classes.{name}", f"expected a class name or null, got {cls!r}")
    for name, rel in tables["receptacles"].items():
        if rel not in RECEPTACLE_RELATIONS:
            raise _mapping_error(
                path, f"receptacles.{name}", f"unknown receptacle relation {rel!r} (expected On or In)"
            )
    for name, room in tables["rooms"].items():
        if name not in ROOM_KEYS or not isinstance(room, str):
            raise _mapping_error(
                path, f"rooms.{name}", f"expected one of {', '.join(ROOM_KEYS)} -> a room class"
            )
    return ProcthorMapping(tables["classes"], tables["receptacles"], tables["rooms"], path)


def load_procthor_mapping(path: str | Path | None = None) -> ProcthorMapping:
    """Read and check a mapping file (default: the bundled one); cached per path.

    Raises
    ------
    CorpusError
        If the file is unreadable, or a table or entry is malformed (names file and key).
    """
    return _load_mapping(str(Path(path) if path is not None else default_mapping_path()))


#: Largest count or weight one record may carry, in every corpus format (query counts,
#: ConceptNet weights, ProcTHOR counts): far above any real corpus, far below where sums
#: overflow to inf.
MAX_COUNT = 1e12


def _count(value: Any, where: str, *, maximum: float = MAX_COUNT) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or value > maximum:
        raise CorpusError(
            f"{where}: expected a non-negative number in [0, {maximum:g}], got {value!r:.60}"
        )
    return float(value)


def read_placements(path: Path, data: Any, mapping: ProcthorMapping) -> list[PlacementRecord]:
    """Check one parsed ProcTHOR file and return its records, in file order.

    Raises
    ------
    CorpusError
        ``FILE:KEY: reason`` for a wrong structure, a negative / non-numeric count or score, or a
        receptacle type with no known relation (On / In) in the mapping.
    """
    if not isinstance(data, dict) or not data:
        raise CorpusError(f"{path}: expected a ProcTHOR JSON object, got {type(data).__name__}")
    if "instances" in data:
        return _annotation_records(path, data)
    records = []
    for receptacle, objects in data.items():
        if not isinstance(objects, dict):
            raise CorpusError(
                f"{path}:{receptacle}: expected an object of object types, got {type(objects).__name__}"
            )
        relation = mapping.receptacles.get(receptacle)
        if relation is None:
            raise CorpusError(
                f"{path}:{receptacle}: unknown receptacle relation (add '{receptacle}: On' or "
                f"'{receptacle}: In' under receptacles in {mapping.source})"
            )
        for obj, entry in objects.items():
            where = f"{path}:{receptacle}.{obj}"
            value = entry.get("count") if isinstance(entry, dict) else entry
            if isinstance(entry, dict):
                where += ".count"
            records.append(PlacementRecord(relation, obj, receptacle, _count(value, where)))  # type: ignore[arg-type]
    return records


def _annotation_records(path: Path, data: dict[str, Any]) -> list[PlacementRecord]:
    instances = data["instances"]
    if not isinstance(instances, dict):
        raise CorpusError(f"{path}:instances: expected an object of type counts")
    n_inst = {t: _count(n, f"{path}:instances.{t}") for t, n in instances.items()}
    records = []
    for key in ROOM_KEYS:
        scores = data.get(key)
        if not isinstance(scores, dict):
            raise CorpusError(f"{path}:{key}: expected an object of room scores, got {type(scores).__name__}")
        for obj, score in scores.items():
            if score is None:
                continue  # not annotated (structures such as Doorframe, Window)
            s = _count(score, f"{path}:{key}.{obj}", maximum=MAX_ROOM_SCORE)
            if obj not in n_inst:
                raise CorpusError(f"{path}:{key}.{obj}: type missing from 'instances'")
            if s > 0:
                records.append(PlacementRecord("room", obj, key, n_inst[obj] * s / MAX_ROOM_SCORE))
    return records


def mine_placements(
    vocabulary: Vocabulary, mapping: ProcthorMapping, records: Iterable[PlacementRecord]
) -> MinedCounts:
    """Relation counts of ProcTHOR records (see the module docstring); unmapped types counted.

    ``unmapped[type]`` is the total count of the records a type without a vocabulary class took
    part in (as object or receptacle).

    Raises
    ------
    CorpusError
        If the mapping names a class that is not in ``vocabulary`` (names mapping file and key).
    """
    index = {name: i for i, name in enumerate(vocabulary.names)}

    def resolve(table: str, name: str, cls: str | None) -> int | None:
        if cls is None:
            return None
        if cls not in index:
            raise _mapping_error(mapping.source, f"{table}.{name}", f"{cls!r} is not a vocabulary class")
        return index[cls]

    counts = MinedCounts()
    n = 0
    for rec in records:
        n += 1
        x = resolve("classes", rec.obj, mapping.classes.get(rec.obj))
        if rec.kind == "room":
            y = resolve("rooms", rec.place, mapping.rooms.get(rec.place))
            pattern = P_IN
        else:
            y = resolve("classes", rec.place, mapping.classes.get(rec.place))
            pattern = P_ON if rec.kind == "On" else P_IN
        if x is None:
            counts.unmapped[rec.obj] += rec.count  # type: ignore[assignment]
        if y is None and rec.kind != "room":
            counts.unmapped[rec.place] += rec.count  # type: ignore[assignment]
        if x is None or y is None or x == y or rec.count == 0:
            continue
        counts.matches[(pattern, x, y)] += rec.count  # type: ignore[assignment]
        counts.denominators[(pattern, y)] += rec.count  # type: ignore[assignment]
    counts.captions = n
    return counts


def parse_procthor_file(path: Path, raw: bytes, mapping: ProcthorMapping) -> list[PlacementRecord]:
    """Decode, parse and check one ProcTHOR file (see :func:`read_placements`)."""
    try:
        data = json.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError as exc:
        raise CorpusError(f"{path}: not valid UTF-8 (byte {exc.start})") from exc
    except json.JSONDecodeError as exc:
        raise CorpusError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg}, column {exc.colno})") from exc
    return read_placements(path, data, mapping)


__all__ = [
    "MAX_ROOM_SCORE",
    "PlacementRecord",
    "ProcthorMapping",
    "default_mapping_path",
    "load_procthor_mapping",
    "looks_like_procthor",
    "mine_placements",
    "parse_procthor_file",
    "read_placements",
]
