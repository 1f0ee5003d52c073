"""The sweep configuration: names, seeds, what one episode is and what a sweep runs.

:class:`BenchmarkConfig` is what a sweep runs (scenes, targets, methods, trials, seed, executor);
:class:`EpisodeSpec` one of its episodes. :mod:`slim_fg.benchmark.identity` says which of these
settings shape an episode (and so must not change within one sweep folder). Every other module of
the benchmark package imports from here; this module imports none of them.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.errors import SlimError
from slim_fg.search.methods import METHOD_NAMES as SEARCH_METHOD_NAMES
from slim_fg.search.methods import METHODS as SEARCH_METHODS

#: Method names, in the column order of the paper's Table I (defined by the search).
METHODS: tuple[str, ...] = SEARCH_METHOD_NAMES

#: Display names of :data:`METHODS` as the paper writes them.
METHOD_LABELS: Mapping[str, str] = {name: SEARCH_METHODS[name].label for name in METHODS}

#: The paper's three targets (canonical vocabulary names).
DEFAULT_TARGETS: tuple[str, ...] = ("cup", "laptop", "coffee machine")

EXECUTORS: tuple[str, ...] = ("process", "dask")

#: Which placements trials run (``--placements``): ``own``, the home's own (scene file
#: ``origin`` graph or authored); ``all``, also those ``slim-fg scene import --add-placements``
#: added (``origin: added``), in episodes and table rows of their own (:data:`ADDED_SUFFIX`).
PLACEMENT_SETS: tuple[str, ...] = ("own", "all")

#: Appended to a target's name for the episodes, records and table rows of its added placements.
ADDED_SUFFIX = " (added)"

#: ``run_episode(scene_path, target, method, seed, placement, kb_path) -> dict``.
EpisodeFn = Callable[[str, str, str, int, int, "str | None"], Mapping[str, Any]]
#: ``placements(scene_path, target)``: the placement indices trials cycle through, or their
#: number ``n`` (meaning ``0 .. n-1``); raises :class:`MissingTargetError` if the home has no
#: target of that class.
PlacementsFn = Callable[[str, str], "int | Sequence[int]"]
#: ``targets(scene_path)``: the target classes a home holds (canonical names, in table order).
TargetsFn = Callable[[str], Sequence[str]]


class BenchmarkError(SlimError, ValueError):
    """A benchmark configuration, episode result or episodes file is invalid."""


class MissingTargetError(BenchmarkError):
    """A home has no target of the class asked for (the plan skips that (home, target) pair)."""


# --- names -------------------------------------------------------------------------------------


def parse_methods(text: str | Sequence[str]) -> tuple[str, ...]:
    """Method names from ``"all"`` or a comma list (case-insensitive, ``_`` read as ``-``).

    Returns the names in the order given, duplicates removed; raises :class:`BenchmarkError`
    listing the valid names for an unknown one.
    """
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [item.strip().lower().replace("_", "-") for item in items if item.strip()]
    if names == ["all"]:
        return METHODS
    if not names:
        raise BenchmarkError(f"no methods given; use 'all' or a comma list of {', '.join(METHODS)}")
    unknown = [n for n in names if n not in METHODS]
    if unknown:
        raise BenchmarkError(
            f"unknown method(s) {', '.join(map(repr, unknown))}; valid: all, {', '.join(METHODS)}"
        )
    return tuple(dict.fromkeys(names))


def parse_targets(text: str | Sequence[str], vocabulary_path: str | None = None) -> tuple[str, ...]:
    """Canonical target class names from a comma list (spaces, underscores, synonyms accepted).

    Raises :class:`slim_fg.errors.VocabularyError` for a name the vocabulary does not know and
    :class:`BenchmarkError` for a room class (only objects can be searched for).
    """
    from slim_fg.vocabulary import load_vocabulary

    vocab = load_vocabulary(vocabulary_path)
    items = text.split(",") if isinstance(text, str) else list(text)
    names = []
    for item in items:
        if not item.strip():
            continue
        name = vocab.canonical(item.strip())
        if vocab.get(name).category != "object":
            raise BenchmarkError(f"target {item.strip()!r} is a room class, not an object")
        names.append(name)
    if not names:
        raise BenchmarkError("no targets given")
    return tuple(dict.fromkeys(names))


def slug(text: str) -> str:
    """``text`` as a file-name-safe token: lower case, runs of other characters -> ``_``."""
    return re.sub(r"[^a-z0-9.-]+", "_", text.lower()).strip("_") or "_"


def scene_label(scene_path: str) -> str:
    """Short scene name used in keys and tables: the file name without its suffixes."""
    name = Path(scene_path).name
    for suffix in (".gz", ".yaml", ".yml", ".json"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
    return slug(name)


def row_target(target: str, added: bool) -> str:
    """The name of a target's row: ``target``, or ``target`` + :data:`ADDED_SUFFIX` for the
    episodes on its added placements."""
    return target + ADDED_SUFFIX if added else target


def episode_key(scene: str, target: str, method: str, trial: int) -> str:
    """Key of one episode, unique in a sweep: ``scene__target__method__tNNN``."""
    return f"{slug(scene)}__{slug(target)}__{method}__t{trial:03d}"


def _text_word(text: str) -> int:
    """A stable 64-bit integer of ``text`` (sha256), for seed entropy (``hash`` is salted)."""
    return int.from_bytes(hashlib.sha256(text.encode("utf-8")).digest()[:8], "little")


def episode_seed(base_seed: int, scene: str, target: str, trial: int) -> int:
    """Seed of trial ``trial`` of ``target`` in ``scene``: the same for every method.

    Parameters
    ----------
    base_seed : the sweep's ``--seed`` (>= 0).
    scene : scene label (see :func:`scene_label`), so the seeds do not depend on where the
        scene file lies.
    target : canonical target name.
    trial : trial index (>= 0).

    Returns
    -------
    int in [0, 2**32), from ``numpy.random.SeedSequence([base_seed, sha(scene), sha(target),
    trial])``.
    """
    if base_seed < 0 or trial < 0:
        raise BenchmarkError(f"seed and trial must be >= 0, got seed={base_seed}, trial={trial}")
    sequence = np.random.SeedSequence([base_seed, _text_word(scene), _text_word(target), trial])
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


# --- plan --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of a sweep.

    Attributes
    ----------
    scene_path : the scene file as given.
    scene : its label (:func:`scene_label`).
    target : canonical target class.
    method : one of :data:`METHODS`.
    trial : trial index, 0-based.
    seed : episode seed (:func:`episode_seed`; method-independent).
    placement : target placement index: the ``trial mod n``-th of the target's ``n``
        searchable placements (``trial mod n_placements`` in a scene without marks).
    kb_path : knowledge base passed to the episode (None: the episode's default).
    variant : episode configuration (:mod:`slim_fg.search.variants`), ``'default'`` for ours.
    added : True for an episode on one of the target's added placements (``--placements all``):
        trial ``k`` then uses the ``k mod n``-th of the ``n`` added ones, and its key, seed and
        table row name the target with :data:`ADDED_SUFFIX`.
    """

    scene_path: str
    scene: str
    target: str
    method: str
    trial: int
    seed: int
    placement: int
    kb_path: str | None = None
    variant: str = "default"
    added: bool = False

    @property
    def key(self) -> str:
        """The episode key (:func:`episode_key`; the target with :data:`ADDED_SUFFIX` for an
        episode on an added placement)."""
        return episode_key(self.scene, row_target(self.target, self.added), self.method, self.trial)


