"""Benchmark harness: plan (scene, target, method, trial) episodes, run them, keep every result.

Input: a :class:`BenchmarkConfig` (scenes, targets, methods, trials, seed, executor) and an
episode function with the signature of :func:`slim_fg.search.episode.run_episode`.
Output: ``DIR/episodes.jsonl`` (one JSON object per finished episode, appended and fsynced by the
parent process at once), ``DIR/trajectories/<key>.json`` for trial 0, and the report files of
:mod:`slim_fg.benchmark.report` (tables and figures).

Trials follow the paper (Sec. "Simulation Experiments"): every trial starts at the scene's start
pose; trial ``k`` puts the target at placement ``k mod n_placements`` (each target has equally
possible locations) and runs with a seed derived from ``(seed, scene, target, trial)`` only, so
every method sees exactly the same trial conditions.

Resume semantics: each record carries an episode key ``scene__target__method__tNNN``. A rerun
with the same ``DIR`` reads the file, skips every key it holds and runs the rest. A last line cut
short by a kill is dropped (and the file truncated back to its last complete line); any other
malformed line is an error naming the file and line.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib
import json
import logging
import math
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg import __version__
from slim_fg.benchmark.metrics import UNSEARCHABLE
from slim_fg.errors import SlimError
from slim_fg.io_utils import atomic_write
from slim_fg.search.methods import METHOD_NAMES as SEARCH_METHOD_NAMES
from slim_fg.search.methods import METHODS as SEARCH_METHODS

logger = logging.getLogger(__name__)

#: Method names, in the column order of the paper's Table I (defined by the search).
METHODS: tuple[str, ...] = SEARCH_METHOD_NAMES

#: Display names of :data:`METHODS` as the paper writes them.
METHOD_LABELS: Mapping[str, str] = {name: SEARCH_METHODS[name].label for name in METHODS}

#: The paper's three targets (canonical vocabulary names).
DEFAULT_TARGETS: tuple[str, ...] = ("cup", "laptop", "coffee machine")

#: Fields every episode result must carry (the metrics of Table I).
REQUIRED_EPISODE_FIELDS: tuple[str, ...] = ("success", "views", "search_time_s", "path_length_m")

#: Fields of an episode result that are not copied into ``episodes.jsonl``.
DROPPED_EPISODE_FIELDS: tuple[str, ...] = ("trajectory",)

EPISODES_FILE = "episodes.jsonl"
LOCK_FILE = ".lock"
TRAJECTORY_DIR = "trajectories"
EXECUTORS: tuple[str, ...] = ("process", "dask")

#: ``run_episode(scene_path, target, method, seed, placement, kb_path) -> dict``.
EpisodeFn = Callable[[str, str, str, int, int, "str | None"], Mapping[str, Any]]
#: ``placements(scene_path, target)``: the placement indices trials cycle through, or their
#: number ``n`` (meaning ``0 .. n-1``).
PlacementsFn = Callable[[str, str], "int | Sequence[int]"]


class BenchmarkError(SlimError, ValueError):
    """A benchmark configuration, episode result or episodes file is invalid."""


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

    @property
    def key(self) -> str:
        """The episode key (:func:`episode_key`)."""
        return episode_key(self.scene, self.target, self.method, self.trial)


@dataclass(frozen=True)
class BenchmarkConfig:
    """What a sweep runs.

    Attributes
    ----------
    scenes : scene file paths (labels must differ).
    targets : canonical target names (see :func:`parse_targets`).
    methods : method names (see :func:`parse_methods`).
    trials : trials per (scene, target, method), >= 1.
    seed : base seed, >= 0.
    jobs : parallel episodes (processes or dask workers); 1 runs them in this process.
    executor : ``"process"`` (local process pool) or ``"dask"``.
    scheduler : dask scheduler address; None with ``executor="dask"`` starts a local cluster.
    kb_path : knowledge base for every episode (None: the episode's default).
    variant : episode configuration for every episode (:mod:`slim_fg.search.variants`).
    """

    scenes: tuple[str, ...]
    targets: tuple[str, ...] = DEFAULT_TARGETS
    methods: tuple[str, ...] = METHODS
    trials: int = 6
    seed: int = 0
    jobs: int = 1
    executor: str = "process"
    scheduler: str | None = None
    kb_path: str | None = None
    variant: str = "default"

    def __post_init__(self) -> None:
        object.__setattr__(self, "scenes", tuple(str(s) for s in self.scenes))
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
        if not self.targets:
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

    def to_json(self) -> dict[str, Any]:
        """The config as a JSON-ready dict."""
        return {
            "scenes": list(self.scenes),
            "targets": list(self.targets),
            "methods": list(self.methods),
            "trials": int(self.trials),
            "seed": int(self.seed),
            "jobs": int(self.jobs),
            "executor": self.executor,
            "scheduler": self.scheduler,
            "kb_path": self.kb_path,
            "variant": self.variant,
        }


@functools.lru_cache(maxsize=16)
def load_scene_cached(scene_path: str) -> Any:
    """``slim_fg.scene.scene_file.load_scene(scene_path)``, loaded once per path and process.

    Raises ImportError if the scene loader is not available.
    """
    from slim_fg.scene.scene_file import load_scene

    return load_scene(scene_path)


def scene_placements(scene_path: str, target: str) -> tuple[int, ...]:
    """Indices of the searchable placements of ``target`` in the scene file, in file order.

    Placements marked ``searchable: false`` (no reachable pose can detect them; see
    ``slim-fg scene import --keep-undetectable``) are left out, so trial ``k`` uses the
    ``k mod n``-th searchable one; without marks this is ``0 .. n_placements - 1``. ``(0,)`` if
    the scene loader is missing.

    Raises :class:`slim_fg.errors.SceneError` (from the loader) for a bad file and
    :class:`BenchmarkError` if the scene has no target of that class or none of its placements
    is searchable.
    """
    try:
        scene = load_scene_cached(scene_path)
    except ImportError:
        logger.warning("slim_fg.scene.scene_file is not available; assuming 1 placement")
        return (0,)
    try:
        placements = scene.target(target).placements
    except KeyError:
        targets = sorted({o.class_name for o in scene.targets()})
        raise BenchmarkError(
            f"{scene_path}: no target of class {target!r}; its targets are {targets}"
        ) from None
    searchable = tuple(k for k, p in enumerate(placements) if p.searchable)
    if not searchable:
        raise BenchmarkError(
            f"{scene_path}: every placement of {target!r} is marked 'searchable: false'; "
            "leave the target out (--targets) or move a placement where a robot can see it"
        )
    return searchable


def scene_n_placements(scene_path: str, target: str) -> int:
    """Number of searchable placements of ``target`` (see :func:`scene_placements`)."""
    return len(scene_placements(scene_path, target))


def _placement_indices(value: int | Sequence[int], where: str) -> tuple[int, ...]:
    """The placement indices a :data:`PlacementsFn` answered (a count ``n`` -> ``0 .. n-1``)."""
    if isinstance(value, bool):
        raise BenchmarkError(f"{where}: placements must be a count or indices, got {value!r}")
    if isinstance(value, int | np.integer):
        indices = tuple(range(int(value)))
    else:
        indices = tuple(int(k) for k in value)
    if not indices or min(indices) < 0:
        raise BenchmarkError(f"{where} has {value!r} placements; need at least one index >= 0")
    return indices


def plan_episodes(
    config: BenchmarkConfig, n_placements: PlacementsFn = scene_placements
) -> list[EpisodeSpec]:
    """Every episode of ``config``, ordered by scene, target, trial, then method.

    Parameters
    ----------
    config : the sweep.
    n_placements : ``(scene_path, target) -> indices or count`` (:data:`PlacementsFn`), asked
        once per (scene, target); trial ``k`` uses ``indices[k mod len(indices)]``.

    Returns
    -------
    ``len(scenes) * len(targets) * len(methods) * trials`` specs. Trial-major order puts the
    trial-0 episodes (the path figure) first.
    """
    specs = []
    for scene_path in config.scenes:
        if not Path(scene_path).is_file():
            raise FileNotFoundError(f"scene file not found: {scene_path}")
        label = scene_label(scene_path)
        for target in config.targets:
            indices = _placement_indices(
                n_placements(scene_path, target), f"{scene_path}: {target!r}"
            )
            for trial in range(int(config.trials)):
                seed = episode_seed(int(config.seed), label, target, trial)
                for method in config.methods:
                    specs.append(
                        EpisodeSpec(
                            scene_path=scene_path,
                            scene=label,
                            target=target,
                            method=method,
                            trial=trial,
                            seed=seed,
                            placement=indices[trial % len(indices)],
                            kb_path=config.kb_path,
                            variant=config.variant,
                        )
                    )
    return specs


# --- episode results ---------------------------------------------------------------------------


def _jsonable(value: Any) -> Any:
    """``value`` with numpy scalars/arrays turned into plain Python (for ``json.dumps``)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def make_record(spec: EpisodeSpec, result: Mapping[str, Any], wall_time_s: float) -> dict:
    """The ``episodes.jsonl`` record of one finished episode.

    The episode's fields (less the trajectory) plus the harness's own: ``key``, ``scene``
    (label), ``scene_path``, ``target``, ``method``, ``trial``, ``seed``, ``placement`` (these
    override the episode's fields of the same name) and ``wall_time_s``.

    Raises
    ------
    BenchmarkError
        If a field of :data:`REQUIRED_EPISODE_FIELDS` is missing or invalid (``success`` not a
        bool, ``views`` not an int >= 0, a time or length not a finite number >= 0),
        ``oracle_path_length_m`` is present and neither a finite number >= 0 nor ``inf``
        (``inf``: an unsearchable episode, recorded as such; see :func:`_mark_unsearchable`), or
        ``planning_times_s`` (optional, seconds per planning step) is not a list of finite
        numbers >= 0.
    """
    if not isinstance(result, Mapping):
        raise BenchmarkError(f"episode {spec.key}: expected a dict, got {type(result).__name__}")
    missing = [name for name in REQUIRED_EPISODE_FIELDS if name not in result]
    if missing:
        raise BenchmarkError(f"episode {spec.key}: result lacks {missing}")
    record = {k: _jsonable(v) for k, v in result.items() if k not in DROPPED_EPISODE_FIELDS}
    if not isinstance(record["success"], bool):
        raise BenchmarkError(
            f"episode {spec.key}: success must be a bool, got {result['success']!r}"
        )
    views = record["views"]
    if isinstance(views, bool) or not isinstance(views, int) or views < 0:
        raise BenchmarkError(f"episode {spec.key}: views must be an int >= 0, got {views!r}")
    oracle = record.get("oracle_path_length_m")
    if isinstance(oracle, float) and math.isinf(oracle) and oracle > 0:
        _mark_unsearchable(spec, record)
    for name in ("search_time_s", "path_length_m", "oracle_path_length_m"):
        if name not in record or (name == "oracle_path_length_m" and record[name] is None):
            continue
        value = record[name]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise BenchmarkError(f"episode {spec.key}: {name} must be a number, got {value!r}")
        if not math.isfinite(value) or value < 0:
            raise BenchmarkError(f"episode {spec.key}: {name} must be finite and >= 0, got {value}")
        record[name] = float(value)
    if record.get("planning_times_s") is not None:
        times = record["planning_times_s"]
        if not isinstance(times, list) or not all(
            isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t) and t >= 0
            for t in times
        ):
            raise BenchmarkError(
                f"episode {spec.key}: planning_times_s must be a list of finite seconds >= 0, "
                f"got {times!r}"
            )
        record["planning_times_s"] = [float(t) for t in times]
    record.update(
        key=spec.key,
        scene=spec.scene,
        scene_path=spec.scene_path,
        target=spec.target,
        method=spec.method,
        trial=spec.trial,
        seed=spec.seed,
        placement=spec.placement,
        wall_time_s=float(wall_time_s),
    )
    return record


