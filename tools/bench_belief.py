"""Benchmark one update of the SLiM location belief (Algorithm 1).

Scenes: an apartment of 10 m x 11 m with 4 rooms; n objects with vocabulary-like sizes, beliefs
initialised "known" around random positions; relation marginals drawn at random so that each
object has about ``--related`` neighbours with 1 - B(Disjoint) > 0.2 plus its room; one view with
a 4 m, 90 degree wedge as E and two detections. Cases: 13 objects x 100 particles and 30 objects x
1000 particles, each with the full O(n K M^2) context and the O(n K M C) representative option.

Two layouts: "spread" (objects anywhere in the apartment: few particle pairs are close, the
exact box-predicate pass sees few pairs) and "clustered" (all objects within 2 m: the worst case).

Usage: ``.venv/bin/python tools/bench_belief.py [--repeats 20] [--seed 0]``. Prints a table of
median (and minimum) wall times per update and the full / representative ratio.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import (
    BeliefEnvironment,
    ContextConfig,
    DictRelationBeliefs,
    ObjectSpec,
    ParticleFilterConfig,
    RoomRegion,
    filter_step,
    initialize_beliefs,
    neighbourhoods,
)
from slim_fg.observation import Detection, Observation
from slim_fg.relation_graph.relations import N_RELATIONS, Relation

SIZES = np.array([[0.09, 0.09, 0.11], [0.35, 0.25, 0.03], [1.2, 0.8, 0.75], [2.0, 0.9, 0.85], [0.8, 0.75, 1.8]])


def make_scene(n_objects: int, n_particles: int, related: float, rng: np.random.Generator, layout: str = "spread"):  # type: ignore[no-untyped-def]
    rooms = (
        RoomRegion.from_box("kitchen", "kitchen", (0, 0, 0), (5, 5, 2.5)),
        RoomRegion.from_box("living room", "living room", (5, 0, 0), (10, 6, 2.5)),
        RoomRegion.from_box("bedroom", "bedroom", (0, 5, 0), (5, 11, 2.5)),
        RoomRegion.from_box("bathroom", "bathroom", (5, 6, 0), (10, 11, 2.5)),
    )
    names = [f"obj{k:02d}" for k in range(n_objects)]
    specs = [ObjectSpec(n, f"class{k % 7}", SIZES[k % len(SIZES)], movable=bool(k % 2)) for k, n in enumerate(names)]
    if layout == "spread":  # objects anywhere in the apartment
        priors = {n: rng.uniform((0, 0, 0.3), (10, 11, 1.2)) for n in names}
    else:  # every object within 2 m x 2 m x 1 m: most particle pairs are near (worst case)
        priors = {n: rng.uniform((3, 3, 0.3), (5, 5, 1.3)) for n in names}
    table: dict[tuple[str, str], NDArray[np.float64]] = {}
    p_related = related / max(n_objects - 1, 1)
    for a in range(n_objects):
        for b in range(a + 1, n_objects):
            dist = rng.dirichlet(np.ones(N_RELATIONS))
            if rng.random() >= p_related:
                dist = 0.1 * dist
                dist[Relation.DISJOINT] += 0.9
            table[(names[a], names[b])] = dist
        for r, room in enumerate(rooms):
            p_in = 0.7 if r == a % 4 else 0.05
            table[(names[a], room.name)] = np.array([p_in, 0, 0, 0, 0, 1 - p_in])
    marginals = DictRelationBeliefs(table)

    def free(n: int, g: np.random.Generator) -> NDArray[np.float64]:
        return g.uniform((0, 0, 0), (10, 11, 2.0), size=(n, 3))

    from slim_fg.location_belief import InitConfig

    beliefs = initialize_beliefs(
        specs, "known", priors=priors, config=InitConfig(n_particles=n_particles), rng=rng
    )
    pose = np.eye(4)
    pose[:3, 3] = (2.0, 2.0, 1.2)

    def in_region(points: NDArray[np.float64], class_name: str) -> NDArray[np.bool_]:
        d = points - pose[:3, 3]
        dist = np.linalg.norm(d[:, :2], axis=1)
        return (dist < 4.0) & (d[:, 0] > np.abs(d[:, 1]))

    dets = (Detection("class0", priors[names[0]]), Detection("class2", priors[names[2]]))
    obs = Observation(pose, dets, in_region)
    env = BeliefEnvironment(rooms=rooms, free_space=free)
    return beliefs, obs, marginals, env


def time_update(beliefs, obs, marginals, env, config, repeats: int, seed: int):  # type: ignore[no-untyped-def]
    """Median and minimum wall time [s] of one update; Gamma(i) computed once, as LocationBelief does."""
    rng = np.random.default_rng(seed)
    gamma = neighbourhoods(list(beliefs), [r.name for r in env.rooms], marginals, config.context.neighbour_threshold)
    result = filter_step(beliefs, obs, marginals, environment=env, config=config, rng=rng)  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        filter_step(beliefs, obs, marginals, environment=env, config=config, rng=rng, neighbours=gamma)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.min(times)), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--related", type=float, default=4.0, help="mean object neighbours per object")
    parser.add_argument("--representatives", type=int, default=16, help="C of the representative option")
    args = parser.parse_args()
    full = ParticleFilterConfig()
    rep = replace(full, context=ContextConfig(mode="representative", n_representatives=args.representatives))
    print(f"# one update of Algorithm 1; median (min) of the runs; C = {args.representatives}")
    print("| layout | objects x M | K (mean Gamma, objects + rooms) | object edges | full [ms] | representative [ms] | full / rep |")
    print("|---|---|---|---|---|---|---|")
    for layout in ("spread", "clustered"):
        for n, m, reps in ((13, 100, args.repeats), (30, 1000, max(3, args.repeats // 5))):
            beliefs, obs, marginals, env = make_scene(n, m, args.related, np.random.default_rng(args.seed), layout)
            t_full, min_full, res = time_update(beliefs, obs, marginals, env, full, reps, args.seed)
            t_rep, min_rep, _ = time_update(beliefs, obs, marginals, env, rep, reps, args.seed)
            k = np.mean([len(v) for v in res.neighbours.values()])
            print(
                f"| {layout} | {n} x {m} | {k:.1f} | {res.n_edges} | {1e3 * t_full:.2f} ({1e3 * min_full:.2f}) | "
                f"{1e3 * t_rep:.2f} ({1e3 * min_rep:.2f}) | {t_full / t_rep:.1f} |"
            )


if __name__ == "__main__":
    main()
