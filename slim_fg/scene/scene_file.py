"""Scene files (``maps/*.yaml``): load with validation, save atomically.

The schema is documented in ``maps/README.md``. In short (metres, radians, z up, world frame)::

    schema_version: 1
    name: apartment
    bounds: {min: [x, y, z], max: [x, y, z]}
    wall_height: 2.5                       # default top of walls given with 2-D min/max
    start_pose: {x: 4.5, y: -2.0, yaw: 1.57}
    sensor: {...SensorConfig fields...}
    robot: {...RobotConfig fields...}
    walls:      [{id, min: [x, y], max: [x, y]}, ...]          # kind "wall"
    obstacles:  [{id, kind, position: [x, y, z], size: [...], yaw}, ...]
    rooms:      [{id, class, polygon: [[x, y], ...]}, ...]     # or min/max rectangle
    objects:
      - {id: sofa, class: sofa, position: [x, y, z], size: [sx, sy, sz], yaw: 0}
      - {id: cup, class: cup, target: true,
         placements: [{position: [x, y, z], yaw: 0, support: counter}, ...]}
        # a placement may say ``searchable: false``: kept for the record, skipped by the benchmark;
        # ``origin: graph | added`` says where an imported one comes from (default: authored)

An object's ``position`` is the centre of its box's *bottom face* (where it stands); sizes default
to the vocabulary's ``size_m``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from slim_fg.errors import SceneError, VocabularyError
from slim_fg.io_utils import atomic_write, open_text
from slim_fg.scene.model import (
    OBSTACLE_KINDS,
    PLACEMENT_ORIGINS,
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

SCHEMA_VERSION = 1
DEFAULT_WALL_HEIGHT_M = 2.5

_TOP_KEYS = {
    "schema_version",
    "name",
    "description",
    "bounds",
    "wall_height",
    "start_pose",
    "sensor",
    "robot",
    "walls",
    "obstacles",
    "rooms",
    "objects",
    "small_objects",
}
_BOX_KEYS = {"min", "max", "z", "position", "center", "size", "yaw"}
_OBSTACLE_KEYS = _BOX_KEYS | {"id", "kind", "note"}
_ROOM_KEYS = {"id", "class", "polygon", "min", "max", "z_min", "z_max"}
_OBJECT_KEYS = _BOX_KEYS | {"id", "class", "target", "placements", "mesh", "support", "note"}
_SMALL_OBJECT_KEYS = {"class", "position", "support"}
_PLACEMENT_KEYS = {"position", "center", "yaw", "support", "searchable", "origin", "note"}


LineFinder = Callable[[str], "int | None"]

#: YAML's safe loader, libyaml's C one where PyYAML has it (the same documents, 7x faster on an
#: imported 10-room house; the pure-Python one took 0.5 s).
_SAFE_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

_FIELD_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def _line_finder(text: str) -> LineFinder:
    """A function giving the 1-based line of a field path (``objects[3] (sofa).class``) in
    ``text``, or of the deepest part of the path that exists; None if none does."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        root = None

    def line_of(field: str) -> int | None:
        node = root
        if node is None:
            return None
        line = None
        for name, index in _FIELD_TOKEN.findall(re.sub(r" \([^)]*\)", "", field)):
            child = None
            if name and isinstance(node, yaml.MappingNode):
                child = next((v for k, v in node.value if getattr(k, "value", None) == name), None)
            elif index and isinstance(node, yaml.SequenceNode) and int(index) < len(node.value):
                child = node.value[int(index)]
            if child is None:
                break
            node = child
            line = node.start_mark.line + 1
        return line

    return line_of


def _where(source: str, field: str, line_of: LineFinder | None) -> str:
    line = line_of(field) if line_of is not None else None
    return f"{source}:{line}" if line is not None else source


#: Largest magnitude of any number in a scene file (metres, seconds, rates): beyond it products
#: of coordinates overflow and nothing physical is described.
MAX_NUMBER = 1e9

