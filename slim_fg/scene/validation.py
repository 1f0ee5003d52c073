"""Plausibility checks on a :class:`~slim_fg.scene.model.Scene` (pure numpy + scipy, no open3d).

Each check returns a list of problems ``(field, message)``; :func:`validate_scene` turns the first
ones into a :class:`~slim_fg.errors.SceneError` naming the file and field. The checks:

* everything inside the bounds;
* furniture (non-target objects and target placements) not overlapping walls / door frames;
* target placements resting on their support (top face within :data:`SUPPORT_TOLERANCE_M`);
* the robot's start pose collision-free (base disk against every box that reaches below the
  robot's height).

Whether each target placement can be *detected* from a reachable pose is not checked here: it
needs the ray-cast detector, so it lives in :func:`slim_fg.sim.sanity.placement_detectability`
(run by ``slim-fg scene check`` and the VirtualHome import). A line-of-sight test here used to
approximate it and let through placements the detector cannot see (a cup inside a shelf, whose
support it did not count as an occluder).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from slim_fg.scene.model import Box, Scene
from slim_fg.vocabulary import Vocabulary

#: Boxes may poke this far out of the bounds or into a wall before it counts [m]
#: (imported scenes have centimetre-level slop).
OVERLAP_TOLERANCE_M = 0.05
#: A placement's bottom may sit this far from its support's top face [m].
SUPPORT_TOLERANCE_M = 0.05
#: Cell size of the coarse grid used for the start-pose connectivity and visibility checks [m].
CHECK_GRID_M = 0.1
#: Largest scene, in cells of the finest grid the search builds (the 5 cm navigation grid):
#: 5e7 cells is about 350 m x 350 m. Checked before any grid is allocated.
MAX_SCENE_CELLS = 50_000_000
#: Largest scene in 5 cm voxels (the voxel occupancy map): 2e8 is 100 m x 100 m x 2.5 m.
MAX_SCENE_VOXELS = 200_000_000
#: The cell size :data:`MAX_SCENE_CELLS` and :data:`MAX_SCENE_VOXELS` count in [m]
#: (``WorldConfig`` defaults).
SIZE_CHECK_RESOLUTION_M = 0.05
#: Smallest room area accepted [m^2] (a room must hold something).
MIN_ROOM_AREA_M2 = 0.01
#: Obstacle kinds that count as walls for the overlap check.
WALL_KINDS = ("wall", "door_frame")

Problem = tuple[str, str]


@dataclass(frozen=True)
class FreeSpace:
    """A coarse 2-D grid of the positions the robot base can occupy.

    Attributes
    ----------
    origin : (2,) xy of cell (0, 0)'s centre [m].
    resolution : cell size [m].
    free : (nx, ny) bool, True where the base disk touches no blocking box.
    reachable : (nx, ny) bool, free cells connected to the start cell (all False if the start is
        not free).
    clearance : (nx, ny) distance from each cell centre to the nearest blocked cell [m].
    """

    origin: NDArray[np.float64]
    resolution: float
    free: NDArray[np.bool_]
    reachable: NDArray[np.bool_]
    clearance: NDArray[np.float64]

    def cell_centers(self, mask: NDArray[np.bool_]) -> NDArray[np.float64]:
        """(m, 2) xy centres of the cells where ``mask`` is True [m]."""
        idx = np.argwhere(mask)
        return np.asarray(self.origin + idx * self.resolution)


def _sat_penetration(a: Box, b: Box) -> float:
    """Penetration depth of two upright boxes [m] (<= 0 when they do not overlap).

    Separating-axis test on the two footprints (4 axes) and the z intervals; the result is the
    smallest overlap over all axes.
    """
    overlaps = []
    for axis_yaw in (a.yaw, a.yaw + np.pi / 2, b.yaw, b.yaw + np.pi / 2):
        axis = np.array([np.cos(axis_yaw), np.sin(axis_yaw)])
        pa = a.footprint_polygon() @ axis
        pb = b.footprint_polygon() @ axis
        overlaps.append(min(pa.max(), pb.max()) - max(pa.min(), pb.min()))
    overlaps.append(min(a.z_max, b.z_max) - max(a.z_min, b.z_min))
    return float(min(overlaps))


def _point_box_distance_2d(xy: NDArray[np.float64], boxes: list[Box]) -> NDArray[np.float64]:
    """(n, b) distance in xy from each point to each box footprint [m] (0 inside)."""
    if not boxes:
        return np.full((xy.shape[0], 0), np.inf)
    centers = np.array([b.center[:2] for b in boxes])  # (b, 2)
    half = np.array([b.size[:2] / 2 for b in boxes])  # (b, 2)
    yaws = np.array([b.yaw for b in boxes])
    c, s = np.cos(yaws), np.sin(yaws)
    d = xy[:, None, :] - centers[None, :, :]  # (n, b, 2)
    local_x = d[..., 0] * c + d[..., 1] * s
    local_y = -d[..., 0] * s + d[..., 1] * c
    ex = np.maximum(np.abs(local_x) - half[:, 0], 0.0)
    ey = np.maximum(np.abs(local_y) - half[:, 1], 0.0)
    return np.asarray(np.hypot(ex, ey))


def segments_hit_boxes(
    starts: NDArray[np.float64], ends: NDArray[np.float64], boxes: list[Box]
) -> NDArray[np.bool_]:
    """Which segments pass through at least one box (slab test, vectorised).

    Parameters
    ----------
    starts, ends : (n, 3) segment end points [m].
    boxes : upright boxes.

    Returns
    -------
    (n,) bool, True if the open segment meets a box.
    """
    n = starts.shape[0]
    if not boxes or n == 0:
        return np.zeros(n, dtype=bool)
    centers = np.array([b.center for b in boxes])  # (b, 3)
    half = np.array([b.size / 2 for b in boxes])
    yaws = np.array([b.yaw for b in boxes])
    c, s = np.cos(yaws), np.sin(yaws)

    def local(points: NDArray[np.float64]) -> NDArray[np.float64]:
        d = points[:, None, :] - centers[None, :, :]  # (n, b, 3)
        return np.stack(
            [d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c, d[..., 2]], axis=-1
        )

    p0 = local(starts)
    direction = local(ends) - p0  # (n, b, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half[None] - p0) / direction
        t2 = (half[None] - p0) / direction
    t_lo = np.where(
        direction == 0.0, np.where(np.abs(p0) <= half[None], -np.inf, np.inf), np.minimum(t1, t2)
    )
    t_hi = np.where(
        direction == 0.0, np.where(np.abs(p0) <= half[None], np.inf, -np.inf), np.maximum(t1, t2)
    )
    t_enter = np.maximum(t_lo.max(axis=-1), 0.0)
    t_exit = np.minimum(t_hi.min(axis=-1), 1.0)
    return np.asarray(np.any(t_enter < t_exit - 1e-9, axis=1))


def blocking_boxes(scene: Scene) -> list[Box]:
    """Static boxes that block the robot base (bottom below the robot's height)."""
    return [b for b in scene.static_boxes() if b.z_min < scene.robot.height_m]


def free_space(scene: Scene, resolution: float = CHECK_GRID_M) -> FreeSpace:
    """Rasterise blocking boxes, inflate by the robot radius and flood-fill from the start.

    Parameters
    ----------
    scene : the scene.
    resolution : cell size [m].

    Returns
    -------
    FreeSpace
    """
    lo, hi = scene.bounds_min[:2], scene.bounds_max[:2]
    shape = np.maximum(np.ceil((hi - lo) / resolution).astype(int), 1)
    origin = lo + resolution / 2
    occupied = np.zeros(tuple(shape), dtype=bool)
    for box in blocking_boxes(scene):  # loop over boxes (tens to hundreds), cells vectorised
        bmin, bmax = box.aabb()
        i0, j0 = np.maximum(np.floor((bmin[:2] - lo) / resolution).astype(int), 0)
        i1, j1 = np.minimum(np.ceil((bmax[:2] - lo) / resolution).astype(int), shape)
        if i1 <= i0 or j1 <= j0:
            continue
        ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
        xy = origin + np.stack([ii.ravel(), jj.ravel()], axis=1) * resolution
        pts = np.column_stack([xy, np.full(len(xy), box.center[2])])
        inside = box.contains(pts, margin=resolution / 2)
        occupied[ii.ravel()[inside], jj.ravel()[inside]] = True
    # distance from each free cell centre to the nearest occupied cell centre, minus half a cell
    clearance = ndimage.distance_transform_edt(~occupied) * resolution - resolution / 2
    free = clearance >= scene.robot.radius_m
    # the bounds themselves are walls
    border = np.zeros_like(free)
    margin_cells = int(np.ceil(scene.robot.radius_m / resolution))
    border[margin_cells : shape[0] - margin_cells, margin_cells : shape[1] - margin_cells] = True
    free &= border
    start = np.floor((np.array(scene.start_pose[:2]) - lo) / resolution).astype(int)
    reachable = np.zeros_like(free)
    if np.all(start >= 0) and np.all(start < shape) and free[start[0], start[1]]:
        labels, _ = ndimage.label(free)
        reachable = labels == labels[start[0], start[1]]
    return FreeSpace(
        origin=origin, resolution=resolution, free=free, reachable=reachable, clearance=clearance
    )


def check_size(scene: Scene) -> list[Problem]:
    """The scene's extent at :data:`SIZE_CHECK_RESOLUTION_M` within the cell and voxel limits."""
    extent = np.asarray(scene.bounds_max, dtype=np.float64) - scene.bounds_min
    if not np.all(np.isfinite(extent)):
        return [("bounds", "must be finite")]
    counts = np.maximum(np.ceil(extent / SIZE_CHECK_RESOLUTION_M - 1e-9), 1.0)
    size = " x ".join(f"{v:.6g} m" for v in extent)
    cells, voxels = float(np.prod(counts[:2])), float(np.prod(counts))
    for n, limit, what, name, example in (
        (cells, MAX_SCENE_CELLS, "cells", "MAX_SCENE_CELLS", "about 350 m x 350 m"),
        (voxels, MAX_SCENE_VOXELS, "voxels", "MAX_SCENE_VOXELS", "100 m x 100 m x 2.5 m"),
    ):
        if n > limit:
            return [(
                "bounds",
                f"{size} is {n:.3g} {what} of {SIZE_CHECK_RESOLUTION_M} m, above the limit of "
                f"{limit:.3g} (slim_fg.scene.validation.{name}, {example}); split the map",
            )]
    return []


def check_names(scene: Scene) -> list[Problem]:
    """Room ids unlike every object / obstacle id and every target class (the search's names)."""
    taken = {o.id for o in scene.objects} | {o.id for o in scene.obstacles}
    taken |= {t.class_name for t in scene.targets()}
    return [
        (f"rooms.{r.id}", f"id {r.id!r} is also the id of an object or obstacle, or a target "
         "class; room ids must differ from them")
        for r in scene.rooms
        if r.id in taken
    ]


def check_rooms(scene: Scene) -> list[Problem]:
    """Every room has an area of at least :data:`MIN_ROOM_AREA_M2`."""
    return [
        (f"rooms.{r.id}", f"area {r.area_m2:.3g} m2 is degenerate (< {MIN_ROOM_AREA_M2} m2)")
        for r in scene.rooms
        if not r.area_m2 >= MIN_ROOM_AREA_M2
    ]


def check_bounds(scene: Scene) -> list[Problem]:
    """Obstacles, objects, placements and rooms inside the bounds."""
    problems: list[Problem] = []
    tol = OVERLAP_TOLERANCE_M

    def outside(corners: NDArray[np.float64]) -> bool:
        return not bool(np.all(scene.in_bounds(corners, margin=tol)))

    for i, obstacle in enumerate(scene.obstacles):
        if outside(obstacle.box.corners()):
            problems.append((f"obstacles[{i}] ({obstacle.id})", "box lies outside the bounds"))
    for i, obj in enumerate(scene.objects):
        boxes = [obj.box] + [obj.box.moved_to(p.center, p.yaw) for p in obj.placements]
        for k, box in enumerate(boxes):
            if outside(box.corners()):
                where = f"objects[{i}] ({obj.id})" + (f".placements[{k - 1}]" if k else "")
                lo, hi = box.aabb()
                problems.append(
                    (
                        where,
                        f"box [{_fmt(lo)}]..[{_fmt(hi)}] lies outside the bounds "
                        f"[{_fmt(scene.bounds_min)}]..[{_fmt(scene.bounds_max)}]",
                    )
                )
    for i, room in enumerate(scene.rooms):
        if outside(
            np.column_stack([room.polygon, np.full(len(room.polygon), scene.bounds_min[2])])
        ):
            problems.append((f"rooms[{i}] ({room.id})", "polygon lies outside the bounds"))
    x, y, _ = scene.start_pose
    if not bool(scene.in_bounds(np.array([[x, y]]))[0]):
        problems.append(("start_pose", f"({x:g}, {y:g}) lies outside the bounds"))
    return problems


def check_wall_overlaps(scene: Scene) -> list[Problem]:
    """Furniture and target placements must not cut into walls or door frames."""
    problems: list[Problem] = []
    walls = [o for o in scene.obstacles if o.kind in WALL_KINDS]
    if not walls:
        return problems
    # an axis-aligned wall is cut deeper than the tolerance only where the bounding boxes
    # overlap by more on every axis (x and y are separating axes of the test): skip the others
    aabbs = [w.box.aabb() for w in walls]
    lo = np.array([a[0] for a in aabbs])
    hi = np.array([a[1] for a in aabbs])
    rotated = np.array([w.box.yaw != 0.0 for w in walls])
    for i, obj in enumerate(scene.objects):
        boxes = [(f"objects[{i}] ({obj.id})", obj.box)]
        boxes += [
            (f"objects[{i}] ({obj.id}).placements[{k}]", obj.box.moved_to(p.center, p.yaw))
            for k, p in enumerate(obj.placements)
        ]
        for where, box in boxes:
            box_lo, box_hi = box.aabb()
            near = rotated | np.all(
                np.minimum(hi, box_hi) - np.maximum(lo, box_lo) > OVERLAP_TOLERANCE_M, axis=1
            )
            for wall in (walls[j] for j in np.flatnonzero(near)):
                depth = _sat_penetration(box, wall.box)
                if depth > OVERLAP_TOLERANCE_M:
                    problems.append((where, f"overlaps wall {wall.id!r} by {depth:.2f} m"))
                    break
    return problems


def rests_on(box: Box, support: Box) -> bool:
    """Whether ``box`` stands on ``support``'s top face, or inside it (a cup in a sink), within
    :data:`SUPPORT_TOLERANCE_M`, with its centre over the support's footprint."""
    on_top = abs(box.z_min - support.z_max) <= SUPPORT_TOLERANCE_M
    inside = support.z_min - SUPPORT_TOLERANCE_M <= box.z_min <= support.z_max
    over = bool(
        support.contains(
            np.array([[*box.center[:2], support.center[2]]]), margin=SUPPORT_TOLERANCE_M
        )[0]
    )
    return over and (on_top or inside)


def check_supports(scene: Scene) -> list[Problem]:
    """Each placement with a support rests on (or in) that support; a small object's support
    exists."""
    problems: list[Problem] = []
    by_id = {o.id: o.box for o in scene.objects}
    by_id.update({o.id: o.box for o in scene.obstacles})
    for i, obj in enumerate(scene.objects):
        entries: list[tuple[str, str | None, Box]] = [
            (f"objects[{i}] ({obj.id})", obj.support, obj.box)
        ]
        entries += [
            (
                f"objects[{i}] ({obj.id}).placements[{k}]",
                p.support,
                obj.box.moved_to(p.center, p.yaw),
            )
            for k, p in enumerate(obj.placements)
        ]
        for where, support_id, box in entries:
            if support_id is None:
                continue
            support = by_id.get(support_id)
            if support is None:
                problems.append(
                    (f"{where}.support", f"no object or obstacle with id {support_id!r}")
                )
                continue
            if not rests_on(box, support):
                problems.append(
                    (
                        f"{where}.support",
                        f"bottom at z={box.z_min:.3f} m, centre ({box.center[0]:.3f}, {box.center[1]:.3f}) "
                        f"does not rest on {support_id!r} (top z={support.z_max:.3f} m)",
                    )
                )
    for i, small in enumerate(scene.small_objects):  # a record: its support must exist
        if small.support is not None and small.support not in by_id:
            problems.append(
                (f"small_objects[{i}].support", f"no object or obstacle with id {small.support!r}")
            )
    return problems


def check_start_pose(scene: Scene) -> list[Problem]:
    """The robot base disk at the start pose touches no blocking box."""
    x, y, _ = scene.start_pose
    boxes = blocking_boxes(scene)
    ids = [
        i
        for i, b in zip(scene.static_box_ids(), scene.static_boxes(), strict=True)
        if b.z_min < scene.robot.height_m
    ]
    if not boxes:
        return []
    distance = _point_box_distance_2d(np.array([[x, y]]), boxes)[0]
    hit = np.flatnonzero(distance < scene.robot.radius_m)
    if hit.size:
        names = ", ".join(repr(ids[k]) for k in hit[:3])
        return [
            (
                "start_pose",
                f"robot (radius {scene.robot.radius_m:g} m) at ({x:g}, {y:g}) "
                f"collides with {names}",
            )
        ]
    return []


def scene_problems(scene: Scene, vocabulary: Vocabulary | None = None) -> list[Problem]:
    """All problems found by the checks above, in order: bounds, walls, supports, start.

    ``vocabulary`` is accepted for callers that pass one; no check here needs it.
    """
    del vocabulary
    size = check_size(scene)
    if size:
        return size  # the other checks rasterise the scene: not at this size
    return (
        check_names(scene)
        + check_rooms(scene)
        + check_bounds(scene)
        + check_wall_overlaps(scene)
        + check_supports(scene)
        + check_start_pose(scene)
    )


def _fmt(values: NDArray[np.float64]) -> str:
    return ", ".join(f"{v:.2f}" for v in np.asarray(values).ravel())
