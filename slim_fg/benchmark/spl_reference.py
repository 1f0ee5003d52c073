"""The SPL a searcher could reach if it were told where the target may stand (a reference).

SPL (Anderson et al. 2018) divides the oracle path, the shortest path to a pose that detects the
target *at its actual placement*, by the path driven. A searcher that does not know which of a
target's placements holds the object cannot reach SPL 1 on average: it has to visit the
placements in some order, and the later ones are paid for with the path to the earlier ones.

This tool computes, per target of a scene, the expected SPL of a *placement-set oracle*: a
searcher that knows the set of placements (every one equally likely, as the benchmark draws them:
placement = trial mod n) and never looks anywhere else. It drives, placement by placement in the
best of all orders, along the shortest navigation path to the nearest pose that detects the next
placement not yet seen, and every stop counts as seeing every placement detectable from that
position in any heading (360 deg vision, optimistic). Its expected SPL is an upper reference for
any searcher that does not know the placement (the paths of later stops are nearest-first, not a
set-TSP optimum, so read it as a reference, not a proof). No search runs; the detector and the
oracle are the benchmark's own (:mod:`slim_fg.sim.sanity`).

Several instances of one class (an imported ProcTHOR house: two mugs) are all present in every
trial: their detecting cells form one set, and the reference drives to the nearest of them.

Print it with ``python tools/spl_reference.py [--scene S] [--targets T ...]``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.scene.model import Scene, SceneObject
from slim_fg.search.trial import resolve_target, target_instances
from slim_fg.search.world import SearchWorld
from slim_fg.sim.detector import Detector
from slim_fg.sim.sanity import detects_from


@dataclass(frozen=True)
class PlacementReference:
    """One target: per placement the oracle path [m], and the best visiting order's SPL, the
    stops (looks) it makes until it sees the placement, and the time that takes [s] under the
    benchmark's time model (``robot.max_speed_mps``, ``robot.observation_time_s`` a look;
    turning not counted, so the time is a lower bound like the path)."""

    target: str
    oracle_m: tuple[float, ...]
    order: tuple[int, ...]
    path_m: tuple[float, ...]
    spl: tuple[float, ...]
    stops: tuple[int, ...] = ()
    time_s: tuple[float, ...] = ()

    @property
    def mean_spl(self) -> float:
        return float(np.mean(self.spl))

    @property
    def mean_stops(self) -> float:
        """Expected looks until the target is seen (placements equally likely)."""
        return float(np.mean(self.stops)) if self.stops else float("nan")

    @property
    def mean_time_s(self) -> float:
        """Expected search time [s] (placements equally likely)."""
        return float(np.mean(self.time_s)) if self.time_s else float("nan")


def reference_cells(scene: Scene, world: SearchWorld, target: SceneObject) -> list[NDArray[np.bool_]]:
    """The stop sets of :func:`placement_reference`: one per alternative placement, or one for
    all instances of the class together when the scene holds several (all present at once)."""
    instances = target_instances(scene, target)
    if len(instances) > 1:
        return [np.logical_or.reduce([detecting_cells(scene, world, o.id, 0) for o in instances])]
    return [detecting_cells(scene, world, target.id, k) for k in range(len(target.placements))]


def detecting_cells(scene: Scene, world: SearchWorld, target_id: str, placement: int) -> NDArray[np.bool_]:
    """(n_free,) True for the free navigation cells from which the target at ``placement`` is detected."""
    trial = scene.with_placements({target_id: placement})
    detector = Detector(trial, world.geometry)
    index = detector.object_ids.index(target_id)
    grid = world.navigation
    xy = grid.cell_center(np.argwhere(grid.free))
    centre = detector.centers[index]
    near = np.flatnonzero(np.linalg.norm(xy - centre[:2], axis=1) <= float(detector.max_range_m[index]))
    result = np.zeros(xy.shape[0], dtype=bool)
    if near.size:
        result[near] = detects_from(detector, index, xy[near], float(scene.sensor.camera_height_m))
    return result


def placement_reference(
    scene: Scene,
    world: SearchWorld,
    target: str,
    *,
    start_xy: NDArray[np.float64] | None = None,
    cells: list[NDArray[np.bool_]] | None = None,
) -> PlacementReference:
    """The placement-set oracle's expected SPL for one target (see the module docstring).

    ``start_xy`` (2,) [m]: start there instead of at the scene's start pose (random-start
    trials); ``cells``: :func:`detecting_cells` of every placement, when already computed.
    """
    obj = resolve_target(scene, target)
    grid = world.navigation
    free_xy = grid.cell_center(np.argwhere(grid.free))
    start = np.asarray(scene.start_pose[:2] if start_xy is None else start_xy, dtype=np.float64)
    from_start = grid.distances_from(start).at(free_xy)
    if cells is None:
        cells = reference_cells(scene, world, obj)
    oracle = [float(np.min(from_start[c])) if c.any() else float("inf") for c in cells]
    start_cell = int(np.argmin(np.linalg.norm(free_xy - start, axis=1)))
    distances: dict[int, NDArray[np.float64]] = {}  # stop cell -> path lengths to every free cell

    def from_cell(cell: int) -> NDArray[np.float64]:
        if cell not in distances:
            distances[cell] = grid.distances_from(free_xy[cell]).at(free_xy)
        return distances[cell]

    best: tuple[tuple[int, ...], list[float], list[float], list[int]] | None = None
    for order in itertools.permutations(range(len(cells))):
        here, driven, looks = start_cell, 0.0, 1  # the first look is from the start
        seen_at = [0.0 if c[here] else float("nan") for c in cells]
        looks_at = [1 if c[here] else 0 for c in cells]
        for k in order:
            if not np.isnan(seen_at[k]):
                continue
            dist = from_cell(here)
            options = np.flatnonzero(cells[k] & np.isfinite(dist))
            if options.size == 0:
                seen_at[k] = float("inf")
                continue
            here = int(options[np.argmin(dist[options])])
            driven += float(dist[here])
            looks += 1
            looks_at = [looks if np.isnan(t) and c[here] else n for t, n, c in zip(seen_at, looks_at, cells)]
            seen_at = [driven if np.isnan(t) and c[here] else t for t, c in zip(seen_at, cells)]
        spl = [0.0 if not np.isfinite(p) else 1.0 if p == 0 else o / max(o, p)
               for o, p in zip(oracle, seen_at)]
        if best is None or np.mean(spl) > np.mean(best[2]):
            best = (order, seen_at, spl, looks_at)
    assert best is not None
    speed, look = float(scene.robot.max_speed_mps), float(scene.robot.observation_time_s)
    time_s = tuple(p / speed + n * look if np.isfinite(p) else float("inf")
                   for p, n in zip(best[1], best[3]))
    return PlacementReference(
        obj.class_name, tuple(oracle), best[0], tuple(best[1]), tuple(best[2]), tuple(best[3]), time_s
    )


__all__ = ["PlacementReference", "detecting_cells", "placement_reference", "reference_cells"]
