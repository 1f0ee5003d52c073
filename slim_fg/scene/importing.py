"""The shared core of the home importers (:mod:`slim_fg.scene.virtualhome`,
:mod:`slim_fg.scene.procthor`): what every imported home goes through.

- :data:`PlacementTest` and :func:`undetectable_reasons`: the observability check of target
  placements (the CLI passes the ray-cast detector's :func:`slim_fg.sim.sanity.placement_reasons`;
  the scene layer cannot import it), and :class:`DroppedPlacement`, how a failed one is reported;
- :func:`open_unreachable_rooms`: a doorway cut for a room the robot cannot reach;
- :func:`pick_start`: a start pose where the file gives none;
- :func:`trim_against_walls`, :func:`unique_id`: small geometry and naming helpers.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.scene.model import Box, Obstacle, Placement, Scene, SceneObject

LOGGER = logging.getLogger(__name__)

#: Clearance a picked start pose keeps from every obstacle where the home allows it [m].
START_CLEARANCE_M = 0.6
#: Width of a doorway cut where no door joins a room to the rest [m].
FALLBACK_DOOR_M = 1.0


#: ``test(scene, target) -> reasons``: for each placement of ``target`` (a target object that
#: ``scene`` may lack), ``""`` if a reachable pose can detect it there, else why not. The CLI
#: passes :func:`slim_fg.sim.sanity.placement_reasons` (the ray-cast detector); the scene layer
#: cannot import it.
PlacementTest = Callable[[Scene, SceneObject], Sequence[str]]


@dataclass(frozen=True)
class DroppedPlacement:
    """An instance of a target class in the source home that no reachable pose can detect.

    Attributes
    ----------
    target_id : the target object it would have been a placement of.
    index : its index among the target's instances in the source (0-based).
    node : the source's name of the instance (VirtualHome: ``<class_name>_<id>``; ProcTHOR:
        the object's ``id``).
    center : (3,) the target's box centre there [m].
    support : the landmark it stands on or is inside, or None.
    reason : why it cannot be detected (``"inside cabinet_12"``, ``"inside closed fridge_5"``).
    kept : True when kept as a placement marked ``searchable: false`` (``keep_undetectable``).
    """

    target_id: str
    index: int
    node: str
    center: NDArray[np.float64]
    support: str | None
    reason: str
    kept: bool = False

    def describe(self) -> str:
        """``dropped placement K of T (node N, on S at x,y,z): no reachable pose can detect it (why)``."""
        verb = "kept unsearchable" if self.kept else "dropped"
        where = f"on {self.support} at " if self.support else "at "
        xyz = ",".join(f"{v:.2f}" for v in self.center)
        return (
            f"{verb} placement {self.index} of {self.target_id} (node {self.node}, {where}{xyz}): "
            f"no reachable pose can detect it ({self.reason})"
        )


def trim_against_walls(box: Box, walls: Sequence[Obstacle], tolerance: float) -> Box | None:
    """Push an axis-aligned box's faces out of the walls it cuts into; None if nothing is left."""
    lo = box.center - box.size / 2
    hi = box.center + box.size / 2
    for wall in walls:
        wlo = wall.box.center - wall.box.size / 2
        whi = wall.box.center + wall.box.size / 2
        overlap = np.minimum(hi, whi) - np.maximum(lo, wlo)
        if np.all(overlap > 0) and overlap.min() > tolerance:
            axis = int(np.argmin(overlap[:2]))
            if box.center[axis] < wall.box.center[axis]:
                hi[axis] = wlo[axis]
            else:
                lo[axis] = whi[axis]
    lo[2] = max(lo[2], 0.0)  # nothing below the floor
    if np.any(hi - lo <= 0.02):
        return None
    return Box(center=(lo + hi) / 2, size=hi - lo)


def undetectable_reasons(
    scene: Scene,
    target_id: str,
    cls: str,
    size: NDArray[np.float64],
    placements: Sequence[Placement],
    test: PlacementTest | None,
) -> list[str]:
    """Per placement, why no reachable pose can detect it (``""`` where one can; all ``""``
    without a test)."""
    if not placements or test is None:
        return [""] * len(placements)
    probe = SceneObject(
        id=target_id,
        class_name=cls,
        box=Box(placements[0].center, size),
        is_target=True,
        placements=tuple(placements),
    )
    return list(test(scene, probe))


def _cut_off(space: Any, room_index: NDArray[np.int64], n_rooms: int) -> list[int]:
    """Indices of the rooms with free space for the robot but none reachable from the start."""
    return [
        k
        for k in range(n_rooms)
        if (space.free & (room_index == k)).any()
        and not (space.reachable & (room_index == k)).any()
    ]


def unreachable_rooms(scene: Scene) -> list[str]:
    """Ids of the rooms whose free space the robot cannot reach from the scene's start."""
    from slim_fg.scene.validation import free_space

    space = free_space(scene)
    room_index = scene.room_at(space.cell_centers(np.ones_like(space.free))).reshape(
        space.free.shape
    )
    return [scene.rooms[k].id for k in _cut_off(space, room_index, len(scene.rooms))]


