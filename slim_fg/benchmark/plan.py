"""The plan of a sweep: its episodes, in order, with the scene's placements for each trial, and
the check of its inputs (:func:`check_inputs`) that runs before the first episode.

Imports nothing of the benchmark package but :mod:`slim_fg.benchmark.config`.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.benchmark.config import (
    DEFAULT_TARGETS,
    BenchmarkConfig,
    BenchmarkError,
    EpisodeSpec,
    MissingTargetError,
    PlacementsFn,
    TargetsFn,
    episode_seed,
    parse_targets,
    row_target,
    scene_label,
)
from slim_fg.errors import SlimError

logger = logging.getLogger(__name__)


@functools.lru_cache(maxsize=256)
def load_scene_cached(scene_path: str) -> Any:
    """``slim_fg.scene.scene_file.load_scene(scene_path)``, loaded once per path and process.

    Raises ImportError if the scene loader is not available.
    """
    from slim_fg.scene.scene_file import load_scene

    return load_scene(scene_path)


def placement_sets(scene_path: str, target: str) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """``(own, added)``: indices of the searchable placements of ``target`` in the scene file,
    in file order: the home's own (``origin`` graph or authored) and those
    ``slim-fg scene import --add-placements`` added (``origin: added``).

    Placements marked ``searchable: false`` (no reachable pose can detect them; see
    ``slim-fg scene import --keep-undetectable``) are in neither. ``((0,), ())`` if the scene
    loader is missing.

    Raises :class:`slim_fg.errors.SceneError` (from the loader) for a bad file and
    :class:`BenchmarkError` if the scene has no target of that class or none of its placements
    is searchable.
    """
    try:
        scene = load_scene_cached(scene_path)
    except ImportError:
        logger.warning("slim_fg.scene.scene_file is not available; assuming 1 placement")
        return (0,), ()
    except SlimError:
        raise
    except (OSError, ValueError) as exc:  # a loader message without the file's name
        raise _input_error("scene", scene_path, exc) from None
    try:
        # several instances of the class (two mugs): the first instance's placements; the
        # others stay in the home during its episodes
        placements = scene.target(target).placements
    except KeyError:
        targets = sorted({o.class_name for o in scene.targets()})
        raise MissingTargetError(
            f"{scene_path}: no target of class {target!r}; its targets are {targets}"
        ) from None
    searchable = [k for k, p in enumerate(placements) if p.searchable]
    if not searchable:
        raise BenchmarkError(
            f"{scene_path}: every placement of {target!r} is marked 'searchable: false'; "
            "leave the target out (--targets) or move a placement where a robot can see it"
        )
    own = tuple(k for k in searchable if placements[k].origin != "added")
    added = tuple(k for k in searchable if placements[k].origin == "added")
    return own, added


def scene_placements(scene_path: str, target: str) -> tuple[int, ...]:
    """Indices of the searchable placements of ``target`` that are the home's own (see
    :func:`placement_sets`), in file order, the ones trials cycle through by default: trial ``k``
    uses the ``k mod n``-th; in a scene without marks or added placements this is
    ``0 .. n_placements - 1``.

    Raises :class:`BenchmarkError` as :func:`placement_sets` does, and if every searchable
    placement of the target was added.
    """
    own, added = placement_sets(scene_path, target)
    if not own:
        raise BenchmarkError(
            f"{scene_path}: the {len(added)} placement(s) of {target!r} were all added by "
            "`slim-fg scene import --add-placements` (origin: added), none is the home's own; "
            "leave the target out (--targets) or include added placements (--placements all)"
        )
    return own


def scene_target_classes(scene_path: str) -> tuple[str, ...]:
    """The target classes of a scene file (each once, however many instances the home holds):
    the paper's three first, in :data:`~slim_fg.benchmark.config.DEFAULT_TARGETS` order (so a
    sweep of the bundled homes keeps Table I's row order), then the others in file order.
    The paper's three if the scene loader is missing.

    Raises :class:`slim_fg.errors.SceneError` for a bad file.
    """
    try:
        scene = load_scene_cached(scene_path)
    except ImportError:
        return DEFAULT_TARGETS
    except SlimError:
        raise
    except (OSError, ValueError) as exc:
        raise _input_error("scene", scene_path, exc) from None
    classes = list(dict.fromkeys(o.class_name for o in scene.targets()))
    paper = [t for t in DEFAULT_TARGETS if t in classes]
    return (*paper, *(c for c in classes if c not in paper))


def scene_added_placements(scene_path: str, target: str) -> tuple[int, ...]:
    """Indices of the searchable added placements of ``target`` (see :func:`placement_sets`)."""
    return placement_sets(scene_path, target)[1]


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


def _target_groups(
    config: BenchmarkConfig,
    scene_path: str,
    target: str,
    n_placements: PlacementsFn,
    added_placements: PlacementsFn,
) -> list[tuple[bool, tuple[int, ...]]]:
    """``[(added, indices), ...]``: the placement groups of one target, each its own rows: the
    home's own placements, then (``placements == "all"``) the added ones, if any."""
    where = f"{scene_path}: {target!r}"
    if config.placements != "all":
        return [(False, _placement_indices(n_placements(scene_path, target), where))]
    answer = added_placements(scene_path, target)
    added = tuple(range(answer)) if isinstance(answer, int) else tuple(int(k) for k in answer)
    try:
        own = _placement_indices(n_placements(scene_path, target), where)
    except BenchmarkError:
        if not added:
            raise
        own = ()  # only added placements: rows of its added placements only
    return [(False, own)] * bool(own) + [(True, added)] * bool(added)


