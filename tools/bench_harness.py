"""Overhead of the benchmark harness: the paper's 90-episode sweep with a fixed-cost fake episode.

Each fake episode sleeps ``--episode-s`` seconds (default 0.2) and returns synthetic numbers, so
the ideal wall time of ``N`` episodes on ``J`` jobs is ``ceil(N / J) * episode_s``. Prints the
measured wall time of the sweep (without the report), the ideal one and their ratio, for the
serial and the process-pool executors (and Dask with ``--dask``), then the time of the report
(tables and figures). Run: ``.venv/bin/python tools/bench_harness.py``.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from slim_fg.benchmark import BenchmarkConfig, load_records, run_benchmark
from slim_fg.benchmark.report import write_report
from slim_fg.benchmark.synthetic import synthetic_episode
from slim_fg.paths import default_scene_path

EPISODE_S = 0.2


def sleepy_episode(scene, target, method, seed, placement, kb_path=None):
    """The synthetic episode after ``EPISODE_S`` seconds of sleep (a stand-in for the search)."""
    time.sleep(EPISODE_S)
    return synthetic_episode(scene, target, method, seed, placement, kb_path)


def main() -> None:
    global EPISODE_S
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episode-s", type=float, default=EPISODE_S)
    parser.add_argument("--trials", type=int, default=6)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--dask", action="store_true", help="also time the Dask executor")
    args = parser.parse_args()
    EPISODE_S = args.episode_s
    with tempfile.TemporaryDirectory() as tmp:
        scene = default_scene_path()
        if not scene.is_file():  # the fake episode never reads it; the figure draws its map
            scene = Path(tmp) / "apartment.yaml"
            scene.write_text("# placeholder\n")
        runs = [("serial", 1, "process"), (f"process x{args.jobs}", args.jobs, "process")]
        if args.dask:
            runs.append((f"dask x{args.jobs}", args.jobs, "dask"))
        out = None
        for label, jobs, executor in runs:
            config = BenchmarkConfig(
                scenes=(str(scene),), trials=args.trials, jobs=jobs, executor=executor
            )
            out = Path(tmp) / label.replace(" ", "_")
            started = time.perf_counter()
            result = run_benchmark(
                config,
                out,
                episode_fn=sleepy_episode,
                progress=False,
                report=False,
            )
            wall = time.perf_counter() - started
            ideal = math.ceil(result.n_planned / jobs) * EPISODE_S
            print(
                f"{label:>12}: {result.n_planned} episodes in {wall:6.2f} s, ideal {ideal:6.2f} s, "
                f"ratio {wall / ideal:.3f}"
            )
        assert out is not None
        started = time.perf_counter()
        write_report(load_records(out / "episodes.jsonl"), out)
        print(f"      report: tables + 2 figures in {time.perf_counter() - started:.2f} s")


if __name__ == "__main__":
    main()
