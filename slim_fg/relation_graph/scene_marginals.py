"""A scene's relation marginals: the relation stage for one target in one home.

Input: a :class:`~slim_fg.scene.model.Scene`, the target object and a knowledge base (file or
bundled). Output: :class:`~slim_fg.relation_graph.marginals.InstanceMarginals` answering
``belief(i, j)`` for the target, every landmark and every room of the scene, with the target's
:class:`~slim_fg.relation_graph.placement.PlacementPrior` attached (``.placement``). The search
and ``slim-fg kb eval`` both call :func:`instance_marginals`, so the KB is scored on exactly what
the robot uses.

The graph is class-level: one entity per distinct class (target, landmark classes, room classes).
Three relation models (``relation_model``):

``placement`` (default)
    the target's rows come from the generative placement model
    (:mod:`slim_fg.relation_graph.placement_model`): P(room) x P(support | room), with the map's
    landmark rooms as evidence (a landmark class stands in the room classes its instances stand
    in); the target's part of the graph is a tree (target -> room -> support), on which BP is
    exact, so it is computed in closed form. Loopy BP over the landmark and room classes gives
    the landmark-landmark and landmark-room relations (one run).
``clamped``
    the paper's F_CS / F_LC graph with the target included, its room clamped case by case and
    the BP runs mixed by their Bethe partition functions (:mod:`.clamping`; one run per room).
``plain``
    the paper's graph, one loopy BP run (it settles the target in one room).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.relation_graph.build import Entity
from slim_fg.relation_graph.loopy_bp import BPConfig
from slim_fg.relation_graph.marginals import (
    InstanceMarginals,
    RelationMarginals,
    infer_relation_marginals,
)
from slim_fg.relation_graph.placement import PlacementPrior, placement_from_marginals
from slim_fg.relation_graph.placement_model import DEFAULT_PLACEMENT_CONFIG, PlacementModel
from slim_fg.scene.model import Scene, SceneObject

__all__ = [
    "RELATION_MODELS",
    "SEARCH_BP_CONFIG",
    "class_entities",
    "class_marginals",
    "instance_classes",
    "instance_marginals",
    "map_presence",
    "scene_entities",
    "target_marginals",
]

#: The relation models (see the module docstring).
RELATION_MODELS: tuple[str, ...] = ("placement", "clamped", "plain")

#: BP settings of a scene's relation marginals: the default damped flooding schedule, stopped
#: at a belief change of 1e-6 (the beliefs are then within ~3e-5 of the 1e-9 fixed point, far
#: below what moves a particle filter).
SEARCH_BP_CONFIG = BPConfig(tol=1e-6)


def class_entities(target_class: str, landmark_classes: Iterable[str], room_classes: Iterable[str]) -> list[Entity]:
    """Relation-graph entities, one per distinct class: the target's class first, then the
    landmark classes (without the target's), then the room classes, each sorted."""
    entities = [Entity(target_class, target_class, "object")]
    entities += [Entity(c, c, "object") for c in sorted(set(landmark_classes) - {target_class})]
    entities += [Entity(c, c, "room") for c in sorted(set(room_classes))]
    return entities


def scene_entities(scene: Scene, target: SceneObject) -> list[Entity]:
    """:func:`class_entities` of the scene's target, landmarks and rooms."""
    return class_entities(
        target.class_name, (o.class_name for o in scene.landmarks()), (r.class_name for r in scene.rooms)
    )


def instance_classes(scene: Scene, target: SceneObject) -> dict[str, str]:
    """Instance name -> class for the target, every landmark and every room of the scene."""
    class_of = {target.id: target.class_name}
    class_of.update({o.id: o.class_name for o in scene.landmarks()})
    class_of.update({r.id: r.class_name for r in scene.rooms})
    return class_of


def map_presence(scene: Scene) -> dict[str, dict[str, float]]:
    """Landmark class -> {room class: 1.0} for the room classes its instances stand in (the
    map's evidence: the paper takes the rooms as known)."""
    out: dict[str, dict[str, float]] = {}
    landmarks = scene.landmarks()
    if not landmarks or not scene.rooms:
        return out
    rooms = scene.room_at(np.array([o.box.center for o in landmarks]))
    for obj, k in zip(landmarks, rooms):
        if k >= 0:
            out.setdefault(obj.class_name, {})[scene.rooms[int(k)].class_name] = 1.0
    return out


@lru_cache(maxsize=4)
def _kb(kb_path: str | None, kb_mtime: float) -> Any:
    from slim_fg.knowledge_base import load_knowledge_base

    return load_knowledge_base(kb_path)


@lru_cache(maxsize=4)
def _model(kb_path: str | None, kb_mtime: float) -> PlacementModel:
    return PlacementModel(_kb(kb_path, kb_mtime), DEFAULT_PLACEMENT_CONFIG)


def _with_target(
    rest: RelationMarginals, target: Entity, rows: dict[str, np.ndarray]
) -> RelationMarginals:
    """``rest`` (landmarks and rooms) with ``target`` prepended and its rows to every entity."""
    n = len(rest.entities)
    pairs = np.vstack([
        np.column_stack([np.zeros(n, np.intp), np.arange(1, n + 1)]),
        rest.pairs + 1,
    ]).astype(np.intp)
    target_rows = np.array([rows[e.name] for e in rest.entities]).reshape(n, -1)
    beliefs = np.vstack([target_rows, rest.beliefs])
    return RelationMarginals(
        (target, *rest.entities), pairs, beliefs, rest.iterations, rest.converged,
        f"{rest.prior_name} + placement model", rest.bp_config,
    )


@lru_cache(maxsize=16)
def _landmark_marginals(kb_path: str | None, kb_mtime: float, others: tuple[Entity, ...]) -> RelationMarginals:
    """Loopy BP over the landmark and room classes (no target), shared by a scene's targets."""
    return _landmark_bp(others, _kb(kb_path, kb_mtime))


def target_marginals(
    entities: list[Entity],
    kb: Any,
    *,
    relation_model: str = "placement",
    presence: Mapping[str, Mapping[str, float]] | None = None,
    model: PlacementModel | None = None,
    landmarks: RelationMarginals | None = None,
) -> tuple[RelationMarginals, PlacementPrior]:
    """Class-level marginals of ``entities`` (the target first) from a KB object, and the
    target's placement prior (see the module docstring). ``model`` / ``landmarks``: the KB's
    placement model and the landmark classes' BP marginals, if already made."""
    if relation_model not in RELATION_MODELS:
        raise ValueError(f"relation_model must be one of {RELATION_MODELS}, got {relation_model!r}")
    target, others = entities[0], tuple(entities[1:])
    supports = [e.name for e in others if not e.is_room]
    rooms = [e.name for e in others if e.is_room]
    if relation_model == "placement":
        model = model if model is not None else PlacementModel(kb, DEFAULT_PLACEMENT_CONFIG)
        rows = model.target_rows(target.name, supports, rooms, presence)
        rest = landmarks if landmarks is not None else _landmark_bp(others, kb)
        return _with_target(rest, target, rows), model.prior(target.name, supports, rooms)
    clamp = target.name if relation_model == "clamped" and rooms else None
    marginals = infer_relation_marginals(list(entities), kb, SEARCH_BP_CONFIG, clamp_room_of=clamp)
    return marginals, placement_from_marginals(marginals, target.name, supports, rooms)


def _landmark_bp(others: tuple[Entity, ...], kb: Any) -> RelationMarginals:
    if len(others) < 2:
        return RelationMarginals(tuple(others), np.zeros((0, 2), np.intp), np.zeros((0, 6)))
    return infer_relation_marginals(list(others), kb, SEARCH_BP_CONFIG)


@lru_cache(maxsize=32)
def _cached(
    kb_path: str | None,
    kb_mtime: float,
    entities: tuple[Entity, ...],
    relation_model: str,
    presence: tuple[tuple[str, tuple[tuple[str, float], ...]], ...],
) -> tuple[RelationMarginals, PlacementPrior]:
    kb = _kb(kb_path, kb_mtime)
    if relation_model == "placement":
        return target_marginals(
            list(entities), kb, presence={c: dict(v) for c, v in presence},
            model=_model(kb_path, kb_mtime),
            landmarks=_landmark_marginals(kb_path, kb_mtime, entities[1:]),
        )
    return target_marginals(list(entities), kb, relation_model=relation_model)


def class_marginals(
    entities: list[Entity],
    kb_path: str | Path | None = None,
    *,
    relation_model: str = "placement",
    presence: dict[str, dict[str, float]] | None = None,
) -> tuple[RelationMarginals, PlacementPrior]:
    """Class-level marginals of ``entities`` (the target first) and the target's placement prior,
    cached per process. ``presence``: see :func:`map_presence` (placement model only)."""
    if relation_model not in RELATION_MODELS:
        raise ValueError(f"relation_model must be one of {RELATION_MODELS}, got {relation_model!r}")
    path = Path(kb_path) if kb_path is not None else None
    mtime = path.stat().st_mtime if path is not None and path.exists() else 0.0
    frozen = tuple(sorted((c, tuple(sorted(v.items()))) for c, v in (presence or {}).items()))
    return _cached(str(kb_path) if kb_path is not None else None, mtime, tuple(entities),
                   relation_model, frozen)


def instance_marginals(
    scene: Scene,
    target: SceneObject,
    kb_path: str | Path | None = None,
    *,
    relation_model: str = "placement",
) -> InstanceMarginals:
    """The scene's relation marginals for ``target``, per instance, with its placement prior."""
    marginals, placement = class_marginals(
        scene_entities(scene, target), kb_path, relation_model=relation_model,
        presence=map_presence(scene),
    )
    return InstanceMarginals(marginals, instance_classes(scene, target), placement=placement)
