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

import gzip
import json
import math
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.paths import knowledge_dir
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
from slim_fg.vocabulary import Vocabulary, load_vocabulary

DEFAULT_TARGETS = ("cup", "laptop", "coffee machine")
WALL_THICKNESS_M = 0.1
WALL_HEIGHT_M = 2.5
#: The robot's radius written into imported houses [m]: ProcTHOR furnishes its houses for
#: AI2-THOR's agent, and between their furniture boxes a 0.3 m disk (the paper's Fetch) is shut
#: out of some room in 72 of the 150 shared houses; a 0.2 m disk in 55 (docs/world.md).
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
#: Classes whose asset box is cut down to where their children lie (:func:`_lowered`).
LOWERED_CLASSES = ("bed", "sofa")
#: Wall pieces shorter than this along the wall are left out (slivers beside a hole) [m].
MIN_PIECE_M = 0.02


# --- inputs ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Asset:
    """One asset of the database: its AI2-THOR type and box size (Unity x, y, z) [m]."""

    object_type: str
    size_xyz: tuple[float, float, float]


def bundled_asset_database_path() -> Path:
    """``knowledge/procthor/asset-database.json.gz`` (Apache-2.0, see its README)."""
    return knowledge_dir() / "procthor" / "asset-database.json.gz"


@lru_cache(maxsize=4)
def load_asset_database(path: str | None = None) -> Mapping[str, Asset]:
    """assetId -> :class:`Asset` from ProcTHOR's ``asset-database.json(.gz)``
    (``{objectType: [{assetId, boundingBox: {x, y, z}, ...}, ...]}``)."""
    where = Path(path) if path is not None else bundled_asset_database_path()
    try:
        with gzip.open(where, "rt") if where.suffix == ".gz" else where.open() as handle:
            raw = json.load(handle)
        assets = {}
        for object_type, entries in raw.items():
            for entry in entries:
                box = entry["boundingBox"]
                assets[str(entry["assetId"])] = Asset(
                    str(object_type), (float(box["x"]), float(box["y"]), float(box["z"]))
                )
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise SceneError(f"{where}: not a ProcTHOR asset database: {exc}") from None
    return assets


@lru_cache(maxsize=1)
def _class_tables() -> tuple[Mapping[str, str | None], Mapping[str, str]]:
    classes = yaml.safe_load((knowledge_dir() / "procthor_classes.yaml").read_text())["classes"]
    rooms = yaml.safe_load((knowledge_dir() / "procthor_rooms.yaml").read_text())["rooms"]
    return dict(classes), dict(rooms)


def read_houses(path: str | Path) -> Iterator[tuple[int, str]]:
    """``(line number, text)`` of each house of a ``.json`` (one house, line 1) or a ``.jsonl``
    / ``.jsonl.gz`` (one house a line; blank lines skipped). Numbers are 1-based."""
    where = Path(path)
    name = where.name.lower()
    opener = gzip.open if name.endswith(".gz") else open
    try:
        with opener(where, "rt", encoding="utf-8") as handle:  # type: ignore[operator]
            if name.endswith(".json") or name.endswith(".json.gz"):
                yield 1, handle.read()
                return
            for number, line in enumerate(handle, start=1):
                if line.strip():
                    yield number, line
    except (OSError, UnicodeDecodeError, EOFError) as exc:
        raise SceneError(f"{where}: cannot read houses: {exc}") from None


def parse_house(text: str, where: str) -> Mapping[str, Any]:
    """The house object of one line (``where`` = ``FILE:LINE`` for messages)."""
    try:
        house = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SceneError(f"{where}: not JSON ({exc.msg} at column {exc.colno})") from None
    if not isinstance(house, dict):
        raise SceneError(f"{where}: a house must be a JSON object, got {type(house).__name__}")
    return house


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


# --- geometry ----------------------------------------------------------------------------------
def _xz(point: Any, where: str) -> NDArray[np.float64]:
    try:
        xy = np.array([float(point["x"]), float(point["z"])])
    except (KeyError, TypeError, ValueError):
        raise SceneError(f"{where}: expected a point {{x, y, z}}, got {point!r}") from None
    if not np.all(np.isfinite(xy)):
        raise SceneError(f"{where}: non-finite coordinates {point!r}")
    return xy


