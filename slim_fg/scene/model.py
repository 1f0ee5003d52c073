"""The scene data model: boxes, walls, rooms, objects, sensor and robot settings.

Every quantity is in SI units (metres, radians, seconds) in one right-handed world frame with
z up; the floor is ``z = 0``. A yaw is a rotation about +z, counter-clockwise seen from above,
zero along +x. All types are frozen dataclasses; their numpy arrays are copied, cast to
``float64`` and made read-only on construction, so a scene can be shared freely.

This module is pure numpy (no open3d): the geometry stages (``slim_fg.scene.voxel_map``,
``slim_fg.scene.ray_casting``, ``slim_fg.scene.navigation``) build their open3d structures from
it, and the loader (``slim_fg.scene.scene_file``) builds it from YAML.

What blocks the robot and the camera
------------------------------------
:meth:`Scene.static_boxes` lists the static geometry: every :class:`Obstacle` (walls, door frames,
anonymous furniture) plus the box of every non-target :class:`SceneObject` (landmarks such as the
sofa or the kitchen counter, and distractors). Targets are left out: they move between trials and
are small. Whether a box blocks the robot's base depends on its z range against
:attr:`RobotConfig.height_m` (the navigation grid's job).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

#: Kinds of :class:`Obstacle`. ``furniture`` is an anonymous piece of furniture (no vocabulary
#: class, e.g. an unmapped VirtualHome class); ``door_frame`` is the wall above/beside a doorway.
OBSTACLE_KINDS: tuple[str, ...] = ("wall", "obstacle", "door_frame", "furniture")


def _vector(value: object, n: int, name: str) -> NDArray[np.float64]:
    """``value`` as a read-only float64 array of shape (n,), or ValueError naming ``name``."""
    array = np.array(value, dtype=np.float64).reshape(-1)
    if array.shape != (n,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be {n} finite numbers, got {value!r}")
    array.setflags(write=False)
    return array


def _points(points: object) -> NDArray[np.float64]:
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1:
        array = array.reshape(1, -1)
    if array.ndim != 2 or array.shape[1] not in (2, 3):
        raise ValueError(f"points must have shape (n, 3) or (n, 2), got {array.shape}")
    return array


def rotation_z(yaw: float) -> NDArray[np.float64]:
    """(3, 3) rotation about +z by ``yaw`` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def points_in_polygon(polygon: NDArray[np.float64], xy: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Even-odd test of many points against one simple polygon.

    Parameters
    ----------
    polygon : (k, 2) vertices [m], either orientation, not closed (last != first).
    xy : (n, 2) query points [m].

    Returns
    -------
    (n,) bool, True inside. Points exactly on an edge may fall either way.
    """
    x = xy[:, 0:1]  # (n, 1)
    y = xy[:, 1:2]
    x0, y0 = polygon[:, 0], polygon[:, 1]  # (k,)
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    straddles = (y0 > y) != (y1 > y)  # (n, k)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    crossings = straddles & (x < x_cross)
    return np.asarray(np.count_nonzero(crossings, axis=1) % 2 == 1)


@dataclass(frozen=True)
class Box:
    """A box standing upright, rotated only about z.

    Attributes
    ----------
    center : (3,) centre of the box, world frame [m].
    size : (3,) full extents along the box's own x, y, z axes [m], all > 0.
    yaw : rotation of the box about +z [rad].
    """

    center: NDArray[np.float64]
    size: NDArray[np.float64]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, "Box.center"))
        size = _vector(self.size, 3, "Box.size")
        if np.any(size <= 0.0):
            raise ValueError(f"Box.size must be positive, got {size.tolist()}")
        object.__setattr__(self, "size", size)
        yaw = float(self.yaw)
        if not np.isfinite(yaw):
            raise ValueError(f"Box.yaw must be finite, got {self.yaw!r}")
        object.__setattr__(self, "yaw", yaw)

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) rotation from box axes to world axes."""
        return rotation_z(self.yaw)

    @property
    def z_min(self) -> float:
        """Height of the bottom face [m]."""
        return float(self.center[2] - 0.5 * self.size[2])

    @property
    def z_max(self) -> float:
        """Height of the top face [m]."""
        return float(self.center[2] + 0.5 * self.size[2])

    def corners(self) -> NDArray[np.float64]:
        """(8, 3) corners [m]; bottom face first (counter-clockwise from above), then top face."""
        signs = np.array(
            [
                [-1, -1, -1],
                [1, -1, -1],
                [1, 1, -1],
                [-1, 1, -1],
                [-1, -1, 1],
                [1, -1, 1],
                [1, 1, 1],
                [-1, 1, 1],
            ],
            dtype=np.float64,
        )
        local = signs * (0.5 * self.size)
        return np.asarray(self.center + local @ self.rotation.T)

    def footprint_polygon(self) -> NDArray[np.float64]:
        """(4, 2) xy corners of the footprint [m], counter-clockwise."""
        return self.corners()[:4, :2].copy()

    def to_local(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, 3) world points [m] expressed in the box frame (origin at the centre)."""
        pts = _points(points)
        return np.asarray((pts - self.center) @ self.rotation)

    def contains(self, points: NDArray[np.float64], margin: float = 0.0) -> NDArray[np.bool_]:
        """True for the points inside the box grown by ``margin`` [m] on every side.

        Parameters
        ----------
        points : (n, 3) world points [m].
        margin : grows (> 0) or shrinks (< 0) the box on every face [m].

        Returns
        -------
        (n,) bool.
        """
        local = self.to_local(points)
        return np.asarray(np.all(np.abs(local) <= 0.5 * self.size + margin, axis=1))

    def aabb(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Axis-aligned bounds ``(min (3,), max (3,))`` of the rotated box [m]."""
        corners = self.corners()
        return corners.min(axis=0), corners.max(axis=0)

    def moved_to(self, center: NDArray[np.float64], yaw: float) -> Box:
        """A box of the same size at ``center`` (3,) [m] with ``yaw`` [rad]."""
        return Box(center=center, size=self.size, yaw=yaw)


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle with no vocabulary class: a wall segment, door frame or furniture.

    Attributes
    ----------
    id : unique id within the scene.
    box : its geometry.
    kind : one of :data:`OBSTACLE_KINDS`.
    """

    id: str
    box: Box
    kind: str = "wall"

    def __post_init__(self) -> None:
        if self.kind not in OBSTACLE_KINDS:
            raise ValueError(
                f"Obstacle {self.id!r}: kind must be one of {OBSTACLE_KINDS}, got {self.kind!r}"
            )


@dataclass(frozen=True)
class Room:
    """A room: a vocabulary room class and the prism over its floor polygon.

    Attributes
    ----------
    id : unique id within the scene (e.g. ``"kitchen"``, ``"bedroom_2"``).
    class_name : canonical vocabulary room class.
    polygon : (k, 2) floor polygon in xy [m], k >= 3, not closed.
    z_min, z_max : vertical extent [m] (floor and ceiling).
    """

    id: str
    class_name: str
    polygon: NDArray[np.float64]
    z_min: float = 0.0
    z_max: float = 2.5

    def __post_init__(self) -> None:
        polygon = np.array(self.polygon, dtype=np.float64)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or polygon.shape[0] < 3:
            raise ValueError(
                f"Room {self.id!r}: polygon must have shape (k>=3, 2), got {polygon.shape}"
            )
        if not np.all(np.isfinite(polygon)):
            raise ValueError(f"Room {self.id!r}: polygon has non-finite vertices")
        polygon.setflags(write=False)
        object.__setattr__(self, "polygon", polygon)
        if not float(self.z_max) > float(self.z_min):
            raise ValueError(
                f"Room {self.id!r}: z_max ({self.z_max}) must exceed z_min ({self.z_min})"
            )
        object.__setattr__(self, "z_min", float(self.z_min))
        object.__setattr__(self, "z_max", float(self.z_max))

    def contains(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """True for the points inside the room prism.

        Parameters
        ----------
        points : (n, 3) world points [m]; (n, 2) points are tested in xy only.

        Returns
        -------
        (n,) bool.
        """
        pts = _points(points)
        inside = points_in_polygon(self.polygon, pts[:, :2])
        if pts.shape[1] == 3:
            inside &= (pts[:, 2] >= self.z_min) & (pts[:, 2] <= self.z_max)
        return inside

    @property
    def centroid(self) -> NDArray[np.float64]:
        """(2,) area centroid of the polygon [m] (label position)."""
        x, y = self.polygon[:, 0], self.polygon[:, 1]
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        cross = x * y1 - x1 * y
        area = 0.5 * cross.sum()
        if abs(area) < 1e-12:
            return np.asarray(self.polygon.mean(axis=0))
        cx = ((x + x1) * cross).sum() / (6.0 * area)
        cy = ((y + y1) * cross).sum() / (6.0 * area)
        return np.array([cx, cy])

    @property
    def area_m2(self) -> float:
        """Floor area [m^2]."""
        x, y = self.polygon[:, 0], self.polygon[:, 1]
        return float(abs(0.5 * (x * np.roll(y, -1) - np.roll(x, -1) * y).sum()))


#: Where a placement comes from (scene file ``origin``): ``authored``, written by hand in a scene
#: file (the default: a file without the key); ``graph``, an instance in the environment graph a
#: scene was imported from (``slim-fg scene import``); ``added``, put on a typical support by
#: ``slim-fg scene import --add-placements N``, not in the home. The benchmark and ``kb eval``
#: use the home's own placements (``authored`` and ``graph``) unless told otherwise.
PLACEMENT_ORIGINS: tuple[str, ...] = ("authored", "graph", "added")
#: The origins of a home's own placements (everything but ``added``).
OWN_ORIGINS: tuple[str, ...] = ("authored", "graph")


@dataclass(frozen=True)
class Placement:
    """One possible pose of a target object.

    Attributes
    ----------
    center : (3,) centre of the object's box [m].
    yaw : [rad].
    support : id of the object it stands on / is inside (e.g. ``"kitchen_counter"``), or None.
    searchable : False for a placement kept although no reachable pose can detect it (scene
        file ``searchable: false``, ``slim-fg scene import --keep-undetectable``); the
        benchmark skips it.
    origin : one of :data:`PLACEMENT_ORIGINS` (default ``"authored"``).
    """

    center: NDArray[np.float64]
    yaw: float = 0.0
    support: str | None = None
    searchable: bool = True
    origin: str = "authored"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, "Placement.center"))
        object.__setattr__(self, "yaw", float(self.yaw))
        if self.origin not in PLACEMENT_ORIGINS:
            raise ValueError(
                f"Placement.origin must be one of {', '.join(PLACEMENT_ORIGINS)}, "
                f"got {self.origin!r}"
            )

    @property
    def added(self) -> bool:
        """True for a placement the importer added (``origin: added``), not the home's own."""
        return self.origin == "added"


@dataclass(frozen=True)
class SmallObject:
    """A small object of the home recorded for its placement only (``small_objects``).

    Not geometry, not a landmark, not searched for: what an imported home says stands where
    (a book on a shelf, a bowl in a cabinet), kept so that placement statistics and
    ``kb eval`` can count every object of the home, not only the targets.

    Attributes
    ----------
    class_name : canonical vocabulary object class.
    position : (3,) the centre of its bottom face [m].
    support : id of the object or obstacle it stands on or is inside, or None.
    """

    class_name: str
    position: NDArray[np.float64]
    support: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vector(self.position, 3, "SmallObject.position"))


