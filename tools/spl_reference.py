"""Print the SPL of a placement-set oracle per target (slim_fg.benchmark.spl_reference).

An upper reference for the benchmark's SPL: a searcher told the set of a target's placements
(every one equally likely) visits them in the best order along the shortest paths.

    python tools/spl_reference.py [--scene maps/apartment.yaml] [--targets cup laptop "coffee machine"]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from slim_fg.benchmark.spl_reference import placement_reference
from slim_fg.search.episode import load_world


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="maps/apartment.yaml")
    parser.add_argument("--targets", nargs="+", default=["cup", "laptop", "coffee machine"])
    args = parser.parse_args(argv)
    scene, world = load_world(args.scene)
    print(f"{'target':16} {'placements':>10} {'oracle [m]':>22} {'best order':>10} "
          f"{'path to each [m]':>22} {'expected SPL':>12}")
    for target in args.targets:
        ref = placement_reference(scene, world, target)
        fmt = lambda xs: " / ".join(f"{x:.2f}" for x in xs)  # noqa: E731
        print(f"{ref.target:16} {len(ref.oracle_m):>10} {fmt(ref.oracle_m):>22} "
              f"{'-'.join(map(str, ref.order)):>10} {fmt(ref.path_m):>22} {ref.mean_spl:>12.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