def _object_box(entry: Mapping[str, Any], asset: Asset) -> Box | None:
    """The object's box in our frame, or None when its position or rotation is not finite."""
    try:
        p = entry["position"]
        center = np.array([float(p["x"]), float(p["z"]), float(p["y"])])
        angle = float(entry.get("rotation", {}).get("y", 0.0))
    except (KeyError, TypeError, ValueError, AttributeError):
        return None
    if not (np.all(np.isfinite(center)) and math.isfinite(angle)):
        return None
    sx, sy, sz = asset.size_xyz
    yaw = math.remainder(-math.radians(angle), 2 * math.pi)
    if abs(math.remainder(yaw, math.pi / 2)) < 1e-6:  # quarter turns: an axis-aligned box
        quarter = round(yaw / (math.pi / 2)) % 2
        size = (sz, sx, sy) if quarter else (sx, sz, sy)
        return Box(center=center, size=np.array(size))
    return Box(center=center, size=np.array([sx, sz, sy]), yaw=yaw)


@dataclass
class _Wall:
    """One wall segment from ``a`` to ``b`` [m], with the holes cut into it (along, from ``a``)."""

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    height: float
    doors: list[tuple[float, float, float]] = field(default_factory=list)  # (t0, t1, top)
    windows: list[tuple[float, float, float, float]] = field(default_factory=list)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.b - self.a))

    def boxes(self, wall_id: str) -> list[Obstacle]:
        """The wall as boxes: full-height pieces between holes, lintels, sills."""
        cuts = sorted([(t0, t1) for t0, t1, _ in self.doors] + [(w[0], w[1]) for w in self.windows])
        pieces: list[tuple[float, float, float, float]] = []  # (t0, t1, z0, z1)
        t = 0.0
        for t0, t1 in cuts:
            if t0 > t:
                pieces.append((t, t0, 0.0, self.height))
            t = max(t, t1)
        if self.length > t:
            pieces.append((t, self.length, 0.0, self.height))
        for t0, t1, top in self.doors:
            if top < self.height:
                pieces.append((t0, t1, top, self.height))
        for t0, t1, sill, top in self.windows:
            if sill > 0.0:
                pieces.append((t0, t1, 0.0, sill))
            if top < self.height:
                pieces.append((t0, t1, top, self.height))
        direction = (self.b - self.a) / max(self.length, 1e-9)
        yaw = math.atan2(direction[1], direction[0])
        out = []
        for k, (t0, t1, z0, z1) in enumerate(pieces):
            full = t0 <= 0.0 and t1 >= self.length  # whole length: reach into the corners
            lo = t0 - (WALL_THICKNESS_M / 2 if t0 <= 0.0 else 0.0)
            hi = t1 + (WALL_THICKNESS_M / 2 if t1 >= self.length else 0.0)
            if hi - lo < MIN_PIECE_M or z1 - z0 < MIN_PIECE_M:
                continue
            mid = self.a + direction * (lo + hi) / 2
            along, across = hi - lo, WALL_THICKNESS_M
            if abs(direction[0]) < 1e-9 or abs(direction[1]) < 1e-9:  # axis-aligned
                size = (along, across) if abs(direction[0]) > 0.5 else (across, along)
                box = Box(np.array([mid[0], mid[1], (z0 + z1) / 2]), np.array([*size, z1 - z0]))
            else:
                box = Box(
                    np.array([mid[0], mid[1], (z0 + z1) / 2]),
                    np.array([along, across, z1 - z0]),
                    yaw=yaw,
                )
            out.append(Obstacle(id=wall_id if full else f"{wall_id}_{k}", box=box, kind="wall"))
        return out