def _mark_unsearchable(spec: EpisodeSpec, record: dict[str, Any]) -> None:
    """Turn the record of an episode whose oracle path is infinite into an unsearchable one.

    No free pose reachable from the start detects the target at this placement, so no method
    can find it: the record keeps the episode's views, time and path, with ``success`` False,
    ``termination`` ``"unsearchable"`` (the episode's own in ``episode_termination``) and
    ``oracle_path_length_m`` None (JSON has no infinity). SPL and path / oracle leave it out.
    """
    logger.warning(
        "episode %s: no reachable pose can detect %s at placement %d; recorded as unsearchable "
        "(run `slim-fg scene check %s`)",
        spec.key,
        spec.target,
        spec.placement,
        spec.scene_path,
    )
    record["episode_termination"] = record.get("termination")
    record["episode_success"] = record["success"]
    record.update(success=False, termination=UNSEARCHABLE, oracle_path_length_m=None)


# --- episodes file -----------------------------------------------------------------------------


class EpisodeStore:
    """The append-only ``episodes.jsonl`` of a sweep.

    Parameters
    ----------
    path : the file; created (with its folder) on the first append.

    Notes
    -----
    Only the process that owns the store writes to it; each :meth:`append` writes one full line,
    flushes and fsyncs before returning, so a record that was appended survives a kill.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def load(self, repair: bool = True) -> dict[str, dict]:
        """Read every record, keyed by episode key (later duplicates are ignored).

        Parameters
        ----------
        repair : mend a last line left unfinished by an interrupted write: one that is not
            valid JSON is cut off the file, one that is valid only lacks its newline, which is
            added. With False the file is left as it is (and such a broken line skipped).

        Returns
        -------
        ``{key: record}`` in file order.

        Raises
        ------
        BenchmarkError
            For a malformed line other than an unfinished last one, or a record without a
            ``key``; the message names the file and line.
        """
        if not self.path.exists():
            return {}
        data = self.path.read_bytes()
        lines = data.split(b"\n")
        tail = lines.pop()  # b"" when the file ends with a newline, else an unfinished line
        records: dict[str, dict] = {}
        for number, raw in enumerate(lines, start=1):
            if raw.strip():
                self._add(records, self._parse(raw, number), number)
        if tail.strip():
            number = len(lines) + 1
            try:
                record = self._parse(tail, number)
            except BenchmarkError:
                logger.warning("%s:%d: dropping a truncated last line", self.path, number)
                fix, keep = b"", len(data) - len(tail)
            else:
                self._add(records, record, number)
                fix, keep = b"\n", len(data)
            if repair:
                with open(self.path, "r+b") as handle:
                    handle.truncate(keep)
                    handle.seek(keep)
                    handle.write(fix)
                    handle.flush()
                    os.fsync(handle.fileno())
        return records

    def _parse(self, raw: bytes, number: int) -> dict:
        try:
            record = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise BenchmarkError(f"{self.path}:{number}: malformed JSON line ({exc})") from None
        if not isinstance(record, dict) or not isinstance(record.get("key"), str):
            raise BenchmarkError(f"{self.path}:{number}: record without a 'key' field")
        return record

    def _add(self, records: dict[str, dict], record: dict, number: int) -> None:
        if record["key"] in records:
            logger.warning("%s:%d: duplicate key %s ignored", self.path, number, record["key"])
        else:
            records[record["key"]] = record

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as a JSON line, flushed and fsynced."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = json.dumps(_jsonable(record), sort_keys=True, allow_nan=False) + "\n"
        with open(self.path, "a", encoding="utf-8") as handle:
            handle.write(line)
            handle.flush()
            os.fsync(handle.fileno())


def load_records(path: str | os.PathLike[str]) -> list[dict]:
    """The records of an ``episodes.jsonl`` file (read only; a truncated last line is skipped)."""
    return list(EpisodeStore(path).load(repair=False).values())


def write_trajectory(out_dir: Path, key: str, result: Mapping[str, Any]) -> Path:
    """Write ``out_dir/trajectories/<key>.json`` (trajectory and view poses), atomically."""
    path = out_dir / TRAJECTORY_DIR / f"{key}.json"
    payload = {
        "key": key,
        "trajectory": _jsonable(result.get("trajectory", [])),
        "view_poses": _jsonable(result.get("view_poses", [])),
    }
    with atomic_write(path) as handle:
        json.dump(payload, handle)
    return path


def read_trajectory(out_dir: str | os.PathLike[str], key: str) -> dict | None:
    """The trajectory side file of ``key``, or None if there is none."""
    path = Path(out_dir) / TRAJECTORY_DIR / f"{key}.json"
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as handle:
        payload: dict = json.load(handle)
    return payload


# --- running -----------------------------------------------------------------------------------


def load_callable(spec: str) -> Callable[..., Any]:
    """The function named by ``"package.module:function"``."""
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise BenchmarkError(f"expected 'module:function', got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise BenchmarkError(f"cannot import {module_name!r} for {spec!r}: {exc}") from exc
    function = getattr(module, attribute, None)
    if not callable(function):
        raise BenchmarkError(f"{module_name!r} has no function {attribute!r}")
    return function


def default_episode_fn() -> EpisodeFn:
    """:func:`slim_fg.search.episode.run_episode`, or BenchmarkError if it is not built."""
    try:
        from slim_fg.search.episode import run_episode
    except ImportError as exc:
        raise BenchmarkError(
            f"the search loop slim_fg.search.episode.run_episode is not available ({exc})"
        ) from exc
    return run_episode


@dataclass(frozen=True)
class BenchmarkResult:
    """What :func:`run_benchmark` did.

    Attributes
    ----------
    out_dir : the output folder.
    n_planned : episodes in the plan.
    n_skipped : episodes already in ``episodes.jsonl`` (not rerun).
    n_run : episodes run and recorded now.
    failed : ``{key: error message}`` of episodes that raised (not recorded; a rerun retries
        them).
    records : the records of the planned episodes found in ``episodes.jsonl`` after the run.
    wall_time_s : wall time of the run [s].
    outputs : report files written.
    """

    out_dir: Path
    n_planned: int
    n_skipped: int
    n_run: int
    failed: Mapping[str, str] = field(default_factory=dict)
    records: tuple[dict, ...] = ()
    wall_time_s: float = 0.0
    outputs: tuple[Path, ...] = ()

    @property
    def complete(self) -> bool:
        """True if every planned episode is recorded."""
        return len(self.records) == self.n_planned


def run_benchmark(
    config: BenchmarkConfig,
    out_dir: str | os.PathLike[str],
    *,
    episode_fn: EpisodeFn | None = None,
    n_placements: PlacementsFn = scene_placements,
    progress: bool | None = None,
    report: bool = True,
) -> BenchmarkResult:
    """Run every episode of ``config`` not yet in ``out_dir/episodes.jsonl``, then report.

    Parameters
    ----------
    config : the sweep.
    out_dir : output folder (created).
    episode_fn : the episode function (default :func:`default_episode_fn`). With ``jobs > 1``
        or dask it must be importable by name (a module-level function), as it is pickled.
    n_placements : ``(scene_path, target) -> indices or count`` (default: the searchable
        placements of the scene file, :func:`scene_placements`).
    progress : show a tqdm bar on stderr; None shows it only when stderr is a terminal.
    report : write tables and figures (:func:`slim_fg.benchmark.report.write_report`).

    Returns
    -------
    BenchmarkResult. Episodes that raised are listed in ``failed`` and not recorded.
    """
    started = time.perf_counter()
    out = Path(out_dir)
    specs = plan_episodes(config, n_placements)
    function = episode_fn if episode_fn is not None else default_episode_fn()
    out.mkdir(parents=True, exist_ok=True)
    with sweep_lock(out):
        with atomic_write(out / "config.json") as handle:
            json.dump({"slim_fg_version": __version__, **config.to_json()}, handle, indent=2)
        store = EpisodeStore(out / EPISODES_FILE)
        done = store.load(repair=True)
        todo = [spec for spec in specs if spec.key not in done]
        n_skipped = len(specs) - len(todo)
        if n_skipped:
            logger.info("%s: %d of %d episodes already done", store.path, n_skipped, len(specs))
        extra = len(set(done) - {spec.key for spec in specs})
        if extra:
            logger.info("%s holds %d episodes outside this plan (ignored)", store.path, extra)
        show = sys.stderr.isatty() if progress is None else progress
        failed = _run_and_record(todo, function, config, store, done, len(specs), show)
        records = tuple(done[spec.key] for spec in specs if spec.key in done)
        outputs: tuple[Path, ...] = ()
        if report and records:
            from slim_fg.benchmark.report import write_report

            outputs = tuple(write_report(records, out, scene_paths=_scene_paths(specs)))
    return BenchmarkResult(
        out_dir=out,
        n_planned=len(specs),
        n_skipped=n_skipped,
        n_run=len(todo) - len(failed),
        failed=failed,
        records=records,
        wall_time_s=time.perf_counter() - started,
        outputs=outputs,
    )


def _run_and_record(
    todo: Sequence[EpisodeSpec],
    episode_fn: EpisodeFn,
    config: BenchmarkConfig,
    store: EpisodeStore,
    done: dict[str, dict],
    n_total: int,
    show_progress: bool,
) -> dict[str, str]:
    """Run ``todo``; append each good result to ``store`` and ``done`` as it arrives.

    Returns ``{key: error message}`` of the episodes that raised or returned a bad result.
    """
    from tqdm import tqdm

    from slim_fg.benchmark.executors import run_episodes

    failed: dict[str, str] = {}
    with tqdm(
        total=n_total,
        initial=n_total - len(todo),
        desc="bench",
        unit="episode",
        disable=not show_progress,
        file=sys.stderr,
        dynamic_ncols=True,
    ) as bar:
        for outcome in run_episodes(todo, episode_fn, config):
            bar.update(1)
            spec = outcome.spec
            if outcome.error is not None or outcome.result is None:
                failed[spec.key] = outcome.error or "no result"
                logger.error("episode %s failed: %s", spec.key, failed[spec.key])
                continue
            try:
                record = make_record(spec, outcome.result, outcome.wall_time_s)
            except BenchmarkError as exc:
                failed[spec.key] = str(exc)
                logger.error("%s", exc)
                continue
            if spec.trial == 0:
                write_trajectory(store.path.parent, spec.key, outcome.result)
            store.append(record)
            done[spec.key] = record
            bar.set_postfix_str(spec.key, refresh=False)
    return failed


@contextlib.contextmanager
def sweep_lock(out_dir: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``out_dir`` (``out_dir/.lock``) so two sweeps never share it.

    Raises :class:`BenchmarkError` at once if another process holds it. Where ``fcntl`` is
    missing (Windows) no lock is taken.
    """
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(out_dir / LOCK_FILE, "a") as handle:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise BenchmarkError(
                f"{out_dir}: another slim-fg bench is running on this folder"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def _scene_paths(specs: Iterable[EpisodeSpec]) -> dict[str, str]:
    """``{scene label: scene path}`` of a plan."""
    return {spec.scene: spec.scene_path for spec in specs}
