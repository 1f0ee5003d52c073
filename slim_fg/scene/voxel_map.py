"""Static 3-D geometry of a scene: an open3d voxel occupancy map, object boxes, ray casters.

Input: a :class:`slim_fg.scene.model.Scene`. Output: a :class:`WorldGeometry` holding

* the occupancy of the static geometry (:meth:`Scene.static_boxes`: walls, obstacles,
  furniture and every non-target object) as a dense boolean voxel array and as an open3d
  ``VoxelGrid`` (resolution configurable, default 0.05 m), queried for many points at once;
* every object's box as an open3d ``OrientedBoundingBox``;
* a :class:`~slim_fg.scene.ray_casting.BoxRaycaster` (open3d ``RaycastingScene``) over the
  static boxes, and per-class casters that leave out the boxes of one class (used by the
  effective-region test, so that a landmark's particles at its true place are not hidden by the
  landmark's own box).

A voxel is occupied when its centre lies inside a static box; boxes thinner than one voxel are
widened to one voxel so that thin walls never vanish from the map.

Targets are not static geometry (they move between trials), so one :class:`WorldGeometry` serves
every trial of a map whatever the target placements.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.scene.model import Box, Scene
from slim_fg.scene.ray_casting import BoxRaycaster
from slim_fg.scene.validation import MAX_SCENE_VOXELS

#: Default voxel edge [m] (issue 4: 0.05 m).
DEFAULT_RESOLUTION_M = 0.05


def _as_points(points: NDArray[np.float64]) -> NDArray[np.float64]:
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1:
        array = array.reshape(1, -1)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {array.shape}")
    return array


class WorldGeometry:
    """Occupancy voxels, object boxes and ray casters of one scene's static geometry.

    Build with :meth:`from_scene`.

    Attributes
    ----------
    scene : the scene it was built from.
    resolution_m : voxel edge [m].
    origin_m : (3,) world position of voxel (0, 0, 0)'s lower corner (= ``scene.bounds_min``).
    occupancy : (nx, ny, nz) bool, True for occupied voxels.
    static_boxes, static_ids, static_classes : the static boxes, their ids and their vocabulary
        class (None for anonymous obstacles), element by element.
    raycaster : caster over every static box.
    """

    def __init__(
        self,
        scene: Scene,
        resolution_m: float,
        occupancy: NDArray[np.bool_],
    ) -> None:
        self.scene = scene
        self.resolution_m = float(resolution_m)
        self.origin_m = np.asarray(scene.bounds_min, dtype=np.float64).copy()
        self.occupancy = occupancy
        self.static_boxes: tuple[Box, ...] = scene.static_boxes()
        self.static_ids: tuple[str, ...] = scene.static_box_ids()
        self.static_classes: tuple[str | None, ...] = tuple(
            [None] * len(scene.obstacles) + [o.class_name for o in scene.landmarks()]
        )
        self.raycaster = BoxRaycaster(self.static_boxes, self.static_ids)
        self._class_casters: dict[str, BoxRaycaster] = {}

    # --- construction ------------------------------------------------------------------
    @classmethod
    def from_scene(cls, scene: Scene, resolution_m: float = DEFAULT_RESOLUTION_M) -> WorldGeometry:
        """Voxelise the static geometry of ``scene``.

        Parameters
        ----------
        scene : the scene.
        resolution_m : voxel edge [m], > 0.

        Returns
        -------
        WorldGeometry.

        Raises
        ------
        SceneError
            If ``resolution_m`` is not positive or the grid would exceed 200 million voxels.
        """
        resolution_m = float(resolution_m)
        if not resolution_m > 0.0:
            raise SceneError(f"voxel resolution_m must be > 0, got {resolution_m}")
        lo, hi = scene.bounds_min, scene.bounds_max
        shape = np.maximum(np.ceil((hi - lo) / resolution_m - 1e-9).astype(np.int64), 1)
        if int(np.prod(shape)) > MAX_SCENE_VOXELS:
            raise SceneError(
                f"scene {scene.name!r}: a {resolution_m} m voxel grid over bounds "
                f"{lo.tolist()}..{hi.tolist()} has {int(np.prod(shape))} voxels; use a coarser "
                "resolution"
            )
        occupancy = np.zeros(tuple(int(s) for s in shape), dtype=bool)
        for box in scene.static_boxes():  # loop over boxes (tens), each filled vectorised
            _fill_box(occupancy, lo, resolution_m, box)
        return cls(scene, resolution_m, occupancy)

    # --- occupancy ---------------------------------------------------------------------
    def voxel_index(
        self, points: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Voxel indices of points.

        Parameters
        ----------
        points : (n, 3) world points [m].

        Returns
        -------
        ``(index (n, 3) int64, inside (n,) bool)``; ``index`` is clipped to the grid where
        ``inside`` is False.
        """
        pts = _as_points(points)
        raw = np.floor((pts - self.origin_m) / self.resolution_m).astype(np.int64)
        shape = np.array(self.occupancy.shape)
        inside = np.all((raw >= 0) & (raw < shape), axis=1)
        return np.clip(raw, 0, shape - 1), inside

    def voxel_centers(self, index: NDArray[np.int64]) -> NDArray[np.float64]:
        """(n, 3) world centres [m] of voxels ``index`` (n, 3)."""
        return self.origin_m + (np.asarray(index, dtype=np.float64) + 0.5) * self.resolution_m

    def is_occupied(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """True for points in an occupied voxel (points outside the bounds: False).

        Parameters
        ----------
        points : (n, 3) world points [m].

        Returns
        -------
        (n,) bool.
        """
        index, inside = self.voxel_index(points)
        occupied = self.occupancy[index[:, 0], index[:, 1], index[:, 2]]
        return np.asarray(occupied & inside)

    @property
    def n_occupied(self) -> int:
        """Number of occupied voxels."""
        return int(np.count_nonzero(self.occupancy))

    @cached_property
    def voxel_grid(self) -> Any:
        """The occupancy as an ``open3d.geometry.VoxelGrid`` (built on first use)."""
        import open3d as o3d

        index = np.argwhere(self.occupancy)
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(self.voxel_centers(index)))
        upper = self.origin_m + np.array(self.occupancy.shape) * self.resolution_m
        return o3d.geometry.VoxelGrid.create_from_point_cloud_within_bounds(
            cloud, self.resolution_m, self.origin_m, upper
        )

    def is_occupied_open3d(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Same as :meth:`is_occupied`, answered by open3d's ``VoxelGrid.check_if_included``."""
        import open3d as o3d

        pts = _as_points(points)
        included = self.voxel_grid.check_if_included(o3d.utility.Vector3dVector(pts))
        return np.asarray(included, dtype=bool)

    # --- objects -------------------------------------------------------------------------
    @cached_property
    def object_obbs(self) -> dict[str, Any]:
        """Every object's box (at its current placement) as an open3d ``OrientedBoundingBox``."""
        return {o.id: oriented_bounding_box(o.box) for o in self.scene.objects}

    def points_in_object(self, object_id: str, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(n,) True for (n, 3) points inside object ``object_id``'s oriented bounding box."""
        import open3d as o3d

        pts = _as_points(points)
        if object_id not in self.object_obbs:
            raise KeyError(f"scene {self.scene.name!r} has no object {object_id!r}")
        inside = np.zeros(pts.shape[0], dtype=bool)
        indices = self.object_obbs[object_id].get_point_indices_within_bounding_box(
            o3d.utility.Vector3dVector(pts)
        )
        inside[np.asarray(indices, dtype=np.int64)] = True
        return inside

    # --- ray casting -------------------------------------------------------------------
    def static_index(self, box_id: str) -> int:
        """Index of static box ``box_id`` in :attr:`static_boxes` (-1 if it is not static)."""
        try:
            return self.static_ids.index(box_id)
        except ValueError:
            return -1

    def raycaster_without(self, class_name: str | None) -> BoxRaycaster:
        """Caster over the static boxes minus every object of ``class_name`` (cached).

        ``None`` or a class with no static object gives :attr:`raycaster` itself.
        """
        if class_name is None or class_name not in self.static_classes:
            return self.raycaster
        if class_name not in self._class_casters:
            keep = [k for k, c in enumerate(self.static_classes) if c != class_name]
            self._class_casters[class_name] = BoxRaycaster(
                [self.static_boxes[k] for k in keep], [self.static_ids[k] for k in keep]
            )
        return self._class_casters[class_name]

    def same_static_geometry(self, scene: Scene) -> bool:
        """Whether ``scene`` has exactly this geometry's static boxes (targets may differ)."""
        if scene.static_box_ids() != self.static_ids:
            return False
        return all(
            np.array_equal(a.center, b.center) and np.array_equal(a.size, b.size) and a.yaw == b.yaw
            for a, b in zip(scene.static_boxes(), self.static_boxes)
        )


def oriented_bounding_box(box: Box) -> Any:
    """``box`` as an ``open3d.geometry.OrientedBoundingBox``."""
    import open3d as o3d

    return o3d.geometry.OrientedBoundingBox(
        np.asarray(box.center, dtype=np.float64),
        np.asarray(box.rotation, dtype=np.float64),
        np.asarray(box.size, dtype=np.float64),
    )


def _fill_box(
    occupancy: NDArray[np.bool_], origin: NDArray[np.float64], resolution: float, box: Box
) -> None:
    """Mark the voxels whose centre lies in ``box`` (widened to >= one voxel per axis)."""
    size = np.maximum(box.size, resolution * (1.0 + 1e-6))
    grown = Box(center=box.center, size=size, yaw=box.yaw)
    lo, hi = grown.aabb()
    shape = np.array(occupancy.shape)
    i0 = np.clip(np.floor((lo - origin) / resolution - 0.5).astype(np.int64), 0, shape)
    i1 = np.clip(np.ceil((hi - origin) / resolution - 0.5).astype(np.int64) + 1, 0, shape)
    if np.any(i1 <= i0):
        return
    axes = [np.arange(i0[k], i1[k]) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    centers = origin + (grid + 0.5) * resolution
    inside = grown.contains(centers)
    hit = grid[inside]
    occupancy[hit[:, 0], hit[:, 1], hit[:, 2]] = True