#: The target of a skipped pair whose home has no target object at all (a set of homes).
NO_TARGET = "(no target)"


@dataclass(frozen=True)
class SweepPlan:
    """The episodes of a sweep and the (home, target) pairs it skipped.

    Attributes
    ----------
    specs : every episode, ordered by scene, target (its own placements, then its added ones),
        trial, then method (trial-major puts the trial-0 episodes, the path figure, first).
    skipped : ``(scene label, target)`` of each named target a home lacks (``--targets``
        given), and ``(scene label, NO_TARGET)`` of a home with no target object in a sweep of
        several homes: no episode, counted in the report.
    """

    specs: tuple[EpisodeSpec, ...]
    skipped: tuple[tuple[str, str], ...] = ()


def plan_sweep(
    config: BenchmarkConfig,
    n_placements: PlacementsFn = scene_placements,
    added_placements: PlacementsFn = scene_added_placements,
    targets: TargetsFn = scene_target_classes,
) -> SweepPlan:
    """Every episode of ``config`` (:class:`SweepPlan`).

    Parameters
    ----------
    config : the sweep. ``config.targets`` None runs each home's own classes (``targets``);
        otherwise a home lacking a named class (``n_placements`` raises
        :class:`~slim_fg.benchmark.config.MissingTargetError`) skips that pair.
    n_placements : ``(scene_path, target) -> indices or count`` (:data:`PlacementsFn`) of the
        home's own placements, asked once per (scene, target); trial ``k`` uses
        ``indices[k mod len(indices)]``. A home with several instances of the class (several
        target objects of one class, one placement each) is one cell: the first instance's
        placements, the others present in every episode.
    added_placements : the same for the added placements; asked only with
        ``config.placements == "all"``, whose plan adds ``trials`` episodes per method on them
        (keys, seeds and rows of the target with :data:`~slim_fg.benchmark.config.ADDED_SUFFIX`).
    targets : ``scene_path -> target classes`` (:data:`TargetsFn`), asked only without
        ``config.targets``.

    Raises
    ------
    FileNotFoundError for a missing scene file; BenchmarkError when no home has a class of
    ``config.targets`` (the message of the first home's lack), or when the only home, or
    every home, has no target object.
    """
    specs: list[EpisodeSpec] = []
    skipped: list[tuple[str, str]] = []
    lacking: dict[str, MissingTargetError] = {}
    for scene_path in config.scenes:
        if not Path(scene_path).is_file():
            from slim_fg.paths import maps_dir
            from slim_fg.scene.catalog import missing_scene_message, scene_names

            names = list(scene_names([maps_dir()]))
            raise FileNotFoundError(missing_scene_message(scene_path, names))
    for scene_path in config.scenes:
        label = scene_label(scene_path)
        own_targets = config.targets is None
        classes = tuple(targets(scene_path)) if own_targets else tuple(config.targets or ())
        if not classes:
            if len(config.scenes) == 1:
                raise BenchmarkError(f"{scene_path}: the home has no target object")
            skipped.append((label, NO_TARGET))  # a set of homes: counted, not fatal
            continue
        for target in classes:
            try:
                groups = _target_groups(config, scene_path, target, n_placements, added_placements)
            except MissingTargetError as exc:
                if own_targets:
                    raise
                lacking.setdefault(target, exc)
                skipped.append((label, target))
                continue
            for added, indices in groups:
                specs += _cell_specs(config, scene_path, label, target, added, indices)
    if not specs and not lacking:
        raise BenchmarkError(f"none of the {len(config.scenes)} homes has a target object")
    found = {spec.target for spec in specs}
    for target, first in lacking.items():
        if target not in found:
            if len(config.scenes) == 1:
                raise first
            raise BenchmarkError(
                f"no home of the {len(config.scenes)} scene files has a target of class "
                f"{target!r} (e.g. {first})"
            )
    return SweepPlan(tuple(specs), tuple(skipped))


