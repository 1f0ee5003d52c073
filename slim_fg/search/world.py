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

from slim_fg.location_belief import BeliefEnvironment, RoomRegion, free_space_sampler
from slim_fg.observation import Detection, Observation
from slim_fg.scene.model import Room, Scene, SceneObject
from slim_fg.scene.navigation import NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import EffectiveRegion

#: Spacing of the free-space lattice used for uniform initialisation [m].
FREE_SPACE_STEP_M = 0.2
#: Heights of the free-space lattice [m]: floor level to the top of a tall shelf.
FREE_SPACE_HEIGHTS_M = (0.1, 0.45, 0.8, 1.15, 1.5)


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
    rooms : rooms as fixed regions for the belief.
    free_points : (F, 3) points inside rooms and outside walls, for uniform initialisation [m].
    """

    def __init__(self, scene: Scene, config: WorldConfig | None = None) -> None:
        cfg = config if config is not None else WorldConfig()
        self.scene = scene
        self.config = cfg
        self.geometry = WorldGeometry.from_scene(scene, resolution_m=cfg.voxel_resolution_m)
        self.navigation = NavigationGrid.from_scene(scene, resolution_m=cfg.navigation_resolution_m)
        self.region = EffectiveRegion(self.geometry, scene.sensor)
        self.rooms: tuple[RoomRegion, ...] = tuple(
            RoomRegion(r.id, r.class_name, r.polygon, r.z_min, r.z_max) for r in scene.rooms
        )
        self.free_points = self._free_points(cfg.free_space_step_m)

    def _free_points(self, step: float) -> NDArray[np.float64]:
        lo, hi = self.scene.bounds_min, self.scene.bounds_max
        xs = np.arange(lo[0] + step / 2, hi[0], step)
        ys = np.arange(lo[1] + step / 2, hi[1], step)
        zs = np.array(
            [z for z in FREE_SPACE_HEIGHTS_M if lo[2] <= z <= hi[2]] or [0.5 * (lo[2] + hi[2])]
        )
        grid = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
        keep = np.ones(grid.shape[0], dtype=bool)
        if self.scene.rooms:
            in_room = np.zeros(grid.shape[0], dtype=bool)
            for room in self.scene.rooms:  # a loop over rooms (few), vectorised over points
                in_room |= room.contains(grid)
            keep &= in_room
        for obstacle in self.scene.obstacles:  # walls and anonymous obstacles (tens)
            keep &= ~obstacle.box.contains(grid)
        points = grid[keep]
        if points.shape[0] == 0:
            points = grid
        return points

    def environment(self) -> BeliefEnvironment:
        """Rooms and free space as the particle filter wants them."""
        return BeliefEnvironment(rooms=self.rooms, free_space=free_space_sampler(self.free_points))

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