def open_unreachable_rooms(scene: Scene, source: str, max_openings: int = 10) -> Scene:
    """Cut a doorway into a wall for each room the robot cannot reach from its start.

    Graphs join rooms through door jambs; a passage without one (an open arch) would be walled
    off by the tile-lattice walls. For every room that has free space but none reachable, the
    wall between it and the reachable part with the longest stretch free on both sides gets a
    :data:`FALLBACK_DOOR_M` opening in the middle of that stretch (logged).
    """
    from slim_fg.scene.validation import free_space

    for _ in range(max_openings):
        space = free_space(scene)
        cells = space.cell_centers(np.ones_like(space.free))
        room_index = scene.room_at(cells).reshape(space.free.shape)
        cut_off = _cut_off(space, room_index, len(scene.rooms))
        if not cut_off:
            return scene
        best: tuple[float, int, float] | None = None  # (free length, obstacle index, centre)
        for index, wall in enumerate(scene.obstacles):
            if wall.kind != "wall":
                continue
            box = wall.box
            along = 0 if box.size[0] >= box.size[1] else 1
            across = 1 - along
            half = box.size[along] / 2
            ts = np.arange(-half + 0.05, half - 0.05 + 1e-9, 0.05)
            if len(ts) == 0:
                continue
            pts = np.repeat(box.center[None, :2], len(ts), axis=0)
            pts[:, along] += ts
            sides = []
            for sign in (-1.0, 1.0):
                side = pts.copy()
                side[:, across] += sign * (box.size[across] / 2 + scene.robot.radius_m + 0.1)
                ij = np.floor((side - scene.bounds_min[:2]) / space.resolution).astype(int)
                ok = np.all((ij >= 0) & (ij < space.free.shape), axis=1)
                ij = np.clip(ij, 0, np.array(space.free.shape) - 1)
                sides.append(
                    (
                        ok & space.free[ij[:, 0], ij[:, 1]],
                        ok & space.reachable[ij[:, 0], ij[:, 1]],
                        np.where(ok, room_index[ij[:, 0], ij[:, 1]], -1),
                    )
                )
            (free_a, reach_a, room_a), (free_b, reach_b, room_b) = sides
            good = (
                free_a
                & free_b
                & ((reach_a & np.isin(room_b, cut_off)) | (reach_b & np.isin(room_a, cut_off)))
            )
            # longest run of good samples
            run_start, best_run = None, (0.0, 0.0)
            for k, flag in enumerate([*good.tolist(), False]):
                if flag and run_start is None:
                    run_start = k
                elif not flag and run_start is not None:
                    length = (k - run_start) * 0.05
                    if length > best_run[0]:
                        best_run = (length, float((ts[run_start] + ts[k - 1]) / 2))
                    run_start = None
            if best_run[0] >= 0.2 and (best is None or best_run[0] > best[0]):
                best = (best_run[0], index, best_run[1])
        if best is None:
            LOGGER.warning(
                "%s: rooms %s cannot be reached and no wall can be opened",
                source,
                [scene.rooms[k].id for k in cut_off],
            )
            return scene
        _, index, centre = best
        wall = scene.obstacles[index]
        box = wall.box
        along = 0 if box.size[0] >= box.size[1] else 1
        lo = box.center[along] - box.size[along] / 2
        hi = box.center[along] + box.size[along] / 2
        door_lo = box.center[along] + centre - FALLBACK_DOOR_M / 2
        door_hi = box.center[along] + centre + FALLBACK_DOOR_M / 2
        pieces = []
        for k, (a, b) in enumerate(((lo, door_lo), (door_hi, hi))):
            if b - a > 0.02:
                center = box.center.copy()
                size = box.size.copy()
                center[along], size[along] = (a + b) / 2, b - a
                pieces.append(
                    Obstacle(id=f"{wall.id}_{'ab'[k]}", box=Box(center, size), kind="wall")
                )
        LOGGER.warning(
            "%s: no door joins room(s) %s; opened %.1f m in %s",
            source,
            [scene.rooms[k].id for k in cut_off],
            FALLBACK_DOOR_M,
            wall.id,
        )
        scene = replace(
            scene, obstacles=scene.obstacles[:index] + tuple(pieces) + scene.obstacles[index + 1 :]
        )
    return scene


def largest_free_region(scene: Scene) -> tuple[Any, NDArray[np.bool_]]:
    """The robot's free space (:func:`slim_fg.scene.validation.free_space`) and the mask of its
    largest connected region inside the rooms (SceneError if there is no free cell)."""
    from scipy import ndimage

    from slim_fg.scene.validation import free_space

    space = free_space(scene)
    inside = (scene.room_at(space.cell_centers(np.ones_like(space.free))) >= 0).reshape(
        space.free.shape
    )
    labels, n = ndimage.label(space.free & inside)
    if n == 0:
        raise SceneError(f"{scene.source}: no free space for the robot")
    sizes = ndimage.sum(space.free & inside, labels, index=np.arange(1, n + 1))
    return space, np.asarray(labels == (int(np.argmax(sizes)) + 1))


def pick_start(scene: Scene, rng: np.random.Generator) -> tuple[float, float, float]:
    """A random free cell (seeded) inside a room, in the largest connected free region, with at
    least :data:`START_CLEARANCE_M` clearance where it has such cells, facing +x: ``(x, y, yaw)``."""
    space, largest = largest_free_region(scene)
    good = largest & (space.clearance >= START_CLEARANCE_M)
    if not good.any():
        good = largest & (space.clearance >= space.clearance[largest].max() - 1e-9)
    cells = space.cell_centers(good)
    x, y = cells[int(rng.integers(len(cells)))]
    return (round(float(x), 3), round(float(y), 3), 0.0)


def unique_id(base: str, used: set[str]) -> str:
    """``base``, or ``base_2``, ``base_3`` ... the first not in ``used`` (added to it)."""
    candidate, k = base, 2
    while candidate in used:
        candidate, k = f"{base}_{k}", k + 1
    used.add(candidate)
    return candidate
