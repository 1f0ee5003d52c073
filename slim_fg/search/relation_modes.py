"""What knowledge buys: the target's relations from the KB, the scene's truth, a wrong truth or none.

Input: a mode (:data:`RELATION_MODES`), the trial's scene and target, and the relation marginals
of the scene (instance marginals, class-level underneath). Output: the marginals with only the
target's rows changed, and the target's :class:`~slim_fg.relation_graph.placement.PlacementPrior`
for the posterior belief (None: the agent reads it off the marginals).

``kb`` (default)
    the knowledge base's relations, unchanged.
``oracle``
    the scene's truth: the target's row to a landmark class c says On with the share of the
    target's placements standing on a c (Disjoint the rest), to a room class r In with the share
    of its placements in an r; the placement prior is the placements' joint (room class,
    support class) shares.
``misleading``
    a deterministic wrong truth: all the mass on a room class that holds none of the target's
    placements (the one farthest from the room class holding most of them) and on a landmark
    class holding none (the one with the largest top area in that room; any room if it has
    none). Every other row says Disjoint.
``uniform``
    no relational knowledge: the uniform placement prior (the one UDS assumes), and the rows it
    implies: On a landmark class with that class's share of the furniture-top area (times the
    prior's top share), In a room class with that class's share of the floor area, Disjoint the
    rest. Every landmark is as likely per square metre of its top as any other furniture.
    (Its first version set every relation to 1/6; that says the target co-occurs with every landmark
    at 5/6, which is strong knowledge, not none: U_HS then chased every landmark.)

Only the target's rows change: the landmark-landmark and landmark-room relations stay the KB's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SearchError
from slim_fg.relation_graph.marginals import InstanceMarginals
from slim_fg.relation_graph.placement import NO_ROOM, PlacementPrior
from slim_fg.relation_graph.relations import N_RELATIONS, Relation
from slim_fg.scene.model import Scene, SceneObject
from slim_fg.search.world import TOP_SHARE

__all__ = ["RELATION_MODES", "PlacementTruth", "apply_relation_mode", "placement_truth", "uniform_shares"]

#: The relation modes of ``slim-fg search / bench --relations``.
RELATION_MODES: tuple[str, ...] = ("kb", "oracle", "misleading", "uniform")


@dataclass(frozen=True)
class PlacementTruth:
    """Where the target's placements really are (the scene's truth).

    Attributes
    ----------
    rooms : room classes of the scene (sorted; ``(NO_ROOM,)`` without rooms).
    supports : landmark classes of the scene (sorted).
    joint : (R, S + 1) share of the target's placements in a room of class r on a support of
        class c (last column: on no landmark).
    """

    rooms: tuple[str, ...]
    supports: tuple[str, ...]
    joint: NDArray[np.float64]

    @property
    def room_share(self) -> NDArray[np.float64]:
        """(R,) share of the placements per room class."""
        result: NDArray[np.float64] = self.joint.sum(axis=1)
        return result

    @property
    def support_share(self) -> NDArray[np.float64]:
        """(S,) share of the placements per landmark class."""
        result: NDArray[np.float64] = self.joint[:, :-1].sum(axis=0)
        return result


def placement_truth(scene: Scene, target: SceneObject) -> PlacementTruth:
    """The joint shares of ``target``'s placements over (room class, support class): those of
    every instance of its class when the scene holds several (all present at once)."""
    landmarks = scene.landmarks()
    supports = tuple(sorted({o.class_name for o in landmarks} - {target.class_name}))
    rooms = tuple(sorted({r.class_name for r in scene.rooms})) or (NO_ROOM,)
    class_of = {o.id: o.class_name for o in landmarks}
    instances = [o for o in scene.targets() if o.class_name == target.class_name] or [target]
    placements = [p for o in instances for p in o.placements if p.searchable] or list(
        target.placements
    )
    if not placements:
        raise SearchError(f"target {target.id!r} has no placements: no truth to read")
    joint = np.zeros((len(rooms), len(supports) + 1))
    centres = np.array([p.center for p in placements])
    room_index = scene.room_at(centres) if scene.rooms else np.full(len(placements), -1)
    for p, k in zip(placements, room_index):
        r = rooms.index(scene.rooms[int(k)].class_name) if k >= 0 else 0
        support = class_of.get(p.support or "")
        c = supports.index(support) if support in supports else len(supports)
        joint[r, c] += 1.0
    return PlacementTruth(rooms, supports, joint / joint.sum())


def _row(relation: Relation, share: float) -> NDArray[np.float64]:
    row = np.zeros(N_RELATIONS)
    row[relation] = share
    row[Relation.DISJOINT] += 1.0 - share
    return row


def _landmark_footprints(scene: Scene, room: str | None = None) -> dict[str, float]:
    """Landmark class -> the summed footprint area of its instances [m2] (those in a room of
    class ``room`` only, if given)."""
    area: dict[str, float] = {}
    for obj in scene.landmarks():
        if room is not None:
            k = scene.room_at(obj.box.center[None, :])[0] if scene.rooms else -1
            if room != NO_ROOM and not (k >= 0 and scene.rooms[int(k)].class_name == room):
                continue
        area[obj.class_name] = area.get(obj.class_name, 0.0) + float(obj.box.size[0] * obj.box.size[1])
    return area


def uniform_shares(scene: Scene, truth: PlacementTruth) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """What the uniform (UDS) prior puts on each landmark class and in each room class.

    Returns ``(support (S,), room (R,))``: :data:`~slim_fg.search.world.TOP_SHARE` times the
    class's share of the footprint area of all furniture boxes (landmarks and anonymous
    furniture), and the room class's share of the rooms' floor area (1 without rooms). Footprints
    stand for the observable tops the prior spreads over.
    """
    area = _landmark_footprints(scene)
    furniture = [float(o.box.size[0] * o.box.size[1]) for o in scene.obstacles if o.kind == "furniture"]
    total = sum(area.values()) + sum(furniture)
    support = np.array([TOP_SHARE * area.get(c, 0.0) / total if total > 0 else 0.0 for c in truth.supports])
    if truth.rooms == (NO_ROOM,):
        return support, np.ones(1)
    floor = {r: 0.0 for r in truth.rooms}
    for room in scene.rooms:
        floor[room.class_name] += room.area_m2
    room_total = sum(floor.values())
    room_share = np.array([floor[r] / room_total if room_total > 0 else 1.0 / len(floor) for r in truth.rooms])
    return support, room_share


def _room_centres(scene: Scene) -> dict[str, NDArray[np.float64]]:
    """Room class -> (n, 2) centroids of its rooms."""
    out: dict[str, list[NDArray[np.float64]]] = {}
    for room in scene.rooms:
        out.setdefault(room.class_name, []).append(room.centroid)
    return {c: np.array(v) for c, v in out.items()}


def _misleading_choice(scene: Scene, truth: PlacementTruth) -> tuple[str, str]:
    """(room class, landmark class) holding none of the placements (see the module doc)."""
    room_share = truth.room_share
    if truth.rooms == (NO_ROOM,):
        room = NO_ROOM
    else:
        empty = [r for r, s in zip(truth.rooms, room_share) if s == 0.0]
        true_room = truth.rooms[int(np.argmax(room_share))]
        centres = _room_centres(scene)
        pool = empty or [r for r in truth.rooms if r != true_room] or list(truth.rooms)

        def distance(r: str) -> float:
            a, b = centres[r], centres[true_room]
            return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)))

        room = max(pool, key=lambda r: (distance(r), r))  # farthest; ties by name
    support_share = truth.support_share
    wrong = [c for c, s in zip(truth.supports, support_share) if s == 0.0] or list(truth.supports)
    if not wrong:
        raise SearchError("the scene has no landmark class for a misleading relation")
    in_room, anywhere = _landmark_footprints(scene, room), _landmark_footprints(scene)
    area = {c: in_room.get(c, 0.0) for c in wrong}
    area_anywhere = {c: anywhere.get(c, 0.0) for c in wrong}
    pick = area if any(v > 0 for v in area.values()) else area_anywhere
    support = max(pick, key=lambda c: (pick[c], c))
    return room, support


def apply_relation_mode(
    mode: str,
    scene: Scene,
    target: SceneObject,
    marginals: InstanceMarginals | None,
) -> tuple[InstanceMarginals | None, PlacementPrior | None]:
    """The marginals and placement prior of ``mode`` (see the module docstring).

    ``marginals`` None (a method without context) stays None. Raises SearchError for an unknown
    mode.
    """
    if mode not in RELATION_MODES:
        raise SearchError(f"unknown relation mode {mode!r}; choose one of {', '.join(RELATION_MODES)}")
    if mode == "kb" or marginals is None:
        return marginals, marginals.placement if marginals is not None else None
    truth = placement_truth(scene, target)
    rows: dict[str, NDArray[np.float64]] = {}
    target_class = target.class_name
    if mode == "uniform":
        support_share, room_share = uniform_shares(scene, truth)
        rows.update({c: _row(Relation.ON, float(s)) for c, s in zip(truth.supports, support_share)})
        rows.update({r: _row(Relation.IN, float(s)) for r, s in zip(truth.rooms, room_share) if r != NO_ROOM})
        placement = PlacementPrior.uniform(truth.rooms, truth.supports)
    elif mode == "oracle":
        rows.update({c: _row(Relation.ON, float(s)) for c, s in zip(truth.supports, truth.support_share)})
        rows.update({r: _row(Relation.IN, float(s)) for r, s in zip(truth.rooms, truth.room_share) if r != NO_ROOM})
        room = truth.room_share
        on = truth.joint[:, :-1] / np.maximum(room, 1e-300)[:, None]
        placement = PlacementPrior(truth.rooms, truth.supports, room, np.minimum(on, 1.0), origin="oracle")
    else:  # misleading
        room_class, support_class = _misleading_choice(scene, truth)
        rows.update({c: _row(Relation.ON, float(c == support_class)) for c in truth.supports})
        rows.update({r: _row(Relation.IN, float(r == room_class)) for r in truth.rooms if r != NO_ROOM})
        room = np.array([float(r == room_class) for r in truth.rooms])
        table = np.zeros((len(truth.rooms), len(truth.supports)))
        table[truth.rooms.index(room_class), truth.supports.index(support_class)] = 1.0
        placement = PlacementPrior(truth.rooms, truth.supports, room, table, origin="misleading")
    classes = marginals.classes.with_rows(target_class, rows)
    return InstanceMarginals(classes, marginals.class_of, placement=placement), placement

