"""The class vocabulary: canonical names, categories, size classes and the phrases naming them.

Input: ``knowledge/vocabulary.yaml`` (or another file with the same schema). Output: a
:class:`Vocabulary` that resolves any phrase ("couch", "coffee_maker", "Living Room") to a canonical
class name and knows each class's category, size class and typical size.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any, Literal

import yaml

from slim_fg.errors import VocabularyError
from slim_fg.paths import default_vocabulary_path

Category = Literal["object", "room"]
SizeClass = Literal["small", "mid", "large"]
CATEGORIES: tuple[str, ...] = ("object", "room")
SIZE_CLASSES: tuple[str, ...] = ("small", "mid", "large")
VOCABULARY_SCHEMA_VERSION = 1

_SPACES = re.compile(r"[\s_\-]+")


def normalize_phrase(text: str) -> str:
    """Lower-case ``text`` and collapse spaces, underscores and hyphens to single spaces."""
    return _SPACES.sub(" ", text.strip().lower())


@dataclass(frozen=True)
class ClassInfo:
    """One vocabulary class.

    Attributes
    ----------
    name : canonical name, e.g. ``"coffee machine"``.
    category : ``"object"`` or ``"room"``.
    size_class : ``"small"``, ``"mid"`` or ``"large"``.
    size_m : typical size (x, y, z) [m].
    movable : whether people usually carry it around.
    phrases : every phrase naming the class, normalised, the canonical name included.
    """

    name: str
    category: Category
    size_class: SizeClass
    size_m: tuple[float, float, float]
    movable: bool
    phrases: tuple[str, ...]

    @property
    def is_room(self) -> bool:
        return self.category == "room"


@dataclass(frozen=True)
class Vocabulary:
    """All classes, indexed by canonical name and by phrase."""

    classes: tuple[ClassInfo, ...]
    source: str = "<memory>"
    sha256: str = ""
    _by_name: dict[str, ClassInfo] = field(init=False, repr=False, compare=False)
    _by_phrase: dict[str, str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_name: dict[str, ClassInfo] = {}
        by_phrase: dict[str, str] = {}
        for info in self.classes:
            if info.name in by_name:
                raise VocabularyError(f"{self.source}: class {info.name!r} is listed twice")
            by_name[info.name] = info
        for info in self.classes:
            for phrase in (info.name, *info.phrases):
                owner = by_phrase.get(phrase)
                if owner is not None and owner != info.name:
                    raise VocabularyError(
                        f"{self.source}: phrase {phrase!r} names both {owner!r} and {info.name!r}"
                    )
                by_phrase[phrase] = info.name
        # Canonical names always win over another class's phrase with the same spelling.
        for name in by_name:
            by_phrase[name] = name
        object.__setattr__(self, "_by_name", by_name)
        object.__setattr__(self, "_by_phrase", by_phrase)
        if not self.sha256:
            digest = hashlib.sha256(
                json.dumps([_class_to_dict(c) for c in self.classes], sort_keys=True).encode()
            ).hexdigest()
            object.__setattr__(self, "sha256", digest)

    # ----------------------------------------------------------------- lookup
    def __iter__(self) -> Iterator[ClassInfo]:
        return iter(self.classes)

    def __len__(self) -> int:
        return len(self.classes)

    def __contains__(self, phrase: object) -> bool:
        return isinstance(phrase, str) and normalize_phrase(phrase) in self._by_phrase

    @property
    def names(self) -> tuple[str, ...]:
        """Canonical names in file order."""
        return tuple(c.name for c in self.classes)

    def phrase_map(self) -> dict[str, str]:
        """Every normalised phrase -> canonical name."""
        return dict(self._by_phrase)

    def canonical(self, phrase: str) -> str:
        """Canonical name for any phrase of the vocabulary (case, ``_`` and ``-`` are ignored).

        Raises
        ------
        VocabularyError
            If no class is named by ``phrase``; the message names the closest ones.
        """
        key = normalize_phrase(phrase)
        name = self._by_phrase.get(key)
        if name is None:
            if key.endswith("s") and key[:-1] in self._by_phrase:
                return self._by_phrase[key[:-1]]
            raise VocabularyError(self._unknown_message(phrase, key))
        return name

    def _unknown_message(self, phrase: str, key: str) -> str:
        """``unknown class 'cupp'; did you mean 'cup'?``: the closest names (difflib), not all."""
        import difflib

        close = difflib.get_close_matches(key, list(self._by_phrase), n=6, cutoff=0.75)
        names = list(dict.fromkeys(self._by_phrase[c] for c in close))[:3]
        hint = f"; did you mean {' or '.join(repr(n) for n in names)}?" if names else ""
        return (
            f"unknown class {phrase!r}{hint} ({len(self._by_name)} known classes, "
            f"listed in {self.source})"
        )

    def get(self, phrase: str) -> ClassInfo:
        """The :class:`ClassInfo` of the class that ``phrase`` names."""
        return self._by_name[self.canonical(phrase)]

    def objects(self) -> tuple[ClassInfo, ...]:
        return tuple(c for c in self.classes if c.category == "object")

    def rooms(self) -> tuple[ClassInfo, ...]:
        return tuple(c for c in self.classes if c.category == "room")

    def subset(self, names: Iterable[str]) -> Vocabulary:
        """A vocabulary holding only the named classes (in the given order)."""
        return Vocabulary(tuple(self.get(n) for n in names), source=self.source)


def _class_to_dict(info: ClassInfo) -> dict[str, Any]:
    return {
        "name": info.name,
        "category": info.category,
        "size_class": info.size_class,
        "size_m": list(info.size_m),
        "movable": info.movable,
        "phrases": list(info.phrases),
    }


def _parse_class(entry: Any, where: str) -> ClassInfo:
    if not isinstance(entry, dict):
        raise VocabularyError(f"{where}: expected a mapping, got {type(entry).__name__}")
    missing = [k for k in ("name", "category", "size_class", "size_m") if k not in entry]
    if missing:
        raise VocabularyError(f"{where}: missing field(s) {', '.join(missing)}")
    name = entry["name"]
    if not isinstance(name, str) or not normalize_phrase(name):
        raise VocabularyError(f"{where}.name: expected a non-empty string, got {name!r}")
    name = normalize_phrase(name)
    category = entry["category"]
    if category not in CATEGORIES:
        raise VocabularyError(f"{where}.category: expected one of {CATEGORIES}, got {category!r}")
    size_class = entry["size_class"]
    if size_class not in SIZE_CLASSES:
        raise VocabularyError(
            f"{where}.size_class: expected one of {SIZE_CLASSES}, got {size_class!r}"
        )
    size = entry["size_m"]
    if (
        not isinstance(size, list | tuple)
        or len(size) != 3
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in size)
        or not all(0 < float(v) < 100 for v in size)
    ):
        raise VocabularyError(
            f"{where}.size_m: expected three positive sizes in metres, got {size!r}"
        )
    movable = entry.get("movable", False)
    if not isinstance(movable, bool):
        raise VocabularyError(f"{where}.movable: expected true or false, got {movable!r}")
    phrases_raw = entry.get("phrases", [])
    if not isinstance(phrases_raw, list) or not all(isinstance(p, str) for p in phrases_raw):
        raise VocabularyError(f"{where}.phrases: expected a list of strings, got {phrases_raw!r}")
    phrases = tuple(dict.fromkeys([name, *(normalize_phrase(p) for p in phrases_raw if p.strip())]))
    return ClassInfo(
        name=name,
        category=category,
        size_class=size_class,
        size_m=(float(size[0]), float(size[1]), float(size[2])),
        movable=movable,
        phrases=phrases,
    )


def load_vocabulary(path: str | Path | None = None) -> Vocabulary:
    """Read a vocabulary YAML file (default: the bundled ``knowledge/vocabulary.yaml``).

    Raises
    ------
    VocabularyError
        If the file is missing, not YAML, or a class entry is malformed; the message names the
        file and the offending entry.
    """
    vocab_path = Path(path) if path is not None else default_vocabulary_path()
    return _load_vocabulary_cached(str(vocab_path.resolve()))


@cache
def _load_vocabulary_cached(path: str) -> Vocabulary:
    try:
        raw_bytes = Path(path).read_bytes()
    except OSError as exc:
        raise VocabularyError(f"{path}: cannot read vocabulary ({exc.strerror})") from exc
    try:
        data = yaml.safe_load(raw_bytes.decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise VocabularyError(f"{path}: not a valid YAML vocabulary file ({exc})") from exc
    if not isinstance(data, dict) or not isinstance(data.get("classes"), list):
        raise VocabularyError(f"{path}: expected a mapping with a 'classes' list")
    version = data.get("schema_version", VOCABULARY_SCHEMA_VERSION)
    if version != VOCABULARY_SCHEMA_VERSION:
        raise VocabularyError(
            f"{path}: schema_version {version!r} is not supported (expected {VOCABULARY_SCHEMA_VERSION})"
        )
    if not data["classes"]:
        raise VocabularyError(f"{path}: 'classes' is empty")
    classes = tuple(
        _parse_class(entry, f"{path}: classes[{i}]") for i, entry in enumerate(data["classes"])
    )
    return Vocabulary(classes, source=path, sha256=hashlib.sha256(raw_bytes).hexdigest())
