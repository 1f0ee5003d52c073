"""The plan of a sweep: its episodes, in order, with the scene's placements for each trial, and
the check of its inputs (:func:`check_inputs`) that runs before the first episode.

Imports nothing of the benchmark package but :mod:`slim_fg.benchmark.config`.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.benchmark.config import (
    BenchmarkConfig,
    BenchmarkError,
    EpisodeSpec,
    PlacementsFn,
    episode_seed,
    parse_targets,
    scene_label,
)
from slim_fg.errors import SlimError

logger = logging.getLogger(__name__)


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
    except SlimError:
        raise
    except (OSError, ValueError) as exc:  # a loader message without the file's name
        raise _input_error("scene", scene_path, exc) from None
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
    may not read them), every scene file loads and has each target with a searchable placement.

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
    parse_targets(config.targets)
    if not scenes:
        return
    for path in config.scenes:
        for target in config.targets:
            scene_placements(path, target)