def _segment_key(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[float, ...]:
    ends = sorted([tuple(np.round(a, 3)), tuple(np.round(b, 3))])
    return (*ends[0], *ends[1])


def _read_walls(
    house: Mapping[str, Any], where: str
) -> tuple[
    dict[tuple[float, ...], _Wall], dict[str, tuple[tuple[float, ...], NDArray[np.float64]]]
]:
    """Distinct wall segments, and each wall id -> (segment key, its polygon's first point)."""
    segments: dict[tuple[float, ...], _Wall] = {}
    by_id: dict[str, tuple[tuple[float, ...], NDArray[np.float64]]] = {}
    for i, wall in enumerate(_list(house, "walls", where)):
        field_ = f"{where}: walls[{i}]"
        try:
            polygon = wall["polygon"]
            wid = str(wall["id"])
            heights = [float(p["y"]) for p in polygon]
        except (KeyError, TypeError, ValueError):
            raise SceneError(f"{field_}: expected an id and a polygon of points") from None
        points = [_xz(p, f"{field_}.polygon") for p in polygon]
        distinct: list[NDArray[np.float64]] = []
        for p in points:
            if not any(np.allclose(p, q, atol=1e-4) for q in distinct):
                distinct.append(p)
        if len(distinct) != 2 or not np.all(np.isfinite(heights)):
            raise SceneError(
                f"{field_}.polygon: a wall is a vertical rectangle over two floor points"
            )
        a, b = distinct
        key = _segment_key(a, b)
        if key not in segments:
            start, end = (a, b) if tuple(np.round(a, 3)) <= tuple(np.round(b, 3)) else (b, a)
            segments[key] = _Wall(start, end, min(max(heights), WALL_HEIGHT_M))
        by_id[wid] = (key, points[0])
    return segments, by_id


def _cut_holes(
    house: Mapping[str, Any],
    where: str,
    segments: dict[tuple[float, ...], _Wall],
    by_id: Mapping[str, tuple[tuple[float, ...], NDArray[np.float64]]],
) -> None:
    """Cut each door's and window's hole into its wall (``holePolygon``: x along the wall from
    the wall polygon's first point, y up from the floor)."""
    for kind in ("doors", "windows"):
        for i, hole in enumerate(_list(house, kind, where)):
            field_ = f"{where}: {kind}[{i}]"
            try:
                wall_id = str(hole["wall0"])
                corners = hole["holePolygon"]
                xs = sorted(float(c["x"]) for c in corners)
                ys = sorted(float(c["y"]) for c in corners)
                walls = (str(hole["wall0"]), str(hole.get("wall1", "")))
            except (KeyError, TypeError, ValueError):
                raise SceneError(
                    f"{field_}: expected wall0 and a holePolygon of two corners"
                ) from None
            if wall_id not in by_id:
                raise SceneError(f"{field_}.wall0: no wall {wall_id!r}")
            if not np.all(np.isfinite(xs + ys)):
                raise SceneError(f"{field_}.holePolygon: non-finite coordinates")
            key, first = by_id[wall_id]
            wall = segments[key]
            t0, t1 = xs[0], xs[-1]
            if not np.allclose(first, wall.a, atol=1e-3):  # measured from the other end
                t0, t1 = wall.length - t1, wall.length - t0
            t0, t1 = max(t0, 0.0), min(t1, wall.length)
            if t1 <= t0:
                continue
            if kind == "doors":
                if any("exterior" in w for w in walls):
                    continue  # to the outside: shut
                wall.doors.append((t0, t1, ys[-1]))
            else:
                wall.windows.append((t0, t1, max(ys[0], 0.0), ys[-1]))


def _list(house: Mapping[str, Any], key: str, where: str) -> Sequence[Any]:
    value = house.get(key, [])
    if not isinstance(value, list):
        raise SceneError(f"{where}: {key}: expected a list, got {type(value).__name__}")
    return value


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
    class_map, room_map = _class_tables()
    target_classes = [vocab.canonical(t) for t in (targets or DEFAULT_TARGETS)]
    sensor, robot = sensor or SensorConfig(), robot or RobotConfig(radius_m=ROBOT_RADIUS_M)
    skipped: Counter[str] = Counter()

    rooms_raw = _list(house, "rooms", where)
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
            [_xz(p, f"{field_}.floorPolygon") for p in _list(entry, "floorPolygon", field_)]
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

    segments, wall_ids = _read_walls(house, where)
    _cut_holes(house, where, segments, wall_ids)
    obstacles = [o for k, wall in enumerate(segments.values()) for o in wall.boxes(f"wall_{k}")]
    used |= {r.id for r in rooms} | {o.id for o in obstacles}

    landmarks: list[SceneObject] = []
    support_of: dict[str, str] = {}  # ProcTHOR object id -> the scene id it became
    children: list[tuple[Mapping[str, Any], str | None, Box | None]] = []
    for i, entry in enumerate(_list(house, "objects", where)):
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
            support_of[str(entry.get("id", i))] = built.id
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
        box = _object_box(child, asset)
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
            small.append(SmallObject(cls, box.center - np.array([0.0, 0.0, box.size[2] / 2]), parent_id))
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
        child_box = _object_box(child, asset) if asset is not None else None
        if child_box is not None and box.z_min + 0.1 < child_box.z_min < box.z_max - 0.05:
            rests.append(child_box.z_min)
    if not rests:
        return box
    top = min(rests)
    center = np.array([box.center[0], box.center[1], (box.z_min + top) / 2])
    return Box(center=center, size=np.array([box.size[0], box.size[1], top - box.z_min]), yaw=box.yaw)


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
    box = _object_box(entry, asset)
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
            origin = _xz(agent["position"], "metadata.agent.position")
            yaw = math.remainder(
                math.pi / 2 - math.radians(float(agent["rotation"]["y"])), 2 * math.pi
            )
        except (KeyError, TypeError, ValueError, SceneError):
            origin = None
    space, largest = largest_free_region(scene)
    if origin is None:
        biggest = max(scene.rooms, key=lambda r: r.area_m2)
        origin, yaw = biggest.centroid, 0.0
        what = f"no agent pose in the file: the free cell nearest the centroid of {biggest.id}, the largest room"
    else:
        what = "the free cell nearest the house's agent pose (metadata.agent; the robot's disk does not fit there)"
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