def _cell_specs(
    config: BenchmarkConfig,
    scene_path: str,
    label: str,
    target: str,
    added: bool,
    indices: Sequence[int],
) -> list[EpisodeSpec]:
    """The episodes of one (scene, target row): trials x methods, trial-major."""
    row = row_target(target, added)
    specs = []
    for trial in range(int(config.trials)):
        seed = episode_seed(int(config.seed), label, row, trial)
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
                    added=added,
                )
            )
    return specs


def plan_episodes(
    config: BenchmarkConfig,
    n_placements: PlacementsFn = scene_placements,
    added_placements: PlacementsFn = scene_added_placements,
    targets: TargetsFn = scene_target_classes,
) -> list[EpisodeSpec]:
    """The episodes of :func:`plan_sweep`, as a list."""
    return list(plan_sweep(config, n_placements, added_placements, targets).specs)


def scene_paths(specs: Iterable[EpisodeSpec]) -> dict[str, str]:
    """``{scene label: scene path}`` of a plan."""
    return {spec.scene: spec.scene_path for spec in specs}


def _input_error(what: str, path: str, exc: BaseException) -> BenchmarkError:
    message = str(exc) if not isinstance(exc, OSError) else (exc.strerror or str(exc))
    if path not in message:
        message = f"{what} {path}: {message}"
    return BenchmarkError(message)


def check_inputs(config: BenchmarkConfig, scenes: bool = True) -> None:
    """Check every input of ``config`` before the first episode, so a sweep never stops halfway
    for a file the user named: the knowledge base loads, the targets are object classes of
    the vocabulary and, with ``scenes`` (the real episode function; a test's episode function
    may not read them), every scene file loads and each of its (home, target) pairs that the
    plan keeps has a searchable placement of its own (or, with ``placements == "all"``, an
    added one), and each named target is in some home (:func:`plan_sweep`).

    Raises :class:`BenchmarkError` (or the loaders' own :class:`~slim_fg.errors.SlimError`) with
    a one-line message naming the file.
    """
    if config.kb_path is not None:
        from slim_fg.knowledge_base import load_knowledge_base

        kb = Path(config.kb_path)
        if not kb.is_file():
            state = "is not a file" if kb.exists() else "not found"
            raise BenchmarkError(f"knowledge base {kb}: {state}")
        try:
            load_knowledge_base(kb)
        except (SlimError, OSError, ValueError) as exc:
            raise _input_error("knowledge base", str(kb), exc) from None
    if config.targets is not None:
        parse_targets(config.targets)
    if scenes:
        plan_sweep(config)  # loads every scene and checks each (home, target) pair's placements


def scene_time_model(scene_path: str) -> dict[str, float]:
    """The record fields of a scene's time model (``RobotConfig``): ``robot_max_speed_mps``
    and ``robot_observation_time_s``; empty if the scene cannot be loaded (the report then uses
    the defaults)."""
    try:
        robot = load_scene_cached(scene_path).robot
    except Exception:  # the plan already reported a bad scene; a test hook's placeholder
        return {}
    return {
        "robot_max_speed_mps": float(robot.max_speed_mps),
        "robot_observation_time_s": float(robot.observation_time_s),
    }