@dataclass(frozen=True)
class SceneObject:
    """An object with a vocabulary class: a landmark, a distractor or a target.

    Attributes
    ----------
    id : unique id within the scene.
    class_name : canonical vocabulary object class.
    box : current geometry; for a target, the box at ``placements[placement_index]``.
    is_target : True if a trial may search for it (it then has >= 1 placements).
    placements : the alternative placements of a target (empty for other objects).
    mesh : optional path of a mesh file (relative to the scene file), for display only.
    placement_index : which placement ``box`` currently shows (0 for non-targets).
    support : id of the object this one stands on (non-targets; targets use their placement's).
    """

    id: str
    class_name: str
    box: Box
    is_target: bool = False
    placements: tuple[Placement, ...] = ()
    mesh: str | None = None
    placement_index: int = 0
    support: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "placements", tuple(self.placements))
        if self.is_target and not self.placements:
            raise ValueError(f"target {self.id!r} needs at least one placement")
        if self.placements and not 0 <= self.placement_index < len(self.placements):
            raise ValueError(
                f"object {self.id!r}: placement_index {self.placement_index} out of range "
                f"0..{len(self.placements) - 1}"
            )

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) box centre [m]."""
        return self.box.center

    @property
    def current_support(self) -> str | None:
        """Id of the support of the current placement (or of the object itself)."""
        if self.placements:
            return self.placements[self.placement_index].support
        return self.support

    def with_placement(self, k: int) -> SceneObject:
        """A copy moved to placement ``k`` (box centre and yaw; size unchanged)."""
        if not self.placements:
            raise ValueError(f"object {self.id!r} has no placements")
        if not 0 <= k < len(self.placements):
            raise ValueError(
                f"object {self.id!r}: placement {k} out of range 0..{len(self.placements) - 1}"
            )
        placement = self.placements[k]
        return replace(
            self,
            box=self.box.moved_to(placement.center, placement.yaw),
            placement_index=k,
        )


def _default_ranges() -> Mapping[str, float]:
    return MappingProxyType({"small": 2.5, "mid": 4.0, "large": 5.0})


@dataclass(frozen=True)
class SensorConfig:
    """The simulated RGB-D camera and object detector (paper, simulation setup).

    Attributes
    ----------
    hfov_rad, vfov_rad : full horizontal / vertical field of view [rad] (60 deg x 45 deg,
        roughly the Fetch head camera, a PrimeSense Carmine).
    camera_height_m : height of the optical centre above the floor [m]. 1.0 m: a Fetch with its
        torso down has its head camera at about 1.05 m; a round value keeps tests simple.
    image_width_px, image_height_px : image size for the bounding boxes [pixels].
    range_by_size_m : effective detection range per size class [m] (paper: large 5, mid 4,
        small 2.5).
    min_range_m : objects closer than this are not detected [m] (camera near limit).
    p_true_positive : probability that a visible object in range is detected (P_TP; P_FN = 1 - P_TP).
    p_false_positive : probability, per view and per class, of one spurious detection of that
        class at a random point of the view's effective region E (P_FP).
    position_noise_m : standard deviation of the Gaussian noise on a detected 3-D position [m],
        per axis.
    occlusion_samples : number of points of an object's box the detector ray-casts to (centre plus
        points spread over the box); the object is "not fully occluded" if any ray arrives.
    """

    hfov_rad: float = 1.0472
    vfov_rad: float = 0.785
    camera_height_m: float = 1.0
    image_width_px: int = 640
    image_height_px: int = 480
    range_by_size_m: Mapping[str, float] = field(default_factory=_default_ranges)
    min_range_m: float = 0.3
    p_true_positive: float = 0.9
    p_false_positive: float = 0.01
    position_noise_m: float = 0.05
    occlusion_samples: int = 9

    def __post_init__(self) -> None:
        ranges = dict(self.range_by_size_m)
        for size_class in ("small", "mid", "large"):
            if size_class not in ranges:
                raise ValueError(f"SensorConfig.range_by_size_m lacks size class {size_class!r}")
        if any(not (float(v) > 0.0) for v in ranges.values()):
            raise ValueError(f"SensorConfig.range_by_size_m values must be > 0, got {ranges}")
        object.__setattr__(
            self, "range_by_size_m", MappingProxyType({k: float(v) for k, v in ranges.items()})
        )
        for name in ("hfov_rad", "vfov_rad"):
            value = float(getattr(self, name))
            if not 0.0 < value < np.pi:
                raise ValueError(f"SensorConfig.{name} must be in (0, pi), got {value}")
        for name in ("p_true_positive", "p_false_positive"):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"SensorConfig.{name} must be in [0, 1], got {value}")
        if float(self.camera_height_m) <= 0.0:
            raise ValueError(
                f"SensorConfig.camera_height_m must be > 0, got {self.camera_height_m}"
            )
        if float(self.min_range_m) < 0.0:
            raise ValueError(f"SensorConfig.min_range_m must be >= 0, got {self.min_range_m}")
        if float(self.position_noise_m) < 0.0:
            raise ValueError(
                f"SensorConfig.position_noise_m must be >= 0, got {self.position_noise_m}"
            )
        if int(self.occlusion_samples) < 1:
            raise ValueError(
                f"SensorConfig.occlusion_samples must be >= 1, got {self.occlusion_samples}"
            )
        if int(self.image_width_px) < 1 or int(self.image_height_px) < 1:
            raise ValueError("SensorConfig image size must be positive")

    @property
    def p_false_negative(self) -> float:
        """P_FN = 1 - P_TP."""
        return 1.0 - self.p_true_positive

    def range_for(self, size_class: str) -> float:
        """Effective detection range [m] of a size class (``small``/``mid``/``large``)."""
        return float(self.range_by_size_m[size_class])


@dataclass(frozen=True)
class RobotConfig:
    """The mobile base (paper: Fetch, at most 1 m/s and 1.7 rad/s).

    Attributes
    ----------
    radius_m : radius of the base's circular footprint [m] (Fetch: about 0.28 m).
    height_m : obstacles whose bottom lies below this height block the base [m].
    max_speed_mps : top linear speed [m/s].
    max_turn_rate_radps : top turn rate [rad/s].
    observation_time_s : time one look costs (stop, settle, detect) [s], added per observation.
        10 s, calibrated on the paper's Table I: for every method and target,
        (search time - path length / 1 m/s) / views is 12-17 s, of which turning at 1.7 rad/s
        takes about 2 s; the rest is the look itself.
    """

    radius_m: float = 0.3
    height_m: float = 1.2
    max_speed_mps: float = 1.0
    max_turn_rate_radps: float = 1.7
    observation_time_s: float = 10.0

    def __post_init__(self) -> None:
        for name in ("radius_m", "height_m", "max_speed_mps", "max_turn_rate_radps"):
            value = float(getattr(self, name))
            if not value > 0.0:
                raise ValueError(f"RobotConfig.{name} must be > 0, got {value}")
        if float(self.observation_time_s) < 0.0:
            raise ValueError(
                f"RobotConfig.observation_time_s must be >= 0, got {self.observation_time_s}"
            )


@dataclass(frozen=True)
class Scene:
    """A known indoor world: bounds, static obstacles, rooms, objects, start pose and settings.

    Attributes
    ----------
    name : short name (e.g. ``"apartment"``).
    source : where it came from (file path, or a note such as ``"virtualhome:TestScene1"``).
    bounds_min, bounds_max : (3,) corners of the axis-aligned world bounds [m]; every obstacle,
        room and object lies inside.
    obstacles : walls and other static geometry with no vocabulary class.
    rooms : room regions.
    objects : landmarks, distractors and targets.
    start_pose : ``(x [m], y [m], yaw [rad])`` of the robot base at the start of every trial.
    sensor, robot : settings.
    description : free text.
    small_objects : the home's other small objects, for placement statistics only
        (:class:`SmallObject`; an imported home's movable props).
    """

    name: str
    source: str
    bounds_min: NDArray[np.float64]
    bounds_max: NDArray[np.float64]
    obstacles: tuple[Obstacle, ...] = ()
    rooms: tuple[Room, ...] = ()
    objects: tuple[SceneObject, ...] = ()
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    description: str = ""
    small_objects: tuple[SmallObject, ...] = ()

    def __post_init__(self) -> None:
        lo = _vector(self.bounds_min, 3, "Scene.bounds_min")
        hi = _vector(self.bounds_max, 3, "Scene.bounds_max")
        if np.any(hi <= lo):
            raise ValueError(f"Scene bounds_max {hi.tolist()} must exceed bounds_min {lo.tolist()}")
        object.__setattr__(self, "bounds_min", lo)
        object.__setattr__(self, "bounds_max", hi)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "rooms", tuple(self.rooms))
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "small_objects", tuple(self.small_objects))
        pose = tuple(float(v) for v in self.start_pose)
        if len(pose) != 3:
            raise ValueError(f"Scene.start_pose must be (x, y, yaw), got {self.start_pose!r}")
        object.__setattr__(self, "start_pose", pose)
        ids = [o.id for o in self.objects] + [o.id for o in self.obstacles]
        duplicates = sorted({i for i in ids if ids.count(i) > 1})
        if duplicates:
            raise ValueError(f"Scene {self.name!r}: duplicate object/obstacle ids {duplicates}")
        room_ids = [r.id for r in self.rooms]
        duplicates = sorted({i for i in room_ids if room_ids.count(i) > 1})
        if duplicates:
            raise ValueError(f"Scene {self.name!r}: duplicate room ids {duplicates}")

    # --- look-ups ----------------------------------------------------------------------
    def object(self, object_id: str) -> SceneObject:
        """The object with id ``object_id`` (KeyError if none)."""
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(f"scene {self.name!r} has no object {object_id!r}")

    def objects_of(self, class_name: str) -> tuple[SceneObject, ...]:
        """Every object of canonical class ``class_name`` (targets included)."""
        return tuple(o for o in self.objects if o.class_name == class_name)

    def targets(self) -> tuple[SceneObject, ...]:
        """The target objects (each with its placements)."""
        return tuple(o for o in self.objects if o.is_target)

    def target(self, class_name: str) -> SceneObject:
        """The target of class ``class_name`` (KeyError if none)."""
        for obj in self.objects:
            if obj.is_target and obj.class_name == class_name:
                return obj
        raise KeyError(f"scene {self.name!r} has no target of class {class_name!r}")

    def landmarks(self) -> tuple[SceneObject, ...]:
        """The non-target objects (landmarks and distractors)."""
        return tuple(o for o in self.objects if not o.is_target)

    def class_names(self) -> tuple[str, ...]:
        """Sorted distinct object classes present."""
        return tuple(sorted({o.class_name for o in self.objects}))

    def room_at(self, points: NDArray[np.float64]) -> NDArray[np.int64]:
        """Index into :attr:`rooms` of the room holding each point, -1 for none.

        Parameters
        ----------
        points : (n, 3) or (n, 2) world points [m]. Where rooms overlap the first listed wins.

        Returns
        -------
        (n,) int64.
        """
        pts = _points(points)
        result = np.full(pts.shape[0], -1, dtype=np.int64)
        for index in range(len(self.rooms) - 1, -1, -1):  # loop over rooms, not points
            result[self.rooms[index].contains(pts)] = index
        return result

    def room_of(self, class_name: str) -> tuple[Room, ...]:
        """Every room of canonical room class ``class_name``."""
        return tuple(r for r in self.rooms if r.class_name == class_name)

    # --- geometry ------------------------------------------------------------------------
    def static_boxes(self) -> tuple[Box, ...]:
        """Boxes of all static geometry: obstacles, then non-target objects (see module doc)."""
        return tuple(o.box for o in self.obstacles) + tuple(o.box for o in self.landmarks())

    def static_box_ids(self) -> tuple[str, ...]:
        """Ids matching :meth:`static_boxes`, element by element."""
        return tuple(o.id for o in self.obstacles) + tuple(o.id for o in self.landmarks())

    def start_pose_matrix(self) -> NDArray[np.float64]:
        """(4, 4) T_world_base of the start pose (base on the floor, z = 0)."""
        x, y, yaw = self.start_pose
        matrix = np.eye(4)
        matrix[:3, :3] = rotation_z(yaw)
        matrix[:2, 3] = (x, y)
        return matrix

    def in_bounds(self, points: NDArray[np.float64], margin: float = 0.0) -> NDArray[np.bool_]:
        """(n,) True for (n, 3) points inside the bounds grown by ``margin`` [m]."""
        pts = _points(points)
        dims = pts.shape[1]
        return np.asarray(
            np.all(
                (pts >= self.bounds_min[:dims] - margin) & (pts <= self.bounds_max[:dims] + margin),
                axis=1,
            )
        )

    # --- variants ------------------------------------------------------------------------
    def with_placements(self, placements: Mapping[str, int]) -> Scene:
        """A copy with targets moved: ``{target_id: placement index}``; others unchanged."""
        unknown = sorted(set(placements) - {o.id for o in self.targets()})
        if unknown:
            raise KeyError(f"scene {self.name!r} has no targets {unknown}")
        objects = tuple(
            o.with_placement(int(placements[o.id])) if o.id in placements else o
            for o in self.objects
        )
        return replace(self, objects=objects)

    def with_objects(self, objects: tuple[SceneObject, ...]) -> Scene:
        """A copy with ``objects`` replaced."""
        return replace(self, objects=tuple(objects))
