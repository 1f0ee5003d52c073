"""Sensing and distance sanity of a scene: is the start free, and can every target be found?

Input: a :class:`slim_fg.scene.model.Scene`. Output: a :class:`WorldSanityReport` listing, for
every placement of every target, how many free view poses reachable from the start see it
(detector geometry, before P_TP) and the shortest path to one of them.

Candidate view poses stand on rings around the target (radii from ``min_range_m`` + 0.2 m to the
class's effective range, 24 bearings each) and face the target with a level camera at the
sensor's height. This is a cross-check of the world geometry (navigation grid + ray-cast
detector), independent of the scene loader's own validation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slim_fg.scene.model import Scene
from slim_fg.scene.navigation import NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import Detector, camera_poses


@dataclass(frozen=True)
class PlacementSanity:
    """Sanity of one target placement.

    Attributes
    ----------
    target_id, class_name : the target.
    placement_index : which placement.
    n_candidates : ring poses tried.
    n_reachable : of those, free and reachable from the start.
    n_seeing : of those, poses from which the target is detectable.
    best_path_m : shortest path length from the start to a seeing pose [m] (inf if none).
    """

    target_id: str
    class_name: str
    placement_index: int
    n_candidates: int
    n_reachable: int
    n_seeing: int
    best_path_m: float

    @property
    def ok(self) -> bool:
        return self.n_seeing > 0


@dataclass(frozen=True)
class WorldSanityReport:
    """Outcome of :func:`world_sanity`.

    Attributes
    ----------
    scene_name : the scene.
    start_free : whether the robot fits at its start pose.
    start_clearance_m : the robot's clearance there [m].
    free_area_m2 : free floor area reachable from the start [m^2].
    placements : one entry per target placement.
    """

    scene_name: str
    start_free: bool
    start_clearance_m: float
    free_area_m2: float
    placements: tuple[PlacementSanity, ...]

    @property
    def ok(self) -> bool:
        return self.start_free and all(p.ok for p in self.placements)

    def problems(self) -> list[str]:
        """One line per failed check (empty when :attr:`ok`)."""
        lines = []
        if not self.start_free:
            lines.append(
                f"{self.scene_name}: start pose not free (clearance {self.start_clearance_m:.3f} m)"
            )
        for p in self.placements:
            if not p.ok:
                lines.append(
                    f"{self.scene_name}: target {p.target_id!r} placement {p.placement_index} "
                    f"is seen from no reachable free pose ({p.n_reachable} reachable of "
                    f"{p.n_candidates} tried)"
                )
        return lines


def world_sanity(
    scene: Scene,
    geometry: WorldGeometry | None = None,
    grid: NavigationGrid | None = None,
    *,
    n_radii: int = 6,
    n_bearings: int = 24,
) -> WorldSanityReport:
    """Check that the start is free and that every target placement can be seen (see module doc).

    Parameters
    ----------
    scene : the scene.
    geometry, grid : prebuilt geometry / navigation grid (built from ``scene`` if None).
    n_radii, n_bearings : ring sampling of the candidate view poses.

    Returns
    -------
    WorldSanityReport.
    """
    geometry = geometry if geometry is not None else WorldGeometry.from_scene(scene)
    grid = grid if grid is not None else NavigationGrid.from_scene(scene)
    start = np.array(scene.start_pose[:2])
    start_free = bool(grid.is_free(start)[0])
    clearance = float(grid.clearance_m(start)[0])
    field = grid.distances_from(start)
    reachable_cells = np.isfinite(field.cell_distance_m)
    area = float(np.count_nonzero(reachable_cells)) * grid.resolution_m**2
    sensor = scene.sensor
    results = []
    for target in scene.targets():  # loop over targets and their placements (a handful)
        for k in range(len(target.placements)):
            placed = scene.with_placements({target.id: k})
            detector = Detector(placed, geometry)
            index = detector.object_ids.index(target.id)
            center = placed.object(target.id).box.center
            max_range = float(detector.max_range_m[index])
            radii = np.linspace(sensor.min_range_m + 0.2, 0.95 * max_range, n_radii)
            bearings = np.linspace(-np.pi, np.pi, n_bearings, endpoint=False)
            rr, bb = np.meshgrid(radii, bearings, indexing="ij")
            xy = center[:2] + np.stack([rr * np.cos(bb), rr * np.sin(bb)], axis=-1).reshape(-1, 2)
            yaw = np.arctan2(center[1] - xy[:, 1], center[0] - xy[:, 0])
            path = field.at(xy)
            ok = np.flatnonzero(np.isfinite(path))
            poses = camera_poses(np.column_stack([xy, yaw])[ok], sensor.camera_height_m)
            seeing = np.array(
                [bool(detector.detectable(T)[index]) for T in poses], dtype=bool
            )  # loop over candidate poses, each one batched ray query
            best = float(path[ok][seeing].min()) if seeing.any() else float("inf")
            results.append(
                PlacementSanity(
                    target.id,
                    target.class_name,
                    k,
                    int(xy.shape[0]),
                    int(ok.size),
                    int(np.count_nonzero(seeing)),
                    best,
                )
            )
    return WorldSanityReport(scene.name, start_free, clearance, area, tuple(results))
