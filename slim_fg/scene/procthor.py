"""Import ProcTHOR houses (one house JSON, or a ``.jsonl`` / ``.jsonl.gz`` of them) as scenes.

A ProcTHOR house (Deitke et al., NeurIPS 2022) has ``rooms`` (``roomType``, ``floorPolygon``),
``walls`` (vertical polygons), ``doors`` / ``windows`` (a ``holePolygon`` on a wall), ``objects``
(``assetId``, ``position``, ``rotation`` in degrees) whose ``children`` are the small objects
standing on or in them, and ``metadata.agent`` (the start). Sizes and classes come from the asset
database (:func:`load_asset_database`, bundled in ``knowledge/procthor/``). The rules:

Frame
    Unity's left-handed, y-up frame maps to ours by ``(x, y, z)_unity -> (x, z, y)`` (as for
    VirtualHome): the top view is Unity's. ``rotation.y`` (degrees, clockwise seen from above)
    becomes ``yaw = -radians(rotation.y)``; an asset's ``boundingBox`` (x, y, z) becomes the box
    size ``(x, z, y)`` along the box's own axes; ``position`` is the box centre.
Rooms
    One room per ``rooms[]`` entry, its ``floorPolygon`` as the polygon, its ``roomType`` mapped
    to a vocabulary room class by ``knowledge/procthor_rooms.yaml``.
Walls, doors and windows
    A wall is listed once per room it bounds; each distinct segment becomes one box
    :data:`WALL_THICKNESS_M` thick centred on the segment, up to :data:`WALL_HEIGHT_M`. A door
    between two rooms cuts its ``holePolygon`` out of the wall (passable; the lintel above stays);
    a door to the outside stays shut (the robot stays inside). A window cuts its hole for sight
    only: the wall below the sill still blocks the robot.
Furniture
    Every top-level object is an oriented box (asset size, position, yaw). Its ``objectType``
    maps through ``knowledge/procthor_classes.yaml``: a fixed vocabulary class (``movable:
    false``) makes a landmark; anything else standing on the floor, at least
    :data:`MIN_OBSTACLE_HEIGHT_M` tall and :data:`MIN_OBSTACLE_AREA_M2` in footprint, an anonymous
    ``furniture`` obstacle (a floor lamp, a garbage can); the rest (paintings on walls) is dropped
    and counted.
Small objects (``children``)
    Each child stands on or in its parent, which is its ``support``; its room is the polygon it
    stands in. A child of a target class (default cup, laptop, coffee machine; Mug and Cup are
    both ``cup``) becomes a **target instance**: an object of its own with ``target: true`` and one
    placement (``origin: graph``). Several instances of one class are all present in every
    episode, the search ends at the first one detected, and the oracle path and the reference use
    the nearest (maps/README.md, "Several instances"). An instance no reachable pose can detect
    (inside a cabinet) is dropped from the targets with its reason and recorded as a small
    object. A child of a fixed class (a television on a stand, a microwave) becomes a landmark on
    its parent; every other mapped child is recorded under ``small_objects`` (placement
    statistics only). Children whose type maps to no class are counted, never invented.
Start pose
    ``metadata.agent``'s position and yaw where the robot's disk is free there, else the free
    cell nearest it in the largest free region (the scene's description says which).
Bad input
    A house that is not a JSON object, has no rooms, or has a room, wall or door that cannot be
    read raises :class:`SceneError` naming the file, the line and the field. An object with an
    unknown ``assetId`` or a non-finite position is skipped and counted
    (:attr:`ProcthorImport.skipped`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.scene.importing import (
    DroppedPlacement,
    PlacementTest,
    largest_free_region,
    undetectable_reasons,
    unique_id,
    unreachable_rooms,
)
from slim_fg.scene.model import (
    Box,
    Obstacle,
    Placement,
    RobotConfig,
    Room,
    Scene,
    SceneObject,
    SensorConfig,
    SmallObject,
)
from slim_fg.scene.procthor_files import (  # noqa: F401  (the reading half, re-exported)
    WALL_HEIGHT_M,
    WALL_THICKNESS_M,
    Asset,
    bundled_asset_database_path,
    class_tables,
    cut_holes,
    floor_point,
    list_field,
    load_asset_database,
    object_box,
    parse_house,
    read_houses,
    read_walls,
)
from slim_fg.vocabulary import Vocabulary, load_vocabulary

DEFAULT_TARGETS = ("cup", "laptop", "coffee machine")
#: The robot's radius written into imported houses [m]: ProcTHOR furnishes its houses for
#: AI2-THOR's agent, and between their furniture boxes a 0.3 m disk (the paper's Fetch) cannot
#: reach 96 of the 701 rooms of the 120 probe houses (54 houses), a 0.2 m disk 72 (45 houses)
#: (maps/README.md; measured on the probe houses only).
ROBOT_RADIUS_M = 0.2
#: Margin of the scene bounds around the rooms [m].
BOUNDS_MARGIN_M = 0.2
FLOOR_STANDING_M = 0.1
MIN_OBSTACLE_HEIGHT_M = 0.3
MIN_OBSTACLE_AREA_M2 = 0.04
#: ProcTHOR spawns small objects a few centimetres above their parent's top (the simulator's
#: physics lets them settle): a child at most this far above its parent's box is put down on it
#: [m]. Measured on the probe houses: 0.05-0.06 m.
SETTLE_GAP_M = 0.1
#: Classes whose asset box is cut down to where their children lie (:func:`_lowered`). On the
#: probe houses this keeps 341 target instances detectable instead of 296 (without it, 33 are
#: "inside bed" and 15 "inside sofa").
LOWERED_CLASSES = ("bed", "sofa")


# --- results -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ProcthorImport:
    """What :func:`import_procthor` made.

    Attributes
    ----------
    scene : the scene.
    dropped : target instances no reachable pose can detect (recorded as small objects).
    skipped : objects left out, counted by reason (``"unknown assetId"``, ``"non-finite
        position"``, ``"unmapped type Painting"`` ...).
    start_rule : how the start pose was chosen (also in the scene's description).
    unreachable_rooms : ids of rooms the robot cannot reach from the start (furniture closes
        their doors for its disk); their target instances fail the placement test.
    """

    scene: Scene
    dropped: tuple[DroppedPlacement, ...] = ()
    skipped: Counter[str] = field(default_factory=Counter)
    start_rule: str = ""
    unreachable_rooms: tuple[str, ...] = ()

    @property
    def n_placements(self) -> int:
        """Target instances plus small objects with a support (every placement of the home)."""
        return len(self.scene.targets()) + len(self.scene.small_objects)


# --- the import --------------------------------------------------------------------------------
def import_procthor(
    house: Mapping[str, Any],
    *,
    where: str = "<house>",
    name: str = "procthor",
    targets: Sequence[str] | None = None,
    vocabulary: Vocabulary | None = None,
    assets: Mapping[str, Asset] | None = None,
    sensor: SensorConfig | None = None,
    robot: RobotConfig | None = None,
    placement_test: PlacementTest | None = None,
    validate: bool = True,
) -> ProcthorImport:
    """Build a :class:`Scene` from one parsed ProcTHOR house (rules in the module doc).

    Parameters
    ----------
    house : the house JSON object.
    where : ``FILE:LINE`` for messages and the scene's ``source``.
    name : the scene name.
    targets : target classes (default cup, laptop, coffee machine); a class the house lacks is
        simply absent.
    vocabulary, assets : class vocabulary and asset database (default: the bundled ones).
    sensor, robot : settings.
    placement_test : which target instances a reachable pose can detect (``slim-fg scene
        import`` passes :func:`slim_fg.sim.sanity.placement_reasons`); None tests nothing.
    validate : run :func:`slim_fg.scene.scene_file.validate_scene` on the result.

    Raises
    ------
    SceneError
        The house has no rooms, a room / wall / door cannot be read, or (``validate``) the scene
        fails validation; the message names ``where`` and the field.
    """
    vocab = vocabulary or load_vocabulary()
    assets = assets if assets is not None else load_asset_database()
    class_map, room_map = class_tables()
    target_classes = [vocab.canonical(t) for t in (targets or DEFAULT_TARGETS)]
    sensor, robot = sensor or SensorConfig(), robot or RobotConfig(radius_m=ROBOT_RADIUS_M)
    skipped: Counter[str] = Counter()

    rooms_raw = list_field(house, "rooms", where)
    if not rooms_raw:
        raise SceneError(f"{where}: rooms: the house has no rooms")
    room_ids: set[str] = {c.replace(" ", "_") for c in target_classes}  # rooms differ from those
    used: set[str] = set()  # object and obstacle ids
    rooms: list[Room] = []
    for i, entry in enumerate(rooms_raw):
        field_ = f"{where}: rooms[{i}]"
        room_type = entry.get("roomType") if isinstance(entry, dict) else None
        if room_type not in room_map:
            raise SceneError(
                f"{field_}.roomType: {room_type!r} is not in knowledge/procthor_rooms.yaml "
                f"(known: {', '.join(sorted(room_map))})"
            )
        polygon = np.array(
            [
                floor_point(p, f"{field_}.floorPolygon")
                for p in list_field(entry, "floorPolygon", field_)
            ]
        )
        if len(polygon) < 3:
            raise SceneError(f"{field_}.floorPolygon: needs at least 3 points")
        cls = vocab.canonical(room_map[str(room_type)])
        rooms.append(
            Room(unique_id(cls.replace(" ", "_"), room_ids), cls, polygon, 0.0, WALL_HEIGHT_M)
        )
    everything = np.vstack([r.polygon for r in rooms])
    lo_xy, hi_xy = (
        everything.min(axis=0) - BOUNDS_MARGIN_M,
        everything.max(axis=0) + BOUNDS_MARGIN_M,
    )

    segments, wall_ids = read_walls(house, where)
    cut_holes(house, where, segments, wall_ids)
    obstacles = [o for k, wall in enumerate(segments.values()) for o in wall.boxes(f"wall_{k}")]
    used |= {r.id for r in rooms} | {o.id for o in obstacles}

    landmarks: list[SceneObject] = []
    children: list[tuple[Mapping[str, Any], str | None, Box | None]] = []
    for entry in list_field(house, "objects", where):
        built = _furniture(entry, assets, class_map, vocab, skipped, used)
        if isinstance(built, SceneObject) and built.class_name in LOWERED_CLASSES:
            built = replace(built, box=_lowered(built.box, entry.get("children") or [], assets))
        if built is None:
            parent_id, parent_box = None, None
        else:
            if isinstance(built, Obstacle):
                obstacles.append(built)
            else:
                landmarks.append(built)
            parent_id, parent_box = built.id, built.box
        for child in entry.get("children", []) or []:
            children.append((child, parent_id, parent_box))

    from slim_fg.scene.validation import rests_on

    instances: dict[str, list[tuple[SceneObject, str]]] = {c: [] for c in target_classes}
    small: list[SmallObject] = []
    for child, parent_id, parent_box in children:
        asset = assets.get(str(child.get("assetId")))
        if asset is None:
            skipped["unknown assetId"] += 1
            continue
        box = object_box(child, asset)
        if box is None:
            skipped["non-finite position"] += 1
            continue
        mapped = class_map.get(asset.object_type)
        if mapped is None:
            skipped[f"unmapped type {asset.object_type}"] += 1
            continue
        cls = vocab.canonical(mapped)
        if parent_box is not None and 0.0 < box.z_min - parent_box.z_max <= SETTLE_GAP_M:
            box = box.moved_to(
                box.center - np.array([0.0, 0.0, box.z_min - parent_box.z_max]), box.yaw
            )
        support = parent_id if parent_box is not None and rests_on(box, parent_box) else None
        if cls not in instances and vocab.get(cls).movable:  # a record: its parent, as given
            position = box.center - np.array([0.0, 0.0, box.size[2] / 2])
            small.append(SmallObject(cls, position, parent_id))
            continue
        if parent_id is not None and support is None:  # above its parent's top: a record only
            skipped["kept as a small object: not resting on its parent's box"] += 1
            small.append(
                SmallObject(cls, box.center - np.array([0.0, 0.0, box.size[2] / 2]), parent_id)
            )
            continue
        if cls in instances:
            obj = SceneObject(
                id=unique_id(cls.replace(" ", "_"), used),
                class_name=cls,
                box=box,
                is_target=True,
                placements=(
                    Placement(center=box.center, yaw=box.yaw, support=support, origin="graph"),
                ),
            )
            instances[cls].append((obj, str(child.get("id", ""))))
        else:
            landmarks.append(
                SceneObject(
                    id=unique_id(cls.replace(" ", "_"), used),
                    class_name=cls,
                    box=box,
                    support=support,
                )
            )

    top = max([WALL_HEIGHT_M] + [o.box.z_max for o in landmarks] + [o.box.z_max for o in obstacles])
    scene = Scene(
        name=name,
        source=f"procthor:{where}",
        bounds_min=np.array([lo_xy[0], lo_xy[1], 0.0]),
        bounds_max=np.array([hi_xy[0], hi_xy[1], round(top + 0.01, 3)]),
        obstacles=tuple(obstacles),
        rooms=tuple(rooms),
        objects=tuple(landmarks),
        sensor=sensor,
        robot=robot,
    )
    start, rule = _start_pose(scene, house)
    scene = replace(
        scene,
        start_pose=start,
        description=f"Imported from ProcTHOR house {where} by slim-fg. Start pose: {rule}.",
    )
    cut_off = unreachable_rooms(scene)  # doors are explicit here: no wall is opened

    kept: list[SceneObject] = []
    dropped: list[DroppedPlacement] = []
    for cls in target_classes:
        for index, (obj, source_id) in enumerate(instances[cls]):
            reasons = undetectable_reasons(
                scene, obj.id, cls, obj.box.size, obj.placements, placement_test
            )
            if reasons[0]:
                p = obj.placements[0]
                dropped.append(
                    DroppedPlacement(obj.id, index, source_id, p.center, p.support, reasons[0])
                )
                small.append(
                    SmallObject(
                        cls, obj.box.center - np.array([0.0, 0.0, obj.box.size[2] / 2]), p.support
                    )
                )
            else:
                kept.append(obj)
    scene = replace(scene, objects=scene.objects + tuple(kept), small_objects=tuple(small))
    if validate:
        from slim_fg.scene.scene_file import validate_scene

        validate_scene(scene, vocab, source=where)
    return ProcthorImport(scene, tuple(dropped), skipped, rule, tuple(cut_off))


def _lowered(box: Box, children: Sequence[Any], assets: Mapping[str, Asset]) -> Box:
    """A bed's or sofa's box cut down to the surface its children lie on (the mattress, the
    seat), when they lie inside it: the box of the whole asset (headboard, backrest) would hide
    a laptop on a bed from every view. Unchanged without such a child."""
    rests = []
    for child in children:
        asset = assets.get(str(child.get("assetId"))) if isinstance(child, dict) else None
        child_box = object_box(child, asset) if asset is not None else None
        if child_box is not None and box.z_min + 0.1 < child_box.z_min < box.z_max - 0.05:
            rests.append(child_box.z_min)
    if not rests:
        return box
    top = min(rests)
    center = np.array([box.center[0], box.center[1], (box.z_min + top) / 2])
    return Box(
        center=center, size=np.array([box.size[0], box.size[1], top - box.z_min]), yaw=box.yaw
    )


def _furniture(
    entry: Any,
    assets: Mapping[str, Asset],
    class_map: Mapping[str, str | None],
    vocab: Vocabulary,
    skipped: Counter[str],
    used: set[str],
) -> SceneObject | Obstacle | None:
    """A top-level object as a landmark, an anonymous furniture obstacle, or None (counted)."""
    asset = assets.get(str(entry.get("assetId"))) if isinstance(entry, dict) else None
    if asset is None:
        skipped["unknown assetId"] += 1
        return None
    box = object_box(entry, asset)
    if box is None:
        skipped["non-finite position"] += 1
        return None
    mapped = class_map.get(asset.object_type)
    info = vocab.get(mapped) if mapped is not None else None
    if info is not None and info.category == "object" and not info.movable:
        return SceneObject(
            id=unique_id(info.name.replace(" ", "_"), used), class_name=info.name, box=box
        )
    if (
        box.z_min < FLOOR_STANDING_M
        and box.size[2] >= MIN_OBSTACLE_HEIGHT_M
        and box.size[0] * box.size[1] >= MIN_OBSTACLE_AREA_M2
    ):
        base = asset.object_type.lower()
        return Obstacle(id=unique_id(base, used), box=box, kind="furniture")
    skipped[f"not floor-standing, no fixed class: {asset.object_type}"] += 1
    return None


def _start_pose(scene: Scene, house: Mapping[str, Any]) -> tuple[tuple[float, float, float], str]:
    """The house's agent pose where the robot fits there, else the free cell nearest it in the
    largest free region (or, without an agent, nearest the largest room's centroid)."""
    agent = (
        house.get("metadata", {}).get("agent") if isinstance(house.get("metadata"), dict) else None
    )
    yaw = 0.0
    origin: NDArray[np.float64] | None = None
    if isinstance(agent, dict):
        try:
            origin = floor_point(agent["position"], "metadata.agent.position")
            yaw = math.remainder(
                math.pi / 2 - math.radians(float(agent["rotation"]["y"])), 2 * math.pi
            )
        except (KeyError, TypeError, ValueError, SceneError):
            origin = None
    space, largest = largest_free_region(scene)
    if origin is None:
        biggest = max(scene.rooms, key=lambda r: r.area_m2)
        origin, yaw = biggest.centroid, 0.0
        what = (
            "no agent pose in the file: the free cell nearest the centroid of "
            f"{biggest.id}, the largest room"
        )
    else:
        what = (
            "the free cell nearest the house's agent pose (metadata.agent; the robot's disk "
            "does not fit there)"
        )
    ij = np.floor((origin - scene.bounds_min[:2]) / space.resolution).astype(int)
    if (
        np.all(ij >= 0)
        and np.all(ij < np.array(space.free.shape))
        and largest[ij[0], ij[1]]
        and what.startswith("the free cell nearest the house's")
    ):
        return (
            round(float(origin[0]), 3),
            round(float(origin[1]), 3),
            round(yaw, 4),
        ), "the house's agent pose (metadata.agent)"
    cells = space.cell_centers(largest)
    nearest = cells[int(np.argmin(np.linalg.norm(cells - origin, axis=1)))]
    return (round(float(nearest[0]), 3), round(float(nearest[1]), 3), round(yaw, 4)), what
