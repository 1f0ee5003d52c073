"""Benchmark of the world geometry: detector queries, E-membership tests, all-goals distances.

Usage::

    .venv/bin/python tools/bench_world.py [SCENE.yaml] [--repeats N] [--seed S] [--observable A.yaml ...]

On the bundled apartment (``maps/apartment.yaml``; a synthetic 10 m x 11 m four-room scene if it
is missing) it times

* ``Detector.detect`` from random free camera poses (queries per second),
* ``EffectiveRegion.contains`` on 10 000 random points (tests per second and points per second),
  against a reference that casts one ray per point in a Python loop,
* ``EffectiveRegion.contains_many`` (100 pitched poses x 100 and x 1000 points) against the
  loop over poses calling ``contains``,
* ``SearchWorld.observable_mask`` per size class (first call, uncached) on the scene and on
  the ``--observable`` scenes (default: VirtualHome TestScene1),
* one all-goals Dijkstra pass from the start pose (plus answering 10 000 goals), against one
  Dijkstra per goal for 50 goals,

and prints a table with the ratios. Numbers go to docs/world.md.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from slim_fg.scene.model import Box, Obstacle, Placement, Scene, SceneObject
from slim_fg.scene.navigation import NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import Detector, camera_pose

ROOT = Path(__file__).resolve().parents[1]


def synthetic_apartment() -> Scene:
    """A 10 m x 11 m four-room stand-in (used only when maps/apartment.yaml is missing)."""

    def wall(name: str, x0: float, y0: float, x1: float, y1: float) -> Obstacle:
        return Obstacle(name, Box([(x0 + x1) / 2, (y0 + y1) / 2, 1.25], [x1 - x0, y1 - y0, 2.5]))

    walls = [
        wall("s", 0, 0, 10, 0.1),
        wall("n", 0, 10.9, 10, 11),
        wall("w", 0, 0, 0.1, 11),
        wall("e", 9.9, 0, 10, 11),
        wall("mid_a", 4.95, 0, 5.05, 4.5),
        wall("mid_b", 4.95, 5.5, 5.05, 11),
        wall("cross_a", 0, 5.45, 2.0, 5.55),
        wall("cross_b", 3.0, 5.45, 7.0, 5.55),
        wall("cross_c", 8.0, 5.45, 10, 5.55),
    ]

    def obj(name: str, cls: str, c: list[float], s: list[float]) -> SceneObject:
        return SceneObject(name, cls, Box(c, s))

    objects = [
        obj("sofa", "sofa", [7.5, 2.0, 0.425], [2.0, 0.9, 0.85]),
        obj("table", "coffee table", [7.5, 3.5, 0.225], [1.1, 0.6, 0.45]),
        obj("bed", "bed", [2.0, 2.5, 0.3], [2.0, 1.6, 0.6]),
        obj("desk", "desk", [1.0, 4.8, 0.375], [1.4, 0.7, 0.75]),
        obj("fridge", "fridge", [1.0, 10.2, 0.9], [0.8, 0.75, 1.8]),
        obj("counter", "counter", [3.0, 10.5, 0.45], [2.5, 0.65, 0.9]),
        obj("sink", "sink", [8.5, 10.4, 0.45], [0.8, 0.55, 0.9]),
        SceneObject(
            "cup",
            "cup",
            Box([3.0, 10.5, 0.955], [0.09, 0.09, 0.11]),
            is_target=True,
            placements=(Placement([3.0, 10.5, 0.955]), Placement([7.5, 3.5, 0.505])),
        ),
    ]
    return Scene("synthetic_apartment", "tools/bench_world.py", [0, 0, 0], [10, 11, 2.5],
                 tuple(walls), (), tuple(objects), (5.0, 5.0, 0.0))  # fmt: skip


def load(path: str | None) -> Scene:
    target = Path(path) if path else ROOT / "maps" / "apartment.yaml"
    if target.exists():
        from slim_fg.scene.scene_file import load_scene

        return load_scene(target)
    return synthetic_apartment()


def best_of(fn: Callable[[], object], repeats: int) -> float:
    """Best wall time [s] of ``repeats`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return float(best)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=None)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--observable",
        nargs="*",
        default=[str(ROOT / "maps" / "virtualhome" / "TestScene1.yaml")],
        help="more scenes for the observable_mask timing (default: VirtualHome TestScene1)",
    )
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    scene = load(args.scene)
    rows: list[tuple[str, str, str]] = []

    t0 = time.perf_counter()
    WorldGeometry.from_scene(scene)
    t_cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    geometry = WorldGeometry.from_scene(scene)
    t_geometry = time.perf_counter() - t0
    t0 = time.perf_counter()
    grid = NavigationGrid.from_scene(scene)
    _ = grid.graph
    t_grid = time.perf_counter() - t0
    rows.append(
        (
            "build WorldGeometry (0.05 m voxels)",
            f"{t_geometry * 1e3:.1f} ms",
            f"first build {t_cold * 1e3:.0f} ms (imports open3d)",
        )
    )
    rows.append(("build NavigationGrid + graph", f"{t_grid * 1e3:.1f} ms", ""))

    # Random free camera poses.
    lo, hi = scene.bounds_min[:2], scene.bounds_max[:2]
    candidates = rng.uniform(lo, hi, size=(4000, 2))
    free = candidates[grid.is_free(candidates)][:200]
    yaws = rng.uniform(-np.pi, np.pi, free.shape[0])
    poses = [camera_pose(x, y, a, scene.sensor.camera_height_m) for (x, y), a in zip(free, yaws)]

    # --- detector ---------------------------------------------------------------------------
    detector = Detector(scene, geometry)
    det_rng = np.random.default_rng(args.seed + 1)

    def run_detector() -> None:
        for T in poses:
            detector.detect(T, rng=det_rng)

    t_det = best_of(run_detector, args.repeats) / len(poses)
    n_seen = sum(int(detector.detectable(T).sum()) for T in poses)
    rows.append(
        (
            f"Detector.detect ({len(scene.objects)} objects, {scene.sensor.occlusion_samples} rays each)",
            f"{1.0 / t_det:,.0f} queries/s",
            f"{t_det * 1e6:.0f} us/query; {n_seen / len(poses):.2f} objects detectable/pose",
        )
    )

    # --- E membership -------------------------------------------------------------------------
    points = rng.uniform(scene.bounds_min, [*scene.bounds_max[:2], 2.0], size=(10_000, 3))
    region = detector.region
    results = {}
    for cls in ("cup", "sofa"):

        def run_region(cls: str = cls) -> None:
            for T in poses[:50]:
                region.contains(T, points, cls)

        t_e = best_of(run_region, args.repeats) / 50
        results[cls] = t_e
        frac = np.mean([region.contains(T, points, cls).mean() for T in poses[:50]])
        rows.append(
            (
                f"E test, 10 000 points, class {cls}",
                f"{1.0 / t_e:,.0f} tests/s",
                f"{t_e * 1e3:.2f} ms/test = {10_000 / t_e / 1e6:.1f} M points/s; {100 * frac:.1f} % in E",
            )
        )
    # Worst case: every point near the camera (in range), most of them in the frustum.
    T0 = poses[0]
    ahead = rng.uniform([0.3, -2.5, -1.0], [5.0, 2.5, 1.0], size=(10_000, 3))
    near = T0[:3, 3] + ahead @ T0[:3, :3].T
    t_near = best_of(lambda: region.contains(T0, near, "sofa"), args.repeats * 10)
    rows.append(
        (
            "E test, 10 000 points in front of the camera, class sofa",
            f"{1.0 / t_near:,.0f} tests/s",
            f"{t_near * 1e3:.2f} ms/test; {100 * region.contains(T0, near, 'sofa').mean():.1f} % in E",
        )
    )
    # Reference: one ray per point through the same caster, in a Python loop (1000 points of
    # the in-front cloud, where most points need a ray).
    caster = geometry.raycaster_without("sofa")
    subset = near[:1000]

    def reference() -> None:
        for p in subset:
            region_ref_one(region, caster, T0, p, "large")

    t_ref = best_of(reference, 1) / 1000 * 10_000
    agree = np.array([region_ref_one(region, caster, T0, p, "large") for p in subset])
    assert np.array_equal(agree, region.contains(T0, subset, "sofa"))
    rows.append(
        (
            "  reference: one ray per point (Python loop), same cloud",
            f"{t_ref * 1e3:.0f} ms per 10 000",
            f"vectorised is {t_ref / t_near:.0f}x faster (same answers)",
        )
    )

    # --- E of many poses at once: contains_many vs the per-pose loop ---------------------------
    pitched = [
        camera_pose(x, y, a, scene.sensor.camera_height_m, float(p))
        for (x, y), a, p in zip(free[:100], yaws[:100], rng.uniform(-0.8, 0.8, 100))
    ]
    T_many = np.stack(pitched)
    for n_points in (100, 1000):
        cloud = points[:n_points]
        t_many = best_of(
            lambda cloud=cloud: region.contains_many(T_many, cloud, "sofa"), args.repeats
        )
        t_loop = best_of(
            lambda cloud=cloud: [region.contains(T, cloud, "sofa") for T in T_many], args.repeats
        )
        many = region.contains_many(T_many, cloud, "sofa")
        assert np.array_equal(many, np.stack([region.contains(T, cloud, "sofa") for T in T_many]))
        rows.append(
            (
                f"EffectiveRegion.contains_many, {len(T_many)} poses x {n_points} points, sofa",
                f"{t_many * 1e3:.2f} ms",
                f"per-pose loop {t_loop * 1e3:.2f} ms: {t_loop / t_many:.1f}x faster "
                f"(same answers; {100 * many.mean():.1f} % in E)",
            )
        )

    # --- all-goals distances --------------------------------------------------------------
    start = np.array(scene.start_pose[:2])
    t_pass = best_of(lambda: grid.distances_from(start), args.repeats)
    field = grid.distances_from(start)
    goals = rng.uniform(lo, hi, size=(10_000, 2))
    t_at = best_of(lambda: field.at(goals), args.repeats)
    t_los = best_of(lambda: field.at(goals, line_of_sight=True), args.repeats)
    reach = np.isfinite(field.at(goals))
    rows.append(
        (
            f"all-goals Dijkstra pass ({grid.shape[0]}x{grid.shape[1]} cells, 16-connected)",
            f"{t_pass * 1e3:.1f} ms",
            f"{int(grid.free.sum()):,} free cells",
        )
    )
    rows.append(
        (
            "  + DistanceField.at(10 000 goals)",
            f"{t_at * 1e3:.2f} ms",
            f"{100 * reach.mean():.1f} % reachable",
        )
    )
    rows.append(
        (
            "  + DistanceField.at(10 000 goals, line_of_sight=True)",
            f"{t_los * 1e3:.1f} ms",
            "straight-line distance where the segment is free",
        )
    )
    few = grid.snap_to_free(goals[:20])
    t_astar = best_of(lambda: [astar_length(grid, start, g) for g in few], 1) / len(few)
    check = np.array([astar_length(grid, start, g) for g in few[:5]])
    cells = grid.cell_of(few[:5])[0]
    assert np.allclose(check, field.cell_distance_m[cells[:, 0], cells[:, 1]])
    rows.append(
        (
            "  reference: A* per goal (heapq, same graph)",
            f"{t_astar * 1e3:.1f} ms/goal",
            f"one pass + lookups for 10 000 goals is {t_astar * 10_000 / (t_pass + t_at):,.0f}x "
            f"faster; break-even at {max(1, int(np.ceil((t_pass + t_at) / t_astar)))} goals",
        )
    )
    path = field.path_to(free[-1])
    t_path = best_of(lambda: field.path_to(free[-1]), args.repeats)
    rows.append(
        ("DistanceField.path_to (smoothed)", f"{t_path * 1e3:.1f} ms", f"{len(path)} waypoints")
    )

    # --- observable resting points (SearchWorld.observable_mask) ------------------------------
    from slim_fg.search.world import SearchWorld

    for path in [args.scene, *args.observable]:
        obs_scene = load(path)
        world = SearchWorld(obs_scene)
        t0 = time.perf_counter()
        n_positions = world.observer_positions.shape[0]
        t_positions = time.perf_counter() - t0
        rows.append(
            (
                f"observer positions, {obs_scene.name}",
                f"{t_positions * 1e3:.1f} ms",
                f"{n_positions} reachable positions, {world.free_points.shape[0]} resting points",
            )
        )
        n_floor = world.floor_points.shape[0]
        for size_class in ("small", "mid", "large"):
            t0 = time.perf_counter()
            mask = world.observable_mask(size_class)  # first call: computed, then cached
            t_mask = time.perf_counter() - t0
            rows.append(
                (
                    f"  observable_mask({size_class!r}), {obs_scene.name}",
                    f"{t_mask * 1e3:.0f} ms",
                    f"{100 * mask.mean():.1f} % observable (floor {100 * mask[:n_floor].mean():.1f} %, "
                    f"tops {100 * mask[n_floor:].mean():.1f} %)",
                )
            )

    print(f"scene: {scene.name} ({scene.source}); bounds {scene.bounds_min.tolist()} .. "
          f"{scene.bounds_max.tolist()}; {len(poses)} random free poses; seed {args.seed}")  # fmt: skip
    width = max(len(r[0]) for r in rows)
    for name, value, note in rows:
        print(f"{name:<{width}}  {value:>20}  {note}")
    return 0


def region_ref_one(region, caster, T, p, size_class) -> bool:  # type: ignore[no-untyped-def]
    """Obviously correct E test of one point (reference for the benchmark)."""
    sensor = region.sensor
    d = float(np.linalg.norm(p - T[:3, 3]))
    if not sensor.min_range_m <= d <= sensor.range_for(size_class):
        return False
    q = (p - T[:3, 3]) @ T[:3, :3]
    if not (q[0] > 0 and abs(q[1]) <= q[0] * region.camera.tan_half_h
            and abs(q[2]) <= q[0] * region.camera.tan_half_v):  # fmt: skip
        return False
    hit = caster.cast(T[:3, 3], ((p - T[:3, 3]) / d)[None, :])
    return bool(hit.t_hit_m[0] >= d - region.visibility_margin_m)


_SYMMETRIC: dict[int, object] = {}


def astar_length(grid: NavigationGrid, start_xy: np.ndarray, goal_xy: np.ndarray) -> float:
    """Graph distance between the cells of two points by A* (Euclidean heuristic), per goal."""
    import heapq
    import math

    if id(grid) not in _SYMMETRIC:
        sym = grid.graph.maximum(grid.graph.T).tocsr()
        _SYMMETRIC[id(grid)] = (sym.indptr.tolist(), sym.indices.tolist(), sym.data.tolist())
    indptr, indices, data = _SYMMETRIC[id(grid)]  # type: ignore[misc]
    ny = grid.shape[1]
    s_cell, g_cell = grid.cell_of(np.vstack([start_xy, goal_xy]))[0]
    source, target = int(s_cell[0] * ny + s_cell[1]), int(g_cell[0] * ny + g_cell[1])
    gi, gj, res = int(g_cell[0]), int(g_cell[1]), grid.resolution_m

    def h(node: int) -> float:
        return res * math.hypot(node // ny - gi, node % ny - gj)

    best = {source: 0.0}
    heap = [(h(source), 0.0, source)]
    while heap:
        _, g, node = heapq.heappop(heap)
        if node == target:
            return g
        if g > best.get(node, np.inf):
            continue
        for k in range(indptr[node], indptr[node + 1]):
            nb, ng = indices[k], g + data[k]
            if ng < best.get(nb, math.inf):
                best[nb] = ng
                heapq.heappush(heap, (ng + h(nb), ng, nb))
    return float("inf")


if __name__ == "__main__":
    raise SystemExit(main())
