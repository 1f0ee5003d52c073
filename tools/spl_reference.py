"""Print the SPL of a placement-set oracle per target (slim_fg.benchmark.spl_reference).

An upper reference for the benchmark's SPL: a searcher told the set of a target's placements
(every one equally likely) visits them in the best order along the shortest paths.

    python tools/spl_reference.py [--scene maps/apartment.yaml] [--targets cup laptop "coffee machine"]
        [--start-random [--seed 0] [--trials 30]]

With ``--start-random`` the reference of the benchmark's ``--variant start-random`` trials: per
trial ``k`` of ``--seed``, the oracle starts where that trial's robot starts and the target stands
at placement ``k mod n``; printed is the mean SPL over the trials. Every row also gives the
expected stops (looks) and search time [s] under the benchmark's time model (drive at the
robot's speed, one look per stop, turning not counted). Several instances of a class (an
imported ProcTHOR house) are one stop set: the nearest counts.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from slim_fg.benchmark.config import episode_seed, scene_label
from slim_fg.benchmark.plan import scene_placements
from slim_fg.benchmark.spl_reference import placement_reference, reference_cells
from slim_fg.search.episode import load_world, resolve_target, trial_start_pose


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="maps/apartment.yaml")
    parser.add_argument("--targets", nargs="+", default=["cup", "laptop", "coffee machine"])
    parser.add_argument("--start-random", action="store_true", help="the start-random trials' reference")
    parser.add_argument("--seed", type=int, default=0, help="the sweep's --seed (with --start-random)")
    parser.add_argument("--trials", type=int, default=30, help="trials per target (with --start-random)")
    args = parser.parse_args(argv)
    scene, world = load_world(args.scene)
    if args.start_random:
        label = scene_label(args.scene)
        print(f"{'target':16} {'placements':>10} {'trials':>6} {'expected SPL':>12} "
              f"{'stops':>6} {'time [s]':>9}  (random starts, seed {args.seed})")
        for target in args.targets:
            obj = resolve_target(scene, target)
            cells = reference_cells(scene, world, obj)  # several instances: one stop set
            own = scene_placements(args.scene, target)  # the placements trials cycle through
            spl, stops, time = [], [], []
            for trial in range(args.trials):  # the benchmark's seeds and placements
                seed = episode_seed(args.seed, label, target, trial)
                start = np.asarray(trial_start_pose(scene, world, seed)[:2])
                ref = placement_reference(scene, world, target, start_xy=start, cells=cells)
                k = own[trial % len(own)] if len(cells) > 1 else 0
                spl.append(ref.spl[k])
                stops.append(ref.stops[k])
                time.append(ref.time_s[k])
            print(f"{obj.class_name:16} {len(cells):>10} {args.trials:>6} {float(np.mean(spl)):>12.3f} "
                  f"{float(np.mean(stops)):>6.2f} {float(np.mean(time)):>9.1f}")
        return 0
    print(f"{'target':16} {'placements':>10} {'oracle [m]':>22} {'best order':>10} "
          f"{'path to each [m]':>22} {'expected SPL':>12} {'stops':>6} {'time [s]':>9}")
    for target in args.targets:
        ref = placement_reference(scene, world, target)
        fmt = lambda xs: " / ".join(f"{x:.2f}" for x in xs)  # noqa: E731
        print(f"{ref.target:16} {len(ref.oracle_m):>10} {fmt(ref.oracle_m):>22} "
              f"{'-'.join(map(str, ref.order)):>10} {fmt(ref.path_m):>22} {ref.mean_spl:>12.3f} "
              f"{ref.mean_stops:>6.2f} {ref.mean_time_s:>9.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
