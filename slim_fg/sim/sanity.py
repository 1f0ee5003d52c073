"""Can every target placement be found? Detectability of a placement from reachable poses.

Input: a :class:`slim_fg.scene.model.Scene` (with its geometry and navigation grid).
Output: per target placement a :class:`PlacementDetectability` (the shortest path from the start
to a pose that detects the target there, ``inf`` if none, and why not), and a
:class:`WorldSanityReport` that adds whether the start pose is free.

A placement is *detectable* when some free cell of the navigation grid, reachable from the
scene's start pose and within the class's effective range of the target's centre, gives a camera
pose (at the sensor's height, facing the target, head tilted toward its centre by
:func:`slim_fg.view_planning.geometry.look_at_pitch`, at most 0.8 rad) from which the simulated detector
detects the target (:meth:`slim_fg.sim.detector.Detector.detectable`, geometry only, before
P_TP). The cells are tried in order of path length from the start, so the first hit is the
oracle's shortest path (:func:`nearest_detecting_path_m`; the search's
``slim_fg.search.episode.oracle_path_length`` calls it). This one test serves the oracle, the
scene importer (which drops undetectable placements), ``slim-fg scene check`` (which rejects
them) and the benchmark (which skips placements marked unsearchable).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.scene.model import Box, Scene, SceneObject
from slim_fg.scene.navigation import DistanceField, NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import Detector, camera_poses
from slim_fg.view_planning.geometry import look_at_pitch

#: At most this many candidate poses (the nearest by path) are tried per placement: the oracle's
#: cap, so that "detectable" and "finite oracle" agree.
MAX_DETECTION_POSES = 4000
#: A box whose bottom lies at most this far above a placement's top covers it ("under") [m].
COVER_GAP_M = 0.6


def detects_from(
    detector: Detector, object_index: int, xy: NDArray[np.float64], camera_height_m: float
) -> NDArray[np.bool_]:
    """(n,) True where a camera at ``xy`` facing object ``object_index``, tilted toward it, detects it.

    Parameters
    ----------
    detector : the trial's detector (the object at the placement under test).
    object_index : index into ``detector.object_ids``.
    xy : (n, 2) camera positions [m].
    camera_height_m : optical-centre height [m].
    """
    centre = detector.centers[object_index]
    points = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    yaw = np.arctan2(centre[1] - points[:, 1], centre[0] - points[:, 0])
    pitch = look_at_pitch(points, camera_height_m, np.broadcast_to(centre, (points.shape[0], 3)))
    poses = camera_poses(np.column_stack([points, yaw]), camera_height_m, pitch)
    return detector.detectable_from(poses, object_index)  # every pose's rays in one cast


@dataclass(frozen=True)
class _Candidates:
    """Free cells within range of a target, reachable ones sorted by path length."""

    n_in_range: int
    xy: NDArray[np.float64]  # (k, 2) reachable, nearest (by path) first [m]
    path_m: NDArray[np.float64]  # (k,) [m]


def _candidates(
    detector: Detector, object_index: int, grid: NavigationGrid, field: DistanceField
) -> _Candidates:
    xy = grid.cell_center(np.argwhere(grid.free))
    centre = detector.centers[object_index]
    near = np.linalg.norm(xy - centre[:2], axis=1) <= float(detector.max_range_m[object_index])
    xy = xy[near]
    if xy.shape[0] == 0:
        return _Candidates(0, np.zeros((0, 2)), np.zeros(0))
    dist = field.at(xy)
    order = np.argsort(dist, kind="stable")
    order = order[np.isfinite(dist[order])]
    return _Candidates(int(xy.shape[0]), xy[order], dist[order])


def nearest_detecting_path_m(
    detector: Detector,
    object_id: str,
    grid: NavigationGrid,
    field: DistanceField,
    *,
    camera_height_m: float | None = None,
    max_poses: int = MAX_DETECTION_POSES,
) -> float:
    """Shortest path [m] from the start to a pose that detects ``object_id``; ``inf`` if none.

    Parameters
    ----------
    detector : the trial's detector (the object at the placement under test).
    object_id : the object (a target) to detect.
    grid : the navigation grid (free cells are the candidate positions).
    field : distances from the start (``grid.distances_from(start_xy)``).
    camera_height_m : optical-centre height [m] (default: the detector's sensor).
    max_poses : try at most this many poses, the nearest by path first.
    """
    index = detector.object_ids.index(object_id)
    height = float(detector.sensor.camera_height_m if camera_height_m is None else camera_height_m)
    found = _first_detecting(
        detector, index, _candidates(detector, index, grid, field), height, max_poses
    )
    return float("inf") if found is None else found


def _first_detecting(
    detector: Detector, index: int, cands: _Candidates, height: float, max_poses: int
) -> float | None:
    """Path length [m] of the first candidate (by path) that detects object ``index``."""
    step = 64
    for lo in range(0, min(cands.xy.shape[0], max_poses), step):  # chunks, nearest first
        hi = min(lo + step, cands.xy.shape[0], max_poses)
        seen = np.flatnonzero(detects_from(detector, index, cands.xy[lo:hi], height))
        if seen.size:
            return float(cands.path_m[lo + seen[0]])
    return None


@dataclass(frozen=True)
class PlacementDetectability:
    """Whether one target placement can be detected from a reachable pose.

    Attributes
    ----------
    target_id, class_name : the target.
    placement_index : which placement.
    center : (3,) the target's box centre there [m].
    support : the placement's support id, or None.
    n_candidates : free navigation cells within the class's effective range.
    n_reachable : of those, reachable from the start.
    best_path_m : shortest path from the start to a pose that detects it [m] (inf if none).
    reason : why none does (empty when detectable): ``"inside X"``, ``"under X"``, ``"no free
        pose reachable from the start within R m"`` or ``"occluded from every reachable pose"``.
    """

    target_id: str
    class_name: str
    placement_index: int
    center: NDArray[np.float64]
    support: str | None
    n_candidates: int
    n_reachable: int
    best_path_m: float
    reason: str = ""

    @property
    def ok(self) -> bool:
        """True if some reachable pose detects the target here."""
        return bool(np.isfinite(self.best_path_m))

    def describe(self) -> str:
        """``placement K of T (on S at x,y,z): no reachable pose can detect it (reason)``."""
        where = f"on {self.support} at " if self.support else "at "
        xyz = ",".join(f"{v:.2f}" for v in self.center)
        text = f"placement {self.placement_index} of {self.target_id} ({where}{xyz})"
        return text if self.ok else f"{text}: no reachable pose can detect it ({self.reason})"


def _blocked_reason(scene: Scene, target_id: str, box: Box) -> str:
    """A static box the target is inside of, or under; else ``"occluded ..."``."""
    centre = box.center[None, :]
    covering: list[tuple[float, str]] = []
    for other, oid in zip(scene.static_boxes(), scene.static_box_ids(), strict=True):
        if oid == target_id:
            continue
        if other.contains(centre)[0]:
            return f"inside {oid}"
        over = other.contains(np.array([[box.center[0], box.center[1], other.center[2]]]))[0]
        gap = other.z_min - box.z_max
        if over and -0.02 <= gap <= COVER_GAP_M:
            covering.append((gap, oid))
    if covering:
        return f"under {min(covering)[1]}"
    return "occluded from every reachable pose"


def placement_detectability(
    scene: Scene,
    geometry: WorldGeometry | None = None,
    grid: NavigationGrid | None = None,
    *,
    target_ids: Sequence[str] | None = None,
    max_poses: int = MAX_DETECTION_POSES,
) -> tuple[PlacementDetectability, ...]:
    """Detectability of every placement of every target of ``scene`` (see the module doc).

    Parameters
    ----------
    scene : the scene.
    geometry, grid : prebuilt geometry / navigation grid (built from ``scene`` if None; the
        defaults match :class:`slim_fg.search.world.SearchWorld`'s, so the verdict matches the
        episode's oracle).
    target_ids : only these targets (default: all).
    max_poses : candidate poses tried per placement, the nearest by path first.

    Returns
    -------
    One entry per (target, placement), in scene order.
    """
    geometry = geometry if geometry is not None else WorldGeometry.from_scene(scene)
    grid = grid if grid is not None else NavigationGrid.from_scene(scene)
    field = _start_field(grid, scene)
    height = float(scene.sensor.camera_height_m)
    results = []
    targets = [t for t in scene.targets() if target_ids is None or t.id in target_ids]
    for target in targets:  # a handful of targets and placements
        for k, placement in enumerate(target.placements):
            placed = scene.with_placements({target.id: k})
            detector = Detector(placed, geometry)
            index = detector.object_ids.index(target.id)
            cands = _candidates(detector, index, grid, field)
            best = _first_detecting(detector, index, cands, height, max_poses)
            box = placed.object(target.id).box
            reason = ""
            if best is None:
                if cands.xy.shape[0] == 0:
                    reach = float(detector.max_range_m[index])
                    reason = f"no free pose reachable from the start within {reach:g} m"
                else:
                    reason = _blocked_reason(placed, target.id, box)
            results.append(
                PlacementDetectability(
                    target_id=target.id,
                    class_name=target.class_name,
                    placement_index=k,
                    center=np.asarray(box.center, dtype=np.float64),
                    support=placement.support,
                    n_candidates=cands.n_in_range,
                    n_reachable=int(cands.xy.shape[0]),
                    best_path_m=float("inf") if best is None else best,
                    reason=reason,
                )
            )
    return tuple(results)


def placement_reasons(scene: Scene, target: SceneObject) -> list[str]:
    """Why each placement of ``target`` cannot be detected in ``scene`` (``""`` where it can).

    The :data:`slim_fg.scene.importing.PlacementTest` the scene importer takes: ``scene`` may
    lack ``target`` (it is added, or replaced by id); the geometry and navigation grid are built
    from ``scene`` at the search's default resolutions.
    """
    others = tuple(o for o in scene.objects if o.id != target.id)
    placed = scene.with_objects((*others, target))
    if not (_WORLD_CACHE and _WORLD_CACHE[0] is scene):  # the importer asks once per target class
        _WORLD_CACHE[:] = [scene, WorldGeometry.from_scene(scene), NavigationGrid.from_scene(scene)]
    _, geometry, grid = _WORLD_CACHE
    report = placement_detectability(placed, geometry, grid, target_ids=(target.id,))
    return [p.reason for p in report]


def _start_field(grid: NavigationGrid, scene: Scene) -> DistanceField:
    """Distances from the scene's start on ``grid``, kept for the last (grid, start) asked."""
    start = tuple(float(v) for v in scene.start_pose[:2])
    if not (_FIELD_CACHE and _FIELD_CACHE[0] is grid and _FIELD_CACHE[1] == start):
        _FIELD_CACHE[:] = [grid, start, grid.distances_from(np.asarray(start, dtype=np.float64))]
    return _FIELD_CACHE[2]  # type: ignore[no-any-return]


#: ``[grid, start, field]`` of the last :func:`_start_field` call (an importer tests every
#: target of a house on one grid from one start).
_FIELD_CACHE: list[Any] = []

#: ``[scene, geometry, grid]`` of the last :func:`placement_reasons` call (targets are not static
#: geometry, so a scene's geometry serves every target added to it).
_WORLD_CACHE: list[Any] = []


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
    placements: tuple[PlacementDetectability, ...]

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
        lines += [f"{self.scene_name}: {p.describe()}" for p in self.placements if not p.ok]
        return lines


def world_sanity(
    scene: Scene, geometry: WorldGeometry | None = None, grid: NavigationGrid | None = None
) -> WorldSanityReport:
    """Check that the start is free and that every target placement is detectable.

    Parameters
    ----------
    scene : the scene.
    geometry, grid : prebuilt geometry / navigation grid (built from ``scene`` if None).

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
    area = float(np.count_nonzero(np.isfinite(field.cell_distance_m))) * grid.resolution_m**2
    placements = placement_detectability(scene, geometry, grid)
    return WorldSanityReport(scene.name, start_free, clearance, area, placements)