@dataclass(frozen=True)
class BenchmarkConfig:
    """What a sweep runs.

    Attributes
    ----------
    scenes : scene file paths (labels must differ).
    targets : canonical target names (see :func:`parse_targets`); None (the default): each
        home's own target classes. A home that lacks a named class skips that pair.
    methods : method names (see :func:`parse_methods`).
    trials : trials per (scene, target, method), >= 1.
    seed : base seed, >= 0.
    jobs : parallel episodes (processes or dask workers); 1 runs them in this process.
    executor : ``"process"`` (local process pool) or ``"dask"``.
    scheduler : dask scheduler address; None with ``executor="dask"`` starts a local cluster.
    kb_path : knowledge base for every episode (None: the episode's default).
    variant : episode configuration for every episode (:mod:`slim_fg.search.variants`).
    placements : one of :data:`PLACEMENT_SETS` (default ``"own"``).
    """

    scenes: tuple[str, ...]
    targets: tuple[str, ...] | None = None
    methods: tuple[str, ...] = METHODS
    trials: int = 6
    seed: int = 0
    jobs: int = 1
    executor: str = "process"
    scheduler: str | None = None
    kb_path: str | None = None
    variant: str = "default"
    placements: str = "own"

    def __post_init__(self) -> None:
        object.__setattr__(self, "scenes", tuple(str(s) for s in self.scenes))
        if self.targets is not None:
            object.__setattr__(self, "targets", tuple(self.targets))
        object.__setattr__(self, "methods", parse_methods(self.methods))
        if not self.scenes:
            raise BenchmarkError("no scenes given")
        labels = [scene_label(s) for s in self.scenes]
        clashes = sorted({lab for lab in labels if labels.count(lab) > 1})
        if clashes:
            raise BenchmarkError(
                f"scene files must have distinct names (they key the episodes); {clashes} "
                "appear more than once"
            )
        if self.targets is not None and not self.targets:
            raise BenchmarkError("no targets given")
        if isinstance(self.trials, bool) or int(self.trials) < 1:
            raise BenchmarkError(f"trials must be >= 1, got {self.trials}")
        if int(self.seed) < 0:
            raise BenchmarkError(f"seed must be >= 0, got {self.seed}")
        if int(self.jobs) < 1:
            raise BenchmarkError(f"jobs must be >= 1, got {self.jobs}")
        if self.executor not in EXECUTORS:
            raise BenchmarkError(
                f"executor must be one of {', '.join(EXECUTORS)}, got {self.executor!r}"
            )
        if self.scheduler is not None and self.executor != "dask":
            raise BenchmarkError("a scheduler address needs executor 'dask'")
        if self.placements not in PLACEMENT_SETS:
            raise BenchmarkError(
                f"placements must be one of {', '.join(PLACEMENT_SETS)}, got {self.placements!r}"
            )

    def to_json(self) -> dict[str, Any]:
        """The config as a JSON-ready dict."""
        return {
            "scenes": list(self.scenes),
            "targets": list(self.targets) if self.targets is not None else None,
            "methods": list(self.methods),
            "trials": int(self.trials),
            "seed": int(self.seed),
            "jobs": int(self.jobs),
            "executor": self.executor,
            "scheduler": self.scheduler,
            "kb_path": self.kb_path,
            "variant": self.variant,
            "placements": self.placements,
        }


