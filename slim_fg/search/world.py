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
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import BeliefEnvironment, RoomRegion
from slim_fg.observation import Detection, Observation
from slim_fg.scene.model import Room, Scene, SceneObject
from slim_fg.scene.navigation import NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import EffectiveRegion

#: Spacing of the free-space lattice used for uniform initialisation [m].
FREE_SPACE_STEP_M = 0.2
#: Height of a resting object's centre above its surface [m] (a cup's half height).
RESTING_HEIGHT_M = 0.05
#: Share of the uniform prior on furniture tops (the rest on the floor): the floor's area is
#: ten times the tops' in a home, but small objects far more often stand on furniture.
TOP_SHARE = 0.5
#: Household objects stand at most this high [m] (a cup on a shelf or a fridge top); the rooms
#: enter the belief as prisms up to this height, not up to the ceiling, so that no belief mass
#: drifts into the band under the ceiling that no view ever clears.
OBJECT_MAX_HEIGHT_M = 1.8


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
        and the uniform share of reinvigoration [m].
    """

    def __init__(self, scene: Scene, config: WorldConfig | None = None) -> None:
        cfg = config if config is not None else WorldConfig()
        self.scene = scene
        self.config = cfg
        self.geometry = WorldGeometry.from_scene(scene, resolution_m=cfg.voxel_resolution_m)
        self.navigation = NavigationGrid.from_scene(scene, resolution_m=cfg.navigation_resolution_m)
        self.region = EffectiveRegion(self.geometry, scene.sensor)
        self.rooms: tuple[RoomRegion, ...] = tuple(
            RoomRegion(r.id, r.class_name, r.polygon, r.z_min, min(r.z_max, r.z_min + OBJECT_MAX_HEIGHT_M))
            for r in scene.rooms
        )
        self.floor_points, self.top_points = self._resting_points(cfg.free_space_step_m)
        self.free_points = np.vstack([self.floor_points, self.top_points])

    def _resting_points(self, step: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Where an object may rest: the floor and the tops of furniture, on an even lattice.

        Household objects stand on something (SLiM's particles are object centres): the
        lattice covers the floor inside the rooms (outside walls and obstacles) and the top
        face of every static box lower than :data:`OBJECT_MAX_HEIGHT_M`, ``step`` apart in x and
        y, each point :data:`RESTING_HEIGHT_M` above its surface. Uniform over the points is
        uniform over the resting area. Returns the floor points (F, 3) and the top points (T, 3).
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
        for box in boxes:
            top = box.z_max
            if top >= OBJECT_MAX_HEIGHT_M or top <= lo[2] + 1e-6:
                continue
            half = 0.5 * np.asarray(box.size[:2], dtype=np.float64)
            u = np.arange(-half[0] + step / 2, half[0], step) if half[0] * 2 > step else np.zeros(1)
            v = np.arange(-half[1] + step / 2, half[1], step) if half[1] * 2 > step else np.zeros(1)
            local = np.stack(np.meshgrid(u, v, indexing="ij"), axis=-1).reshape(-1, 2)
            world_xy = local @ box.rotation[:2, :2].T + box.center[:2]
            parts.append(np.column_stack([world_xy, np.full(world_xy.shape[0], top + RESTING_HEIGHT_M)]))
        floor_points = parts[0]
        top_points = np.vstack(parts[1:]) if len(parts) > 1 else np.zeros((0, 3))
        floor_points = floor_points[self.scene.in_bounds(floor_points)]
        top_points = top_points[self.scene.in_bounds(top_points)] if top_points.shape[0] else top_points
        return floor_points, top_points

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
        """Wrap a real camera pose (4, 4) and your detector's output as an Observation with E."""
        T = np.asarray(T_world_camera, dtype=np.float64)
        return Observation(T, tuple(detections), self.region.region_test(T))

    def clearance_m(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed clearance of the robot base at ``xy`` (n, 2) [m], positive where it fits."""
        return self.navigation.clearance_m(xy)