class _Reader:
    """Field access that raises :class:`SceneError` naming the file, line and field path."""

    def __init__(self, source: str, line_of: LineFinder | None = None) -> None:
        self.source = source
        self.line_of = line_of

    def error(self, field: str, message: str) -> SceneError:
        return SceneError(f"{_where(self.source, field, self.line_of)}: {field}: {message}")

    def mapping(self, value: Any, field: str, allowed: set[str] | None = None) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.error(field, f"expected a mapping, got {type(value).__name__}")
        if allowed is not None:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.error(field, f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")
        return value

    def sequence(self, value: Any, field: str) -> Sequence[Any]:
        if value is None:
            return ()
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise self.error(field, f"expected a list, got {type(value).__name__}")
        return value

    def number(self, value: Any, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(field, f"expected a number, got {value!r}")
        if not math.isfinite(value):
            raise self.error(field, f"expected a finite number, got {value!r}")
        if abs(value) > MAX_NUMBER:
            raise self.error(field, f"expected a number within +-{MAX_NUMBER:g}, got {value!r}")
        return float(value)

    def vector(self, value: Any, field: str, lengths: tuple[int, ...]) -> np.ndarray:
        items = self.sequence(value, field)
        if len(items) not in lengths:
            raise self.error(
                field, f"expected {' or '.join(map(str, lengths))} numbers, got {value!r}"
            )
        return np.array([self.number(v, f"{field}[{i}]") for i, v in enumerate(items)])

    def text(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.error(field, f"expected a non-empty string, got {value!r}")
        return value.strip()


def _parse_box(
    r: _Reader,
    entry: Mapping[str, Any],
    field: str,
    default_size: Sequence[float] | None,
    default_height: float,
) -> Box:
    """A box from ``min``/``max`` (axis-aligned) or ``position``/``center`` + ``size`` + ``yaw``."""
    if "min" in entry or "max" in entry:
        if "min" not in entry or "max" not in entry:
            raise r.error(field, "give both 'min' and 'max'")
        lo = r.vector(entry["min"], f"{field}.min", (2, 3))
        hi = r.vector(entry["max"], f"{field}.max", (2, 3))
        if len(lo) != len(hi):
            raise r.error(field, "'min' and 'max' must have the same length")
        if len(lo) == 2:
            z = r.vector(entry.get("z", [0.0, default_height]), f"{field}.z", (2,))
            lo, hi = np.append(lo, z[0]), np.append(hi, z[1])
        if np.any(hi <= lo):
            raise r.error(
                field, f"'max' {hi.tolist()} must exceed 'min' {lo.tolist()} on every axis"
            )
        if "yaw" in entry and float(entry["yaw"]) != 0.0:
            raise r.error(f"{field}.yaw", "min/max boxes are axis-aligned; use position/size/yaw")
        return Box(center=(lo + hi) / 2, size=hi - lo, yaw=0.0)
    if "size" in entry:
        size = r.vector(entry["size"], f"{field}.size", (3,))
    elif default_size is not None:
        size = np.asarray(default_size, dtype=np.float64)
    else:
        raise r.error(field, "give 'size' (or 'min' and 'max')")
    if np.any(size <= 0):
        raise r.error(f"{field}.size", f"sizes must be positive, got {size.tolist()}")
    yaw = r.number(entry.get("yaw", 0.0), f"{field}.yaw")
    if "position" in entry:
        base = r.vector(entry["position"], f"{field}.position", (3,))
        center = base + np.array([0.0, 0.0, size[2] / 2])
    elif "center" in entry:
        center = r.vector(entry["center"], f"{field}.center", (3,))
    else:
        raise r.error(field, "give 'position' (bottom centre), 'center', or 'min' and 'max'")
    return Box(center=center, size=size, yaw=yaw)


def _parse_class(r: _Reader, vocab: Vocabulary, value: Any, field: str, category: str) -> str:
    phrase = r.text(value, field)
    try:
        info = vocab.get(phrase)
    except VocabularyError as exc:
        raise r.error(field, str(exc)) from None
    if info.category != category:
        raise r.error(field, f"{phrase!r} is a {info.category} class, expected a {category} class")
    return info.name


def _parse_config(r: _Reader, value: Any, field: str, cls: type) -> Any:
    if value is None:
        return cls()
    allowed = {f.name for f in dataclasses.fields(cls)}
    entry = r.mapping(value, field, allowed)
    kwargs: dict[str, Any] = {}
    for key, item in entry.items():
        if key == "range_by_size_m":
            kwargs[key] = {
                str(k): r.number(v, f"{field}.{key}.{k}")
                for k, v in r.mapping(item, f"{field}.{key}").items()
            }
        elif key in ("image_width_px", "image_height_px", "occlusion_samples"):
            kwargs[key] = int(r.number(item, f"{field}.{key}"))
        else:
            kwargs[key] = r.number(item, f"{field}.{key}")
    try:
        return cls(**kwargs)
    except ValueError as exc:
        raise r.error(field, str(exc)) from None


def scene_from_dict(
    data: Any,
    source: str = "<scene>",
    vocabulary: Vocabulary | None = None,
    *,
    validate: bool = True,
    line_of: LineFinder | None = None,
) -> Scene:
    """Build (and by default validate) a :class:`Scene` from parsed YAML.

    Parameters
    ----------
    data : the parsed document (see ``maps/README.md``).
    source : file name used in error messages.
    vocabulary : class vocabulary (default: the bundled one).
    validate : run :func:`slim_fg.scene.validation.scene_problems` and raise on the first problems.
    line_of : maps a field path to its line in the file (``load_scene`` supplies it), for messages.

    Raises
    ------
    SceneError
        1. a field is missing, of the wrong type or an unknown key;
        2. a class is not in the vocabulary, or of the wrong category;
        3. (``validate``) something lies outside the bounds, furniture overlaps a wall, a
           placement does not rest on its support, or the start pose collides. Whether every
           placement can be detected needs the ray-cast detector: ``slim-fg scene check`` runs
           :func:`slim_fg.sim.sanity.placement_detectability`.
        The message names the file, the line where known, and the field, e.g.
        ``maps/x.yaml:41: objects[3] (sofa).class: unknown class ...``.
    """
    vocab = vocabulary or load_vocabulary()
    r = _Reader(source, line_of)
    doc = r.mapping(data, "<top level>", _TOP_KEYS)
    version = doc.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION:
        raise r.error(
            "schema_version", f"unsupported version {version!r} (expected {SCHEMA_VERSION})"
        )
    name = r.text(doc.get("name", Path(source).stem), "name")
    if "bounds" not in doc:
        raise r.error("bounds", "missing")
    bounds = r.mapping(doc["bounds"], "bounds", {"min", "max"})
    lo = r.vector(bounds.get("min"), "bounds.min", (3,))
    hi = r.vector(bounds.get("max"), "bounds.max", (3,))
    if np.any(hi <= lo):
        raise r.error("bounds", f"max {hi.tolist()} must exceed min {lo.tolist()}")
    wall_height = r.number(doc.get("wall_height", min(DEFAULT_WALL_HEIGHT_M, hi[2])), "wall_height")

    obstacles: list[Obstacle] = []
    for key, default_kind in (("walls", "wall"), ("obstacles", "obstacle")):
        for i, item in enumerate(r.sequence(doc.get(key), key)):
            field = f"{key}[{i}]"
            entry = r.mapping(item, field, _OBSTACLE_KEYS)
            oid = r.text(entry.get("id", f"{key}_{i}"), f"{field}.id")
            kind = entry.get("kind", default_kind)
            if kind not in OBSTACLE_KINDS:
                raise r.error(
                    f"{field}.kind", f"must be one of {list(OBSTACLE_KINDS)}, got {kind!r}"
                )
            box = _parse_box(r, entry, f"{field} ({oid})", None, wall_height)
            obstacles.append(Obstacle(id=oid, box=box, kind=kind))

    rooms: list[Room] = []
    for i, item in enumerate(r.sequence(doc.get("rooms"), "rooms")):
        field = f"rooms[{i}]"
        entry = r.mapping(item, field, _ROOM_KEYS)
        rid = r.text(entry.get("id", f"room_{i}"), f"{field}.id")
        cls = _parse_class(r, vocab, entry.get("class"), f"{field} ({rid}).class", "room")
        if "polygon" in entry:
            pts = [
                r.vector(p, f"{field}.polygon[{k}]", (2,))
                for k, p in enumerate(r.sequence(entry["polygon"], f"{field}.polygon"))
            ]
            if len(pts) < 3:
                raise r.error(f"{field}.polygon", "needs at least 3 vertices")
            polygon = np.array(pts)
        elif "min" in entry and "max" in entry:
            a = r.vector(entry["min"], f"{field}.min", (2,))
            b = r.vector(entry["max"], f"{field}.max", (2,))
            polygon = np.array([[a[0], a[1]], [b[0], a[1]], [b[0], b[1]], [a[0], b[1]]])
        else:
            raise r.error(field, "give 'polygon' or 'min' and 'max'")
        z_min = r.number(entry.get("z_min", lo[2]), f"{field}.z_min")
        z_max = r.number(entry.get("z_max", hi[2]), f"{field}.z_max")
        try:
            rooms.append(Room(id=rid, class_name=cls, polygon=polygon, z_min=z_min, z_max=z_max))
        except ValueError as exc:
            raise r.error(field, str(exc)) from None

    objects: list[SceneObject] = []
    for i, item in enumerate(r.sequence(doc.get("objects"), "objects")):
        field = f"objects[{i}]"
        entry = r.mapping(item, field, _OBJECT_KEYS)
        oid = r.text(entry.get("id", f"object_{i}"), f"{field}.id")
        field = f"{field} ({oid})"
        cls = _parse_class(r, vocab, entry.get("class"), f"{field}.class", "object")
        default_size = vocab.get(cls).size_m
        is_target = bool(entry.get("target", False))
        mesh = entry.get("mesh")
        if mesh is not None:
            mesh = r.text(mesh, f"{field}.mesh")
        placements: list[Placement] = []
        raw_placements = r.sequence(entry.get("placements"), f"{field}.placements")
        if raw_placements and not is_target:
            raise r.error(f"{field}.placements", "only targets (target: true) have placements")
        if is_target and not raw_placements:
            raise r.error(f"{field}.placements", "a target needs at least one placement")
        size = (
            r.vector(entry["size"], f"{field}.size", (3,))
            if "size" in entry
            else np.asarray(default_size)
        )
        for k, pitem in enumerate(raw_placements):
            pfield = f"{field}.placements[{k}]"
            pentry = r.mapping(pitem, pfield, _PLACEMENT_KEYS)
            pbox = _parse_box(r, {**pentry, "size": size.tolist()}, pfield, None, wall_height)
            support = pentry.get("support")
            searchable = pentry.get("searchable", True)
            if not isinstance(searchable, bool):
                raise r.error(f"{pfield}.searchable", f"expected true or false, got {searchable!r}")
            origin = pentry.get("origin", "authored")
            if origin not in PLACEMENT_ORIGINS:
                raise r.error(
                    f"{pfield}.origin",
                    f"expected one of {', '.join(PLACEMENT_ORIGINS)}, got {origin!r}",
                )
            placements.append(
                Placement(
                    center=pbox.center,
                    yaw=pbox.yaw,
                    support=None if support is None else r.text(support, f"{pfield}.support"),
                    searchable=searchable,
                    origin=origin,
                )
            )
        if is_target:
            box = Box(center=placements[0].center, size=size, yaw=placements[0].yaw)
        else:
            box = _parse_box(r, entry, field, default_size, wall_height)
        support = entry.get("support")
        objects.append(
            SceneObject(
                id=oid,
                class_name=cls,
                box=box,
                is_target=is_target,
                placements=tuple(placements),
                mesh=mesh,
                support=None
                if support is None or is_target
                else r.text(support, f"{field}.support"),
            )
        )

    small_objects: list[SmallObject] = []
    for i, item in enumerate(r.sequence(doc.get("small_objects"), "small_objects")):
        field = f"small_objects[{i}]"
        entry = r.mapping(item, field, _SMALL_OBJECT_KEYS)
        cls = _parse_class(r, vocab, entry.get("class"), f"{field}.class", "object")
        support = entry.get("support")
        small_objects.append(
            SmallObject(
                class_name=cls,
                position=r.vector(entry.get("position"), f"{field}.position", (3,)),
                support=None if support is None else r.text(support, f"{field}.support"),
            )
        )

    if "start_pose" not in doc:
        raise r.error("start_pose", "missing")
    raw_pose = doc["start_pose"]
    if isinstance(raw_pose, Mapping):
        pose_map = r.mapping(raw_pose, "start_pose", {"x", "y", "yaw"})
        pose = tuple(r.number(pose_map.get(k, 0.0), f"start_pose.{k}") for k in ("x", "y", "yaw"))
    else:
        pose = tuple(r.vector(raw_pose, "start_pose", (3,)))
    sensor = _parse_config(r, doc.get("sensor"), "sensor", SensorConfig)
    robot = _parse_config(r, doc.get("robot"), "robot", RobotConfig)
    try:
        scene = Scene(
            name=name,
            source=source,
            bounds_min=lo,
            bounds_max=hi,
            obstacles=tuple(obstacles),
            rooms=tuple(rooms),
            objects=tuple(objects),
            start_pose=(pose[0], pose[1], pose[2]),
            sensor=sensor,
            robot=robot,
            description=str(doc.get("description", "") or ""),
            small_objects=tuple(small_objects),
        )
    except ValueError as exc:
        raise r.error("<top level>", str(exc)) from None
    if validate:
        validate_scene(scene, vocab, source=source, line_of=line_of)
    return scene


def validate_scene(
    scene: Scene,
    vocabulary: Vocabulary | None = None,
    *,
    source: str | None = None,
    line_of: LineFinder | None = None,
) -> None:
    """Raise :class:`SceneError` listing the problems :mod:`slim_fg.scene.validation` finds.

    The message starts with ``source`` (default ``scene.source``) and, if ``line_of`` is given,
    the line of the first problem's field.
    """
    from slim_fg.scene.validation import scene_problems

    problems = scene_problems(scene, vocabulary)
    if problems:
        where = _where(source or scene.source, problems[0][0], line_of)
        shown = "; ".join(f"{f}: {m}" for f, m in problems[:5])
        more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
        raise SceneError(f"{where}: {shown}{more}")


def load_scene(
    path: str | Path | None = None, vocabulary: Vocabulary | None = None, *, validate: bool = True
) -> Scene:
    """Load and validate a scene file (default: the bundled ``maps/apartment.yaml``).

    Parameters
    ----------
    path : a ``.yaml`` scene file (gzip allowed); None for the bundled apartment.
    vocabulary : class vocabulary (default: the bundled one).
    validate : run the plausibility checks (see :func:`scene_from_dict`).

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    SceneError
        If it is not YAML or describes a bad scene; the message names the file and field.
    """
    if path is None:
        from slim_fg.paths import default_scene_path

        path = default_scene_path()
    source = str(path)
    if not Path(path).is_file():
        raise FileNotFoundError(f"{source}: scene file not found")
    try:
        with open_text(path) as handle:
            text = handle.read()
        data = yaml.load(text, Loader=_SAFE_LOADER)  # libyaml's C parser where built in
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{source}:{mark.line + 1}" if mark is not None else source
        detail = " ".join(str(exc).replace('"<unicode string>"', "the file").split())
        raise SceneError(f"{where}: not valid YAML: {detail}") from None
    except UnicodeDecodeError:
        raise SceneError(f"{source}: not a text file") from None
    return scene_from_dict(data, source, vocabulary, validate=validate, line_of=_line_finder(text))


def _r(value: float, digits: int = 4) -> float:
    out = round(float(value), digits)
    return 0.0 if out == 0 else out


def _box_dict(box: Box, prefer_min_max: bool) -> dict[str, Any]:
    if prefer_min_max and box.yaw == 0.0:
        lo, hi = box.center - box.size / 2, box.center + box.size / 2
        return {"min": [_r(v) for v in lo], "max": [_r(v) for v in hi]}
    base = box.center - np.array([0.0, 0.0, box.size[2] / 2])
    out: dict[str, Any] = {"position": [_r(v) for v in base], "size": [_r(v) for v in box.size]}
    if box.yaw != 0.0:
        out["yaw"] = _r(box.yaw)
    return out


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The YAML document of ``scene`` (inverse of :func:`scene_from_dict`, to 0.1 mm)."""
    defaults_sensor, defaults_robot = SensorConfig(), RobotConfig()
    sensor = {
        k: (dict(v) if k == "range_by_size_m" else v)
        for k in SensorConfig.__dataclass_fields__
        if (v := getattr(scene.sensor, k)) != getattr(defaults_sensor, k)
    }
    robot = {
        k: v
        for k in RobotConfig.__dataclass_fields__
        if (v := getattr(scene.robot, k)) != getattr(defaults_robot, k)
    }
    doc: dict[str, Any] = {"schema_version": SCHEMA_VERSION, "name": scene.name}
    if scene.description:
        doc["description"] = scene.description
    doc["bounds"] = {
        "min": [_r(v) for v in scene.bounds_min],
        "max": [_r(v) for v in scene.bounds_max],
    }
    x, y, yaw = scene.start_pose
    doc["start_pose"] = {"x": _r(x), "y": _r(y), "yaw": _r(yaw)}
    if sensor:
        doc["sensor"] = sensor
    if robot:
        doc["robot"] = robot
    walls = [o for o in scene.obstacles if o.kind == "wall"]
    others = [o for o in scene.obstacles if o.kind != "wall"]
    doc["walls"] = [{"id": o.id, **_box_dict(o.box, True)} for o in walls]
    doc["obstacles"] = [{"id": o.id, "kind": o.kind, **_box_dict(o.box, True)} for o in others]
    doc["rooms"] = [
        {
            "id": room.id,
            "class": room.class_name,
            "polygon": [[_r(px), _r(py)] for px, py in room.polygon],
            "z_min": _r(room.z_min),
            "z_max": _r(room.z_max),
        }
        for room in scene.rooms
    ]
    objects = []
    for obj in scene.objects:
        entry: dict[str, Any] = {"id": obj.id, "class": obj.class_name}
        if obj.is_target:
            entry["target"] = True
            entry["size"] = [_r(v) for v in obj.box.size]
            entry["placements"] = []
            for p in obj.placements:
                base = p.center - np.array([0.0, 0.0, obj.box.size[2] / 2])
                pentry: dict[str, Any] = {"position": [_r(v) for v in base]}
                if p.yaw != 0.0:
                    pentry["yaw"] = _r(p.yaw)
                if p.support is not None:
                    pentry["support"] = p.support
                if not p.searchable:
                    pentry["searchable"] = False
                if p.origin != "authored":  # hand-written files stay as they are
                    pentry["origin"] = p.origin
                entry["placements"].append(pentry)
        else:
            entry.update(_box_dict(obj.box, False))
            if obj.support is not None:
                entry["support"] = obj.support
        if obj.mesh is not None:
            entry["mesh"] = obj.mesh
        objects.append(entry)
    doc["objects"] = objects
    if scene.small_objects:
        doc["small_objects"] = [
            {"class": o.class_name, "position": [_r(v) for v in o.position]}
            | ({} if o.support is None else {"support": o.support})
            for o in scene.small_objects
        ]
    return doc


def _flow_lists(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    flow = all(isinstance(v, int | float | str) for v in data) or all(
        isinstance(v, list) and all(isinstance(w, int | float) for w in v) for v in data
    )
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow and bool(data))


class _SceneDumper(yaml.SafeDumper):
    pass


_SceneDumper.add_representer(list, _flow_lists)


def dump_scene_yaml(scene: Scene, header: str = "") -> str:
    """The YAML text of ``scene``; ``header`` lines are written as leading comments."""
    text = yaml.dump(scene_to_dict(scene), Dumper=_SceneDumper, sort_keys=False, width=100)
    comments = "".join(f"# {line}\n".replace("# \n", "#\n") for line in header.splitlines())
    return comments + text


def save_scene(scene: Scene, path: str | Path, header: str = "") -> Path:
    """Write ``scene`` to ``path`` as YAML, atomically (no half-written file on failure).

    Parameters
    ----------
    scene : the scene.
    path : output ``.yaml`` path; parent folders are created.
    header : optional comment text for the top of the file.

    Returns
    -------
    The path written.
    """
    text = dump_scene_yaml(scene, header)
    with atomic_write(path, "w") as handle:
        handle.write(text)
    return Path(path)
