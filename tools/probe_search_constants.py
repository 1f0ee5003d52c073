"""Probe how two search constants move the benchmark's figures (measurements, not choices).

Usage::

    python tools/probe_search_constants.py look-time [--values 10 3 1] [--modes oracle kb]
    python tools/probe_search_constants.py uniform-share [--values 0.3 0.6] [--trials 5]
        [--scene maps/virtualhome/TestScene1.yaml maps/virtualhome/TestScene2.yaml]
        [--targets cup ...] [--seed 0] [--variant start-random]

* ``look-time``: the planner's look-time constant (the denominator of gain per second; the
  robot's real look stays 10 s) on the apartment probe seeds 1000-1009 (never the benchmark's),
  IDS-Unknown, the three targets, placement ``seed mod n``. docs/results.md reports it: a
  path-weighted choice buys at most 0.04 SPL.
* ``uniform-share``: the target posterior's uniform share (``AgentConfig.prior_uniform_share``)
  on the given homes with the seeds of trials ``0 .. trials - 1`` of sweep seed ``--seed``
  (default 0, the benchmark's; use a probe seed, e.g. 1000, on the probe homes), IDS-Unknown,
  ``--relations misleading`` and ``kb`` (``--modes``), ``--targets``, ``--variant`` (e.g.
  ``start-random``). On VirtualHome homes this is a sensitivity only: no
  constant may be chosen on a home we evaluate on (docs/results.md).

Prints success / views / SPL per (value, mode). ``--jobs`` worker processes (default 2).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.benchmark.config import episode_seed  # noqa: E402
from slim_fg.benchmark.plan import scene_label, scene_placements, scene_target_classes  # noqa: E402
from slim_fg.search import agent as agent_module  # noqa: E402
from slim_fg.search.episode import run_episode  # noqa: E402
from slim_fg.search.variants import episode_config  # noqa: E402

TARGETS = ("cup", "laptop", "coffee machine")
PROBE_SEEDS = range(1000, 1010)


_LOOK_TIME_S: list[float] = []  # this worker's planner look time; empty: not patched yet


def _with_look_time(look_time_s: float) -> None:
    """Make every SearchAgent of this process plan with this look time (the simulator's look
    is unchanged): SearchAgent.__init__ is wrapped once, the value is read per agent."""
    if not _LOOK_TIME_S:
        original = agent_module.SearchAgent.__init__

        def init(self: Any, *args: Any, **kwargs: Any) -> None:
            original(self, *args, **kwargs)
            utility = replace(self.planner_config.utility, look_time_s=_LOOK_TIME_S[0])
            self.planner_config = replace(self.planner_config, utility=utility)

        agent_module.SearchAgent.__init__ = init  # type: ignore[method-assign]
        _LOOK_TIME_S.append(look_time_s)
    _LOOK_TIME_S[0] = look_time_s


def _spl(record: dict[str, Any]) -> float:
    oracle = float(record["oracle_path_length_m"])
    return float(record["success"]) * oracle / max(float(record["path_length_m"]), oracle, 1e-12)


def _look_time_episode(job: tuple[float, str, str, str, int, int]) -> tuple[float, str, float, float, float]:
    value, mode, scene, target, seed, placement = job
    _with_look_time(value)
    r = run_episode(scene, target, "ids-unknown", seed, placement, relations=mode)
    return value, mode, float(r["success"]), float(r["views"]), _spl(r)


def _te(record: dict[str, Any]) -> float:
    """Time efficiency: success x T* / max(T*, T), T* = oracle path / 1 m/s + one 10 s look."""
    best = float(record["oracle_path_length_m"]) / 1.0 + 10.0
    return float(record["success"]) * best / max(best, float(record["search_time_s"]))


def _share_episode(
    job: tuple[float, str, str, str, int, int, str, str],
) -> tuple[float, str, float, float, float, float, float, str]:
    value, mode, scene, target, seed, placement, variant, method = job
    cfg = episode_config(variant)
    cfg = replace(cfg, agent=replace(cfg.agent, prior_uniform_share=value))
    r = run_episode(scene, target, method, seed, placement, config=cfg, relations=mode)
    return (value, mode, float(r["success"]), float(r["views"]), _spl(r),
            float(r["search_time_s"]), _te(r), scene)


def _placement(scene: str, target: str, k: int) -> int:
    indices = scene_placements(scene, target)
    return int(indices[k % len(indices)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("probe", choices=("look-time", "uniform-share"))
    parser.add_argument("--values", type=float, nargs="+", default=None)
    parser.add_argument("--modes", nargs="+", default=None)
    parser.add_argument("--scene", nargs="+", default=None)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--targets", nargs="+", default=None,
                        help="(uniform-share; default: cup, laptop, coffee machine, or with "
                        "--own-targets each home's own)")
    parser.add_argument("--own-targets", action="store_true",
                        help="(uniform-share) each home's own target classes (imported homes)")
    parser.add_argument("--method", default="ids-unknown", help="(uniform-share)")
    parser.add_argument("--seed", type=int, default=0, help="sweep seed of the trials (uniform-share; 0: the benchmark's)")
    parser.add_argument("--variant", default="default", help="episode variant (uniform-share), e.g. start-random")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    if args.probe == "look-time":
        values = args.values or [10.0, 3.0, 1.0]
        modes = args.modes or ["oracle", "kb"]
        scenes = args.scene or [str(ROOT / "maps/apartment.yaml")]
        jobs = [(v, m, s, t, seed, _placement(s, t, seed)) for v in values for m in modes
                for s in scenes for t in TARGETS for seed in PROBE_SEEDS]
        work = _look_time_episode
    else:
        values = args.values or [0.3, 0.6]
        modes = args.modes or ["misleading", "kb"]
        scenes = args.scene or [str(ROOT / f"maps/virtualhome/TestScene{k}.yaml") for k in (1, 2)]
        def targets_of(scene: str) -> list[str]:
            if args.own_targets:
                return list(scene_target_classes(scene))
            return list(args.targets or TARGETS)

        jobs = [(v, m, s, t, episode_seed(args.seed, scene_label(s), t, k), _placement(s, t, k),
                 args.variant, args.method)
                for v in values for m in modes for s in scenes for t in targets_of(s)
                for k in range(args.trials)]
        work = _share_episode
    with Pool(args.jobs) as pool:  # one episode per task; each worker patches only itself
        out = pool.map(work, jobs, chunksize=1)
    if args.probe == "look-time":
        print(f"{args.probe:>14} {'mode':<11} {'success':>8} {'views':>6} {'SPL':>6} {'n':>4}")
        for v in values:
            for m in modes:
                rows = np.array([o[2:5] for o in out if o[0] == v and o[1] == m])
                print(f"{v:>14g} {m:<11} {rows[:, 0].mean():>8.2f} {rows[:, 1].mean():>6.2f} "
                      f"{rows[:, 2].mean():>6.3f} {len(rows):>4}")
        return 0
    # means over homes of each home's mean (every home weighs the same), as the benchmark does
    print(f"{args.probe:>14} {'mode':<11} {'success':>8} {'views':>6} {'SPL':>6} {'time s':>7} "
          f"{'TE':>6} {'homes':>5} {'n':>4}")
    for v in values:
        for m in modes:
            mine = [o for o in out if o[0] == v and o[1] == m]
            homes = sorted({o[7] for o in mine})
            per_home = np.array([np.mean([o[2:7] for o in mine if o[7] == h], axis=0) for h in homes])
            mean = per_home.mean(axis=0)
            print(f"{v:>14g} {m:<11} {mean[0]:>8.3f} {mean[1]:>6.2f} {mean[2]:>6.3f} "
                  f"{mean[3]:>7.1f} {mean[4]:>6.3f} {len(homes):>5} {len(mine):>4}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
