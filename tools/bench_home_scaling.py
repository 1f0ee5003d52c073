"""How an episode's set-up and its planning step grow with the home (rooms, furniture).

For each scene file, in a fresh process (nothing cached): the seconds to load the scene and
build its world (voxels, ray casting, navigation grid), the target's relation marginals, the
first view's planning step (lazy imports included: what a user waits for), and the median of the later planning steps of one IDS-Unknown
episode; then the rooms, landmarks and obstacles of the home. Prints one row a home and a
least-squares slope of the step against the landmark count.

    python tools/bench_home_scaling.py SCENE.yaml ... [--target cup] [--seed 1]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from slim_fg.search.episode import load_world, run_search
from slim_fg.relation_graph.scene_marginals import instance_marginals
from slim_fg.search.trial import resolve_target
t_import = time.perf_counter()
scene, world = load_world(sys.argv[1])
t_load = time.perf_counter()
target = sys.argv[2] if sys.argv[2] in {o.class_name for o in scene.targets()} else scene.targets()[0].class_name
marginals = instance_marginals(scene, resolve_target(scene, target))
t_marg = time.perf_counter()
log = run_search(scene, world, target, "ids-unknown", marginals, seed=int(sys.argv[3]))
print(json.dumps({
    "imports_s": t_import - t0, "load_s": t_load - t_import, "marginals_s": t_marg - t_load,
    "steps_s": list(log.planning_times_s), "episode_s": time.perf_counter() - t_marg,
    "views": log.views, "rooms": len(scene.rooms), "landmarks": len(scene.landmarks()),
    "obstacles": len(scene.obstacles), "target": target,
}))
"""


def measure(scene: str, target: str, seed: int) -> dict:
    """One home in a fresh interpreter."""
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, scene, target, str(seed)],
        capture_output=True, text=True, check=True, cwd=ROOT,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+")
    parser.add_argument("--target", default="cup")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    rows = []
    print(f"{'home':<14} {'rooms':>5} {'landm':>5} {'obst':>5} {'import s':>8} {'load s':>7} "
          f"{'marg s':>7} {'1st step s':>10} {'to 1st view s':>13} {'step ms':>8} {'views':>5}")
    for scene in args.scenes:
        r = measure(scene, args.target, args.seed)
        later = r["steps_s"][1:]  # the first step pays the lazy imports: reported on its own
        step = statistics.median(later) * 1000 if later else float("nan")
        first = r["steps_s"][0] if r["steps_s"] else float("nan")
        rows.append((r["landmarks"], step))
        total = r["imports_s"] + r["load_s"] + r["marginals_s"] + first
        print(f"{Path(scene).stem:<14} {r['rooms']:>5} {r['landmarks']:>5} {r['obstacles']:>5} "
              f"{r['imports_s']:>8.2f} {r['load_s']:>7.2f} {r['marginals_s']:>7.2f} {first:>10.2f} "
              f"{total:>13.2f} {step:>8.0f} {r['views']:>5}")
    data = np.array([row for row in rows if np.isfinite(row[1])])
    if len(data) >= 2:
        slope, intercept = np.polyfit(data[:, 0], data[:, 1], 1)
        print(f"planning step ~ {intercept:.0f} ms + {slope:.2f} ms per landmark (least squares)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
