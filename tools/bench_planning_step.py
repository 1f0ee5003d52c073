"""Benchmark: the planning step of real episodes, this tree against a reference revision, back to back.

Runs the same search episodes (every scene x method x target, seeds ``1000 ..``, the benchmark's
default settings, ``--relations kb``) once with this working tree and once with a git revision
(``--ref``, checked out into a temporary worktree), alternating the two ``--rounds`` times in
fresh processes, and prints per scene the median planning step [ms] of each, their ratio
(reference / this tree: above 1 is faster), and whether every episode came out the same (views
and path length), which a pure speed change must keep.

Usage::

    python tools/bench_planning_step.py [--ref HEAD] [--scenes maps/virtualhome/TestScene3.yaml ...]
        [--methods ihs-unknown ids-unknown uds] [--seeds 1] [--rounds 2]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
TARGETS = ("cup", "laptop", "coffee machine")
DEFAULT_SCENES = ("maps/apartment.yaml", "maps/virtualhome/TestScene1.yaml", "maps/virtualhome/TestScene3.yaml")

#: Runs in a child process whose ``sys.path`` starts with one tree: the episodes as JSON lines.
_CHILD = """
import json, sys
from slim_fg.search.episode import run_episode
scene, methods, seeds = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
run_episode(scene, "cup", "uds", 1, 0, oracle=False)  # warm-up: imports, world cache
for target in {targets!r}:
    for method in methods:
        for seed in range(1000, 1000 + seeds):
            r = run_episode(scene, target, method, seed, seed, oracle=False)
            print(json.dumps({{"key": [target, method, seed], "views": r["views"],
                               "path_m": round(r["path_length_m"], 9), "steps": r["planning_times_s"]}}))
"""


def _run(tree: Path, scene: str, methods: list[str], seeds: int) -> list[dict[str, Any]]:
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    code = _CHILD.format(targets=TARGETS)
    out = subprocess.run(
        [sys.executable, "-c", code, scene, ",".join(methods), str(seeds)],
        cwd=tree, env=env, check=True, capture_output=True, text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default="HEAD", help="the reference git revision (default HEAD)")
    parser.add_argument("--scenes", nargs="+", default=list(DEFAULT_SCENES))
    parser.add_argument("--methods", nargs="+", default=["ihs-unknown", "ids-unknown", "uds"])
    parser.add_argument("--seeds", type=int, default=1, help="episodes per (method, target)")
    parser.add_argument("--rounds", type=int, default=2, help="alternations of the two trees")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        ref_tree = Path(tmp) / "ref"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(ref_tree), args.ref],
            check=True,
        )
        try:
            print(f"scene: median planning step [ms], reference {args.ref} / this tree (ratio > 1: faster)")
            for scene in args.scenes:
                times: dict[str, list[float]] = {"ref": [], "this": []}
                episodes: dict[str, list[tuple[object, ...]]] = {"ref": [], "this": []}
                for _ in range(args.rounds):  # alternate, so drifts of the machine hit both
                    for name, tree in (("ref", ref_tree), ("this", ROOT)):
                        rows = _run(tree, scene, args.methods, args.seeds)
                        times[name] += [t for r in rows for t in r["steps"]]
                        episodes[name] = [(*r["key"], r["views"], r["path_m"]) for r in rows]
                ref_ms = 1000 * statistics.median(times["ref"])
                this_ms = 1000 * statistics.median(times["this"])
                same = episodes["ref"] == episodes["this"]
                print(
                    f"{scene}: {ref_ms:.1f} / {this_ms:.1f} ms over {len(times['this'])} steps, "
                    f"ratio {ref_ms / this_ms:.2f}; episodes {'identical' if same else 'DIFFERENT'} "
                    f"({len(episodes['this'])})"
                )
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(ref_tree)], check=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
