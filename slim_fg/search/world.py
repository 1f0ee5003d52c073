"""What the searching robot knows of its world: map geometry, navigation, E and rooms.

Input: a :class:`~slim_fg.scene.model.Scene` (our scene file, an imported VirtualHome home or a
ROS occupancy map turned into a scene). Output: :class:`SearchWorld`, the agent's map: the open3d
static geometry, the navigation grid (clearance and all-goals distances), the effective region E,
the rooms as fixed regions and free-space points for uniform initialisation. It holds no true
object positions beyond the static furniture the map shows, so a real robot can build the same.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import BeliefEnvironment, RoomRegion
from slim_fg.location_belief.particles import _as_points  # (n, 3) finite check
from slim_fg.observation import Detection, Observation, check_rigid_pose
from slim_fg.scene.model import Room, Scene, SceneObject
from slim_fg.scene.navigation import DistanceField, NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import EffectiveRegion, camera_poses
from slim_fg.view_planning.geometry import MAX_PITCH_RAD, look_at_pitch

#: Spacing of the free-space lattice used for uniform initialisation [m].
FREE_SPACE_STEP_M = 0.2
#: Height of a resting object's centre above its surface [m] (a cup's half height).
RESTING_HEIGHT_M = 0.05
#: Default share of a uniform draw on furniture tops (the rest on the floor) for objects of any
#: size: the floor's area is several times the tops' in a home. The search gives a small target
#: its own, larger share (``AgentConfig.top_share``: small objects stand on furniture).
TOP_SHARE = 0.5
#: Household objects stand at most this high [m] (a cup on a shelf or a fridge top); the rooms
#: enter the belief as prisms up to this height, not up to the ceiling, so that no belief mass
#: drifts into the band under the ceiling that no view ever clears.
OBJECT_MAX_HEIGHT_M = 1.8
#: xy spacing of the reachable robot positions from which observability is judged [m].
OBSERVER_STEP_M = 0.25
#: :meth:`SearchWorld.unobservable_mass`: a particle stands for its nearest resting point when
#: that point is at most this far [m] (the lattice step is 0.2 m, so a particle on a resting
#: surface is always that close; farther particles float in the air and count as unobservable).
PARTICLE_TO_LATTICE_M = 0.3
#: Nearest observer positions tried per resting point in the first rounds of
#: :meth:`SearchWorld.observable_mask`; the last round tries every position for the rest.
_OBSERVER_ROUNDS = (16, 128)
#: Pairs (resting point x observer position) per chunk of the last round (bounds memory).
_OBSERVER_CHUNK_PAIRS = 2**18
#: Relative slack of the cheap range / tilt prefilter; the exact test is EffectiveRegion's.
_SLACK = 1e-9


@dataclass(frozen=True)
class WorldConfig:
    """Resolution of the map structures.

    Attributes
    ----------
    voxel_resolution_m : edge of the occupancy voxels [m].
    navigation_resolution_m : cell edge of the 2-D navigation grid [m].
    free_space_step_m : xy spacing of the uniform-initialisation lattice [m].
    """

    voxel_resolution_m: float = 0.05
    navigation_resolution_m: float = 0.05
    free_space_step_m: float = FREE_SPACE_STEP_M

    def __post_init__(self) -> None:
        for name in ("voxel_resolution_m", "navigation_resolution_m", "free_space_step_m"):
            if not float(getattr(self, name)) > 0.0:
                raise ValueError(f"WorldConfig.{name} must be > 0 [m], got {getattr(self, name)!r}")


class SearchWorld:
    """The agent's map of one scene.

    Attributes
    ----------
    scene : the scene.
    geometry : open3d voxel occupancy, boxes and ray casters of the static geometry.
    navigation : inflated 2-D grid with signed distance field and all-goals distances.
    region : the effective region E (``region.contains(T, points, class_name)``).
    rooms : rooms as fixed regions for the belief (prisms up to :data:`OBJECT_MAX_HEIGHT_M`).
    free_points : (F, 3) resting points (floor and furniture tops), for uniform initialisation
        and the uniform share of reinvigoration [m]: ``floor_points`` then ``top_points``.
    observer_positions : (N, 2) robot positions judging observability [m] (computed on first use).
    """

    def __init__(self, scene: Scene, config: WorldConfig | None = None) -> None:
        cfg = config if config is not None else WorldConfig()
        self.scene = scene
        self.config = cfg
        self.geometry = WorldGeometry.from_scene(scene, resolution_m=cfg.voxel_resolution_m)
        self.navigation = NavigationGrid.from_scene(scene, resolution_m=cfg.navigation_resolution_m)
        self.region = EffectiveRegion(self.geometry, scene.sensor)
        self.rooms: tuple[RoomRegion, ...] = tuple(
            RoomRegion(
                r.id, r.class_name, r.polygon, r.z_min, min(r.z_max, r.z_min + OBJECT_MAX_HEIGHT_M)
            )
            for r in scene.rooms
        )
        self.floor_points, self.top_points, top_box = self._resting_points(cfg.free_space_step_m)
        self.free_points = np.vstack([self.floor_points, self.top_points])
        #: (F,) index into ``scene.static_boxes()`` of the box each resting point stands on
        #: (-1 on the floor): which piece of furniture a point of :attr:`free_points` belongs to.
        self.resting_box = np.concatenate([np.full(self.floor_points.shape[0], -1, np.intp), top_box])
        self.resting_box.setflags(write=False)
        #: (F,) index into ``scene.rooms`` of the room holding each resting point (-1: none).
        self.resting_room = np.asarray(scene.room_at(self.free_points), dtype=np.intp)
        self.resting_room.setflags(write=False)
        # Observability caches, keyed by (canonical class or None, size class).
        self._observable: dict[tuple[str | None, str], NDArray[np.bool_]] = {}
        self._seen_from: dict[tuple[str | None, str], NDArray[np.intp]] = {}
        self._observable_trees: dict[tuple[str | None, ...], Any] = {}
        self._class_points: dict[tuple[str | None, str], NDArray[np.float64]] = {}

    def _resting_points(
        self, step: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
        """Where an object may rest: the floor and the tops of furniture, on an even lattice.

        Household objects stand on something (SLiM's particles are object centres): the
        lattice covers the floor inside the rooms (outside walls and obstacles) and the top
        face of every static box lower than :data:`OBJECT_MAX_HEIGHT_M`, ``step`` apart in x and
        y, each point :data:`RESTING_HEIGHT_M` above its surface. Uniform over the points is
        uniform over the resting area. Returns the floor points (F, 3), the top points (T, 3)
        and each top point's box (T,) (index into ``scene.static_boxes()``).
        """
        lo, hi = self.scene.bounds_min, self.scene.bounds_max
        xs = np.arange(lo[0] + step / 2, hi[0], step)
        ys = np.arange(lo[1] + step / 2, hi[1], step)
        floor = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        floor = np.column_stack([floor, np.full(floor.shape[0], float(lo[2]) + RESTING_HEIGHT_M)])
        keep = np.ones(floor.shape[0], dtype=bool)
        if self.scene.rooms:
            in_room = np.zeros(floor.shape[0], dtype=bool)
            for room in self.scene.rooms:  # a loop over rooms (few), vectorised over points
                in_room |= room.contains(floor[:, :2])
            keep &= in_room
        boxes = self.scene.static_boxes()
        for box in boxes:  # static boxes (tens): no point inside any of them
            keep &= ~box.contains(floor)
        parts = [floor[keep]]
        owners = [np.zeros(0, dtype=np.intp)]
        for index, box in enumerate(boxes):
            top = box.z_max
            if top >= OBJECT_MAX_HEIGHT_M or top <= lo[2] + 1e-6:
                continue
            half = 0.5 * np.asarray(box.size[:2], dtype=np.float64)
            u = np.arange(-half[0] + step / 2, half[0], step) if half[0] * 2 > step else np.zeros(1)
            v = np.arange(-half[1] + step / 2, half[1], step) if half[1] * 2 > step else np.zeros(1)
            local = np.stack(np.meshgrid(u, v, indexing="ij"), axis=-1).reshape(-1, 2)
            world_xy = local @ box.rotation[:2, :2].T + box.center[:2]
            parts.append(
                np.column_stack([world_xy, np.full(world_xy.shape[0], top + RESTING_HEIGHT_M)])
            )
            owners.append(np.full(world_xy.shape[0], index, dtype=np.intp))
        floor_points = parts[0]
        top_points = np.vstack(parts[1:]) if len(parts) > 1 else np.zeros((0, 3))
        top_box = np.concatenate(owners)
        floor_points = floor_points[self.scene.in_bounds(floor_points)]
        if top_points.shape[0]:
            inside = self.scene.in_bounds(top_points)
            top_points, top_box = top_points[inside], top_box[inside]
        return floor_points, top_points, top_box

    def sample_free(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` resting points (n, 3) [m]: :data:`TOP_SHARE` of them on furniture tops (uniform
        over their area), the rest on the floor (uniform over its area)."""
        if self.top_points.shape[0] == 0 or self.floor_points.shape[0] == 0:
            return self.free_points[rng.integers(0, self.free_points.shape[0], size=n)]
        on_top = rng.random(n) < TOP_SHARE
        out = self.floor_points[rng.integers(0, self.floor_points.shape[0], size=n)]
        k = int(on_top.sum())
        out[on_top] = self.top_points[rng.integers(0, self.top_points.shape[0], size=k)]
        return out

    # --- observable resting points ------------------------------------------------------------
    def resting_points(self, class_name: str) -> NDArray[np.float64]:
        """(F, 3) the resting lattice [m] at the centre height of an object of ``class_name``.

        :attr:`free_points` with each point's height moved from :data:`RESTING_HEIGHT_M` to half
        the class's typical height above its surface (a coffee machine's centre stands 0.2 m
        above the counter, a laptop's 1.5 cm), so that E and the detector judge the same point.
        A size-class name keeps :data:`RESTING_HEIGHT_M`. Cached, read-only.
        """
        key = self.region.resolve(class_name)
        points = self._class_points.get(key)
        if points is None:
            canonical = key[0]
            half = (
                0.5 * float(self.region.vocabulary.get(canonical).size_m[2])
                if canonical is not None
                else RESTING_HEIGHT_M
            )
            points = self.free_points.copy()
            points[:, 2] += half - RESTING_HEIGHT_M
            points.setflags(write=False)
            self._class_points[key] = points
        return points

    @cached_property
    def observer_positions(self) -> NDArray[np.float64]:
        """(N, 2) robot positions [m] that judge observability: a lattice of
        :data:`OBSERVER_STEP_M` over the scene bounds, kept where the robot fits (clearance > 0)
        and the start pose reaches it (finite path length)."""
        lo, hi = self.scene.bounds_min, self.scene.bounds_max
        step = OBSERVER_STEP_M
        xs = np.arange(lo[0] + step / 2, hi[0], step)
        ys = np.arange(lo[1] + step / 2, hi[1], step)
        xy = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        keep = (self.navigation.clearance_m(xy) > 0.0) & np.isfinite(self.start_distances.at(xy))
        return np.asarray(xy[keep], dtype=np.float64)

    @cached_property
    def start_distances(self) -> DistanceField:
        """Path lengths from the scene's start pose to every navigation cell (one Dijkstra sweep,
        kept: observability and random starts both ask which cells the start reaches)."""
        return self.navigation.distances_from(np.asarray(self.scene.start_pose[:2], dtype=float))

    @cached_property
    def _observer_tree(self) -> Any:
        from scipy.spatial import cKDTree

        return cKDTree(self.observer_positions)

    def observer_poses(
        self, observer_xy: NDArray[np.float64], points: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The camera poses that judge observability, pair by pair.

        Parameters
        ----------
        observer_xy : (n, 2) robot positions [m].
        points : (n, 3) points [m], one per position.

        Returns
        -------
        (n, 4, 4) ``T_world_camera``: camera at the sensor height over each position, facing
        its point (yaw = bearing) with the head tilted toward it (:func:`look_at_pitch`, clipped
        to +-:data:`MAX_PITCH_RAD`).
        """
        xy = np.asarray(observer_xy, dtype=np.float64).reshape(-1, 2)
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        height = self.scene.sensor.camera_height_m
        yaw = np.arctan2(pts[:, 1] - xy[:, 1], pts[:, 0] - xy[:, 0])
        pitch = look_at_pitch(xy, height, pts)
        return camera_poses(np.column_stack([xy, yaw]), height, pitch)

    def observable_mask(self, class_name: str) -> NDArray[np.bool_]:
        """Which resting points some reachable view can see, for objects of a class.

        Point i of :attr:`free_points` is observable when, for at least one position x of
        :attr:`observer_positions`, it lies in E (:meth:`EffectiveRegion.contains`, class
        ``class_name``) of the pose :meth:`observer_poses` builds (camera over x facing the
        point, head tilted toward it): in range ``[min_range, range of the size class]``, inside
        the vertical field of view after the tilt is clipped, not occluded by static boxes other
        than the class's own.

        Vectorised in rounds: every point first tries its 16 nearest positions, the points still
        unseen their 128 nearest, the rest every position; each round prefilters range and tilt
        in numpy and sends all surviving pairs to :meth:`EffectiveRegion.contains_pairs` (one
        ray cast per chunk of its ``max_pairs_per_chunk`` pairs). Rounds only save casts: the
        answer is the "any" over all positions. Cached per (canonical class, size class).

        Parameters
        ----------
        class_name : a vocabulary class (any phrase) or a size class (then every box occludes).

        Returns
        -------
        (F,) bool over :attr:`free_points` (read-only).
        """
        key = self.region.resolve(class_name)
        mask = self._observable.get(key)
        if mask is None:
            seen_from = self._compute_observable(class_name)
            seen_from.setflags(write=False)
            mask = seen_from >= 0
            mask.setflags(write=False)
            self._observable[key] = mask
            self._seen_from[key] = seen_from
        return mask

    def observing_position(self, class_name: str) -> NDArray[np.intp]:
        """(F,) for each resting point, the index into :attr:`observer_positions` of one reachable
        position that sees it (the first :meth:`observable_mask` found; -1: none): a view pose
        known to see the point (:meth:`observer_poses`)."""
        self.observable_mask(class_name)
        return self._seen_from[self.region.resolve(class_name)]

    def _compute_observable(self, class_name: str) -> NDArray[np.intp]:
        points, positions = self.resting_points(class_name), self.observer_positions
        n_points, n_positions = points.shape[0], positions.shape[0]
        seen_from = np.full(n_points, -1, dtype=np.intp)
        if n_points == 0 or n_positions == 0:
            return seen_from
        seen = np.zeros(n_points, dtype=bool)
        reach = self.region.max_range_m(class_name) * (1.0 + _SLACK)
        todo = np.arange(n_points)
        done_k = 0
        for k in (*_OBSERVER_ROUNDS, n_positions):  # three rounds, not a loop over points
            k = min(k, n_positions)
            if todo.size == 0 or k <= done_k:
                continue
            if k < n_positions:
                _, nearest = self._observer_tree.query(
                    points[todo, :2], k=k, distance_upper_bound=reach
                )
                nearest = np.asarray(nearest).reshape(todo.size, k)[:, done_k:]
                rows = np.repeat(todo, nearest.shape[1])
                pos = nearest.ravel()
                valid = pos < n_positions  # cKDTree marks missing neighbours with n
                rows, pos = rows[valid], pos[valid]
                hit = self._views_see(class_name, rows, pos)
                self._record(seen, seen_from, rows[hit], pos[hit])
            else:
                per_chunk = max(1, _OBSERVER_CHUNK_PAIRS // n_positions)
                for c0 in range(0, todo.size, per_chunk):  # chunks of the remaining points
                    chunk = todo[c0 : c0 + per_chunk]
                    rows = np.repeat(chunk, n_positions)
                    pos = np.tile(np.arange(n_positions), chunk.size)
                    hit = self._views_see(class_name, rows, pos)
                    self._record(seen, seen_from, rows[hit], pos[hit])
            done_k = k
            todo = todo[~seen[todo]]
        return seen_from

    @staticmethod
    def _record(
        seen: NDArray[np.bool_], seen_from: NDArray[np.intp], rows: NDArray[np.intp], pos: NDArray[np.intp]
    ) -> None:
        """Mark points ``rows`` seen, each from the first of its ``pos`` (nearest first)."""
        first = np.unique(rows, return_index=True)[1]
        new = ~seen[rows[first]]
        seen_from[rows[first][new]] = pos[first][new]
        seen[rows] = True

    def _views_see(
        self, class_name: str, point_index: NDArray[np.int64], position_index: NDArray[np.int64]
    ) -> NDArray[np.bool_]:
        """(s,) whether resting point ``point_index[i]`` is in E of the observer pose at
        ``position_index[i]``: cheap range and tilt prefilter, then contains_pairs (exact)."""
        pts = self.resting_points(class_name)[point_index]
        xy = self.observer_positions[position_index]
        sensor = self.scene.sensor
        horizontal = np.hypot(pts[:, 0] - xy[:, 0], pts[:, 1] - xy[:, 1])
        drop = sensor.camera_height_m - pts[:, 2]  # [m], positive below the camera
        squared = horizontal * horizontal + drop * drop
        max_range = self.region.max_range_m(class_name)
        # Angle below the horizon [rad]; after the clipped tilt it must stay within vfov / 2.
        below = np.arctan2(drop, np.maximum(horizontal, 1e-6))
        off_axis = np.abs(below - np.clip(below, -MAX_PITCH_RAD, MAX_PITCH_RAD))
        keep = np.flatnonzero(
            (squared >= sensor.min_range_m**2 * (1.0 - _SLACK))
            & (squared <= max_range**2 * (1.0 + _SLACK))
            & (off_axis <= 0.5 * float(sensor.vfov_rad) + _SLACK)
        )
        out = np.zeros(point_index.shape[0], dtype=bool)
        if keep.size:
            T = self.observer_poses(xy[keep], pts[keep])
            out[keep] = self.region.contains_pairs(T, pts[keep], class_name)
        return out

    def observable_points(self, class_name: str) -> NDArray[np.float64]:
        """(Q, 3) the resting points [m] some reachable view can see (:meth:`observable_mask`)."""
        return self.resting_points(class_name)[self.observable_mask(class_name)]

    def sample_observable(
        self,
        class_name: str,
        n: int,
        rng: np.random.Generator,
        top_share: float = TOP_SHARE,
    ) -> NDArray[np.float64]:
        """``n`` observable resting points (n, 3) [m], drawn like :meth:`sample_free`.

        ``top_share`` of the draws (default :data:`TOP_SHARE`) on observable furniture-top
        points, the rest on observable floor points, uniform over each (all on one kind if the
        other has none); :meth:`sample_free` if no resting point is observable.
        """
        mask = self.observable_mask(class_name)
        points = self.resting_points(class_name)
        n_floor = self.floor_points.shape[0]
        floor = points[:n_floor][mask[:n_floor]]
        top = points[n_floor:][mask[n_floor:]]
        if floor.shape[0] == 0 and top.shape[0] == 0:
            return self.sample_free(n, rng)
        if floor.shape[0] == 0 or top.shape[0] == 0:
            both = floor if top.shape[0] == 0 else top
            return both[rng.integers(0, both.shape[0], size=n)]
        on_top = rng.random(n) < top_share
        out = floor[rng.integers(0, floor.shape[0], size=n)]
        out[on_top] = top[rng.integers(0, top.shape[0], size=int(on_top.sum()))]
        return out

    def snap_to_observable(
        self, class_name: str, points: NDArray[np.float64], max_distance_m: float = 0.6
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Move points to their nearest observable resting point (3-D distance).

        Parameters
        ----------
        class_name : the class whose observability counts.
        points : (n, 3) points [m].
        max_distance_m : farther than this [m] from every observable point, a point stays put.

        Returns
        -------
        ``(snapped (n, 3) [m], ok (n,) bool)``; ``ok`` is False (and the row unchanged) where
        the nearest observable point is farther than ``max_distance_m`` or none exists.

        Raises
        ------
        ValueError
            If ``points`` is not (n, 3) or ``max_distance_m`` is negative or not finite.
        """
        pts = _as_points(points, "points")
        if not (np.isfinite(max_distance_m) and max_distance_m >= 0.0):
            raise ValueError(f"max_distance_m must be finite and >= 0 [m], got {max_distance_m!r}")
        key = self.region.resolve(class_name)
        observable = self.observable_points(class_name)
        snapped = pts.copy()
        if observable.shape[0] == 0 or pts.shape[0] == 0:
            return snapped, np.zeros(pts.shape[0], dtype=bool)
        tree = self._observable_trees.get(key)
        if tree is None:
            from scipy.spatial import cKDTree

            tree = self._observable_trees[key] = cKDTree(observable)
        distance, nearest = tree.query(pts, k=1)
        ok = np.asarray(distance <= max_distance_m)
        snapped[ok] = observable[nearest[ok]]
        return snapped, ok

    def nearest_resting(
        self, class_name: str, points: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Distance [m] (n,) and index (n,) of each point's nearest :meth:`resting_points` point
        (3-D; one cKDTree per class, built once)."""
        key = ("resting", *self.region.resolve(class_name))
        tree = self._observable_trees.get(key)
        if tree is None:
            from scipy.spatial import cKDTree

            tree = self._observable_trees[key] = cKDTree(self.resting_points(class_name))
        distance, nearest = tree.query(np.asarray(points, dtype=np.float64).reshape(-1, 3), k=1)
        return np.asarray(distance, dtype=np.float64), np.asarray(nearest, dtype=np.intp)

    def unobservable_mass(
        self, class_name: str, positions: NDArray[np.float64], weights: NDArray[np.float64]
    ) -> float:
        """Weight of the particles that no reachable view can see.

        Approximation: a particle stands for its nearest resting point (any point of
        :attr:`free_points`, observable or not); it counts as observable when that point is
        within :data:`PARTICLE_TO_LATTICE_M` (3-D) and :meth:`observable_mask` holds there.
        Particles farther from every resting point (in the air, inside furniture) count as
        unobservable. No ray is cast per particle.

        Parameters
        ----------
        class_name : the class whose observability counts.
        positions : (M, 3) particle positions [m].
        weights : (M,) non-negative linear weights (not logs); the result is their sum over the
            unobservable particles, so pass normalised weights to get a share in [0, 1].

        Returns
        -------
        The unobservable weight (0.0 for no particles).

        Raises
        ------
        ValueError
            On bad shapes, or weights that are negative or not finite.
        """
        pts = _as_points(positions, "positions")
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (pts.shape[0],):
            raise ValueError(f"weights must have shape ({pts.shape[0]},), got {w.shape}")
        if not np.all(np.isfinite(w) & (w >= 0.0)):
            raise ValueError("weights must be finite and >= 0 (linear weights, not log-weights)")
        if pts.shape[0] == 0:
            return 0.0
        mask = self.observable_mask(class_name)
        if self.free_points.shape[0] == 0:
            return float(w.sum())
        distance, nearest = self.nearest_resting(class_name, pts)
        seen = (distance <= PARTICLE_TO_LATTICE_M) & mask[nearest]
        return float(w[~seen].sum())

    def environment(self) -> BeliefEnvironment:
        """Rooms and free space as the particle filter wants them."""
        return BeliefEnvironment(rooms=self.rooms, free_space=self.sample_free)

    @classmethod
    def from_occupancy_map(
        cls,
        map_yaml_path: str,
        rooms: Sequence[Room] = (),
        landmarks: Sequence[SceneObject] = (),
        config: WorldConfig | None = None,
        **scene_options: Any,
    ) -> SearchWorld:
        """The map of a real robot: a ROS map_server ``.yaml`` + image, your rooms and landmarks.

        ``scene_options`` go to :func:`slim_fg.scene.occupancy.scene_from_occupancy_map`
        (``sensor``, ``robot``, ``start_pose``, ...).
        """
        from slim_fg.scene.occupancy import scene_from_occupancy_map

        scene = scene_from_occupancy_map(map_yaml_path, rooms, landmarks, **scene_options)
        return cls(scene, config)

    def observation(
        self, T_world_camera: NDArray[np.float64], detections: Sequence[Detection] = ()
    ) -> Observation:
        """Wrap a real camera pose (4, 4) and your detector's output as an Observation with E.

        SearchError unless the camera stands inside the map over free floor
        (:meth:`check_camera_position`)."""
        T = check_rigid_pose(T_world_camera)
        self.check_camera_position(T)
        return Observation(T, tuple(detections), self.region.region_test(T))

    def check_camera_position(self, T_world_camera: NDArray[np.float64]) -> None:
        """SearchError unless the camera's position is finite, inside the map's bounds and not
        inside a wall or other obstacle: its (x, y) must lie off the obstacles' footprints
        (signed distance on the navigation grid > 0). A camera on the robot stands over free
        floor; ``np.eye(4)`` at a map's corner wall is a pose the robot cannot have taken."""
        from slim_fg.errors import SearchError

        T = np.asarray(T_world_camera, dtype=np.float64)
        p = T[:3, 3] if T.shape == (4, 4) else np.full(3, np.nan)
        lo, hi = self.scene.bounds_min, self.scene.bounds_max
        where = ", ".join(f"{v:.3f}" for v in p)
        if not np.all(np.isfinite(p)) or np.any(p < lo) or np.any(p > hi):
            box = " x ".join(f"[{a:.2f}, {b:.2f}]" for a, b in zip(lo, hi))
            raise SearchError(f"camera position ({where}) is outside the map {box} m")
        if float(self.navigation.obstacle_distance_m(p[None, :2])[0]) <= 0.0:
            raise SearchError(
                f"camera position ({where}) is inside a wall or obstacle of the map; a camera "
                "stands over free floor (is the pose in the map's frame?)"
            )

    def clearance_m(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed clearance of the robot base at ``xy`` (n, 2) [m], positive where it fits."""
        return self.navigation.clearance_m(xy)
