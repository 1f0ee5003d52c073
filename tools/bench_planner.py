#!/usr/bin/env python
"""Benchmark one planning step: GMMs (target + landmarks), candidates, gtsam optimisation, utilities.

Setting: the bundled apartment (``maps/apartment.yaml``), the cup as target and 12 landmarks,
100 particles each (13 objects x 100 particles, as in the paper), the world's navigation grid
(clearance, one all-goals Dijkstra pass) and its ray-cast effective region E. With
``--synthetic`` (or if the world model cannot be loaded) it uses a hand-made apartment-like SDF
of four 5 m x 5.5 m rooms with doorways, straight-line distances and the frustum E.

Particles imitate a belief in the middle of a search: each landmark has 70 % of its particles
around its true position (sigma 0.3 m) and 30 % spread uniformly; the target has three clusters
on its placements plus 20 % uniform particles. Every step draws new particles (fixed seeds).

Prints the median and 90th percentile per stage [ms] and the ratio of the median total to the
200 ms aim (< 1 is within the aim).

Usage: ``.venv/bin/python tools/bench_planner.py [--steps 20] [--method hybrid] [--synthetic]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_gmm import GMMConfig, LocationGMM, fit_location_gmm
from slim_fg.seeding import make_rng, spawn_rngs
from slim_fg.view_planning import PlannerConfig, SensorGeometry, select_next_view

AIM_MS = 200.0
N_PARTICLES = 100


@dataclass
class World:
    name: str
    robot_xy: NDArray[np.float64]
    bounds: tuple[NDArray[np.float64], NDArray[np.float64]]
    target: str
    target_class: str
    target_centres: NDArray[np.float64]  # (p, 3)
    landmarks: dict[str, NDArray[np.float64]]  # id -> true centre (3,)
    clearance: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    nav_field: (
        Callable[[NDArray[np.float64]], Callable[[NDArray[np.float64]], NDArray[np.float64]]] | None
    )
    region: Callable[[NDArray[np.float64], NDArray[np.float64], str], NDArray[np.bool_]] | None
    sensor: SensorGeometry


def real_world() -> World:
    from slim_fg.scene.navigation import NavigationGrid
    from slim_fg.scene.scene_file import load_scene
    from slim_fg.sim.detector import Detector

    scene = load_scene()
    grid = NavigationGrid.from_scene(scene)
    detector = Detector(scene)
    cup = scene.target("cup")
    landmarks = {o.id: o.box.center for o in scene.landmarks()[:12]}
    class_of = {o.id: o.class_name for o in scene.objects}
    class_of["cup"] = "cup"

    def region(T: NDArray[np.float64], pts: NDArray[np.float64], name: str) -> NDArray[np.bool_]:
        return detector.effective_region(T, pts, class_of.get(name, name))

    placements = np.array([p.center for p in cup.placements])
    return World(
        name="apartment (maps/apartment.yaml, ray-cast E, Dijkstra d_nav)",
        robot_xy=np.asarray(scene.start_pose[:2], dtype=float),
        bounds=(scene.bounds_min, scene.bounds_max),
        target="cup",
        target_class="cup",
        target_centres=placements,
        landmarks=landmarks,
        clearance=grid.clearance_m,
        nav_field=lambda start: grid.distances_from(start).at,
        region=region,
        sensor=SensorGeometry.from_sensor_config(scene.sensor, "small"),
    )


def synthetic_world() -> World:
    """Four rooms of 5 m x 5.5 m in a 10 m x 11 m box, 1 m doorways, robot radius 0.3 m."""
    walls = [  # (x0, y0, x1, y1) [m]
        (-0.1, -0.1, 10.1, 0.0),
        (-0.1, 11.0, 10.1, 11.1),
        (-0.1, 0.0, 0.0, 11.0),
        (10.0, 0.0, 10.1, 11.0),
        (4.95, 0.0, 5.05, 2.0),
        (4.95, 3.0, 5.05, 8.0),
        (4.95, 9.0, 5.05, 11.0),
        (0.0, 5.45, 2.0, 5.55),
        (3.0, 5.45, 7.0, 5.55),
        (8.0, 5.45, 10.0, 5.55),
        (2.0, 2.0, 3.0, 3.0),
        (7.0, 7.5, 8.5, 8.5),
    ]
    lo = np.array([w[:2] for w in walls])
    hi = np.array([w[2:] for w in walls])

    def clearance(xy: NDArray[np.float64]) -> NDArray[np.float64]:
        p = np.asarray(xy, dtype=float)[:, None, :]
        q = np.abs(p - (lo + hi) / 2) - (hi - lo) / 2
        sdf = np.linalg.norm(np.maximum(q, 0.0), axis=2) + np.minimum(q.max(axis=2), 0.0)
        return sdf.min(axis=1) - 0.3

    rng = np.random.default_rng(123)
    landmarks = {f"landmark_{i}": np.r_[rng.uniform(0.5, 9.5, 2), 0.4] for i in range(12)}
    return World(
        name="synthetic 4-room SDF (frustum E, straight-line d_nav)",
        robot_xy=np.array([1.0, 1.0]),
        bounds=(np.array([0.0, 0.0, 0.0]), np.array([10.0, 11.0, 2.0])),
        target="cup",
        target_class="cup",
        target_centres=np.array([[2.5, 8.0, 0.75], [7.5, 2.5, 0.9], [8.0, 9.5, 0.45]]),
        landmarks=landmarks,
        clearance=clearance,
        nav_field=None,
        region=None,
        sensor=SensorGeometry(),
    )


def draw_particles(world: World, rng: np.random.Generator) -> dict[str, NDArray[np.float64]]:
    lo, hi = world.bounds

    def uniform(n: int) -> NDArray[np.float64]:
        return np.column_stack(
            [rng.uniform(lo[0], hi[0], n), rng.uniform(lo[1], hi[1], n), rng.uniform(0.0, 1.2, n)]
        )

    out = {}
    for name, centre in world.landmarks.items():
        n_near = int(0.7 * N_PARTICLES)
        near = centre + rng.normal(0.0, [0.3, 0.3, 0.05], size=(n_near, 3))
        out[name] = np.vstack([near, uniform(N_PARTICLES - n_near)])
    per = int(0.8 * N_PARTICLES) // len(world.target_centres)
    clusters = [
        c + rng.normal(0.0, [0.25, 0.25, 0.03], size=(per, 3)) for c in world.target_centres
    ]
    target = np.vstack([*clusters, uniform(N_PARTICLES - per * len(world.target_centres))])
    out[world.target] = target
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20, help="planning steps to time")
    parser.add_argument("--method", choices=["hybrid", "direct"], default="hybrid")
    parser.add_argument("--criterion", choices=["bic", "bayesian"], default="bic")
    parser.add_argument("--max-components", type=int, default=4, help="GMMConfig.max_components")
    parser.add_argument(
        "--all-gmms",
        action="store_true",
        help="with --method direct, fit the landmarks' GMMs too (U_DS does not use them)",
    )
    parser.add_argument("--synthetic", action="store_true", help="use the hand-made SDF world")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    world = None
    if not args.synthetic:
        try:
            world = real_world()
        except Exception as exc:  # the world model is optional here
            print(f"real world model unavailable ({exc!r}); using the synthetic one")
    if world is None:
        world = synthetic_world()
    config = PlannerConfig(sensor=world.sensor)
    gmm_config = GMMConfig(criterion=args.criterion, max_components=args.max_components)
    rng = make_rng(args.seed)
    cooccurrence = {name: float(v) for name, v in zip(world.landmarks, rng.uniform(0.1, 0.9, 12))}

    # warm-up: imports (sklearn, gtsam), open3d scene build, first-call caches
    particles = draw_particles(world, rng)
    gmm = fit_location_gmm(particles[world.target], np.zeros(N_PARTICLES), gmm_config, rng=rng)
    nav = world.nav_field(world.robot_xy) if world.nav_field else None
    select_next_view(
        gmm,
        {},
        {},
        world.robot_xy,
        nav,
        world.clearance,
        world.region,
        config,
        target_class=world.target_class,
        method=args.method,
    )

    stages = ["gmms", "candidates", "optimization", "navigation", "landmarks", "utility", "total"]
    rows: dict[str, list[float]] = {s: [] for s in stages}
    nav_pass: list[float] = []
    cpu_total: list[float] = []
    n_cands, n_feasible, n_components = [], [], []
    for step_rng in spawn_rngs(rng, args.steps):
        particles = draw_particles(world, step_rng)
        c0 = time.process_time()
        t0 = time.perf_counter()
        gmms: dict[str, LocationGMM] = {
            name: fit_location_gmm(pos, np.zeros(len(pos)), gmm_config, rng=step_rng)
            for name, pos in particles.items()
            if name == world.target or args.method == "hybrid" or args.all_gmms
        }
        t1 = time.perf_counter()
        c1 = time.process_time()
        if world.nav_field is not None:
            nav = world.nav_field(world.robot_xy)  # the world's one Dijkstra pass per step
        nav_pass.append(time.perf_counter() - t1)
        c2 = time.process_time()
        target_gmm = gmms.pop(world.target)
        choice = select_next_view(
            target_gmm,
            gmms,
            cooccurrence,
            world.robot_xy,
            nav,
            world.clearance,
            world.region,
            config,
            target_class=world.target_class,
            method=args.method,
            rng=step_rng,
        )
        cpu_total.append(c1 - c0 + time.process_time() - c2)
        rows["gmms"].append(t1 - t0)
        for stage in stages[1:-1]:
            rows[stage].append(choice.timings_s[stage])
        rows["total"].append(t1 - t0 + choice.timings_s["total"])
        n_cands.append(len(choice.candidates))
        n_feasible.append(int(choice.feasible.sum()))
        n_components.append(sum(g.n_components for g in gmms.values()) + target_gmm.n_components)

    print(f"world: {world.name}")
    print(
        f"{args.steps} steps, method {args.method}, GMM criterion {args.criterion} "
        f"(max {args.max_components} components), "
        f"{'13' if args.method == 'hybrid' or args.all_gmms else '1'} GMM fits per step, "
        f"13 objects x {N_PARTICLES} particles"
    )
    print(
        f"candidates per step: median {int(np.median(n_cands))}, feasible {int(np.median(n_feasible))};"
        f" GMM components over the fitted objects: median {int(np.median(n_components))}"
    )
    print(f"{'stage':<14}{'median ms':>11}{'p90 ms':>9}")
    for stage in stages:
        ms = 1e3 * np.asarray(rows[stage])
        print(f"{stage:<14}{np.median(ms):>11.1f}{np.percentile(ms, 90):>9.1f}")
    if world.nav_field is not None:
        ms = 1e3 * np.asarray(nav_pass)
        print(
            f"{'(nav pass)':<14}{np.median(ms):>11.1f}{np.percentile(ms, 90):>9.1f}"
            "   world's Dijkstra sweep, not in total"
        )
    ms = 1e3 * np.asarray(cpu_total)
    print(
        f"{'total (CPU)':<14}{np.median(ms):>11.1f}{np.percentile(ms, 90):>9.1f}"
        "   process CPU time of the same work (less sensitive to other load)"
    )
    import os

    print(f"load average at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    ratio = float(np.median(rows["total"])) * 1e3 / AIM_MS
    print(f"median total / {AIM_MS:.0f} ms aim = {ratio:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
