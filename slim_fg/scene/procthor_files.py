"""Reading ProcTHOR's files: the asset database, houses (one per line), their points, boxes,
walls and the door and window holes cut into them (:mod:`slim_fg.scene.procthor` turns a house
into a scene with these).

Frame: Unity's left-handed, y-up frame maps to ours by ``(x, y, z)_unity -> (x, z, y)``; a
``rotation.y`` in degrees (clockwise seen from above) is ``yaw = -radians(rotation.y)``; an
asset's ``boundingBox`` (x, y, z) is the box size ``(x, z, y)`` along the box's own axes, centred
on the object's ``position``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.io_utils import open_text
from slim_fg.paths import knowledge_dir
from slim_fg.scene.model import Box, Obstacle

WALL_THICKNESS_M = 0.1
WALL_HEIGHT_M = 2.5
#: Wall pieces shorter than this along the wall are left out (slivers beside a hole) [m].
MIN_PIECE_M = 0.02


# --- files ------------------------------------------------------------------------------------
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
        with open_text(where) as handle:  # gzip or not, by its first bytes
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
def class_tables() -> tuple[Mapping[str, str | None], Mapping[str, str]]:
    """(objectType -> vocabulary class or None, roomType -> vocabulary room class) from
    ``knowledge/procthor_classes.yaml`` and ``knowledge/procthor_rooms.yaml``."""
    classes = yaml.safe_load((knowledge_dir() / "procthor_classes.yaml").read_text())["classes"]
    rooms = yaml.safe_load((knowledge_dir() / "procthor_rooms.yaml").read_text())["rooms"]
    return dict(classes), dict(rooms)


def read_houses(path: str | Path) -> Iterator[tuple[int, str]]:
    """``(line number, text)`` of each house of a ``.json`` (one house, line 1) or a ``.jsonl``
    / ``.jsonl.gz`` (one house a line; blank lines skipped). Numbers are 1-based."""
    where = Path(path)
    name = where.name.lower()
    try:
        with open_text(where) as handle:  # gzip or not, by its first bytes
            if name.endswith((".json", ".json.gz")):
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


# --- geometry ----------------------------------------------------------------------------------
def floor_point(point: Any, where: str) -> NDArray[np.float64]:
    """(2,) our (x, y) [m] of a Unity point ``{x, y, z}`` (its x and z); SceneError naming
    ``where`` if it is not one or not finite."""
    try:
        xy = np.array([float(point["x"]), float(point["z"])])
    except (KeyError, TypeError, ValueError):
        raise SceneError(f"{where}: expected a point {{x, y, z}}, got {point!r}") from None
    if not np.all(np.isfinite(xy)):
        raise SceneError(f"{where}: non-finite coordinates {point!r}")
    return xy


def object_box(entry: Mapping[str, Any], asset: Asset) -> Box | None:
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


def read_walls(
    house: Mapping[str, Any], where: str
) -> tuple[
    dict[tuple[float, ...], _Wall], dict[str, tuple[tuple[float, ...], NDArray[np.float64]]]
]:
    """Distinct wall segments, and each wall id -> (segment key, its polygon's first point)."""
    segments: dict[tuple[float, ...], _Wall] = {}
    by_id: dict[str, tuple[tuple[float, ...], NDArray[np.float64]]] = {}
    for i, wall in enumerate(list_field(house, "walls", where)):
        field_ = f"{where}: walls[{i}]"
        try:
            polygon = wall["polygon"]
            wid = str(wall["id"])
            heights = [float(p["y"]) for p in polygon]
        except (KeyError, TypeError, ValueError):
            raise SceneError(f"{field_}: expected an id and a polygon of points") from None
        points = [floor_point(p, f"{field_}.polygon") for p in polygon]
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


def cut_holes(
    house: Mapping[str, Any],
    where: str,
    segments: dict[tuple[float, ...], _Wall],
    by_id: Mapping[str, tuple[tuple[float, ...], NDArray[np.float64]]],
) -> None:
    """Cut each door's and window's hole into its wall (``holePolygon``: x along the wall from
    the wall polygon's first point, y up from the floor)."""
    for kind in ("doors", "windows"):
        for i, hole in enumerate(list_field(house, kind, where)):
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


def list_field(house: Mapping[str, Any], key: str, where: str) -> Sequence[Any]:
    """``house[key]`` (a list; empty when absent), else SceneError naming ``where``."""
    value = house.get(key, [])
    if not isinstance(value, list):
        raise SceneError(f"{where}: {key}: expected a list, got {type(value).__name__}")
    return value
