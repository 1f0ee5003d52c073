"""Throughput of the Dask local cluster against the process pool on one real sweep.

Runs the same sweep of ``--episodes`` real search episodes (default 1000: every method on the
cup of ``--scene``, default the two-room test scene at about 50 ms an episode) with
``--executor process --jobs J`` and on a Dask ``LocalCluster`` of ``J`` single-threaded worker
processes, back to back, alternating which goes first for ``--rounds`` rounds, each into a fresh
folder and without the report. Prints per run the wall time (start-up included: the pool's
forkserver, the cluster's scheduler and nannies), episodes/s, the workers' busy share (the
episodes' own wall time summed / (J x wall)) and the parent process's CPU time per episode (the
harness, and for the local cluster Dask's scheduler and client too: the executor's overhead,
which competes with the workers for the cores and, unlike wall time, hardly depends on what
else loads the machine); then the median episodes/s of each executor and
their ratio (aim of issue 28: dask >= 0.8 x process on 2 cores). Also checks that both give the
same records (timings aside).

Run: ``.venv/bin/python tools/bench_executors.py [--episodes 1000] [--rounds 1] [--jobs 2]``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import tempfile
import time
from pathlib import Path

from slim_fg.benchmark import BenchmarkConfig, run_benchmark
from slim_fg.benchmark.config import METHODS

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = REPO / "tests" / "data" / "search" / "two_rooms.yaml"
TIMINGS = ("wall_time_s", "planning_time_s", "planning_times_s")


def run_once(executor: str, config: BenchmarkConfig, out: Path) -> tuple[float, float, list[dict]]:
    """Wall time [s] of one sweep into ``out``, this process's CPU time [s] during it (the
    harness; with a local cluster also Dask's scheduler and client) and the records."""
    started, cpu = time.perf_counter(), time.process_time()
    result = run_benchmark(config, out, progress=False, report=False)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    if result.failed or not result.complete:
        raise SystemExit(f"{executor}: {len(result.failed)} episodes failed: {result.failed}")
    return wall, cpu, list(result.records)


def comparable(records: list[dict]) -> list[dict]:
    return sorted(
        ({k: v for k, v in r.items() if k not in TIMINGS} for r in records),
        key=lambda r: r["key"],
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--scene", default=str(DEFAULT_SCENE))
    parser.add_argument("--target", default="cup")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    trials = math.ceil(args.episodes / len(METHODS))
    rates: dict[str, list[float]] = {"process": [], "dask": []}
    reference: list[dict] | None = None
    with tempfile.TemporaryDirectory() as tmp:
        for round_ in range(args.rounds):
            order = ("process", "dask") if round_ % 2 == 0 else ("dask", "process")
            for executor in order:
                config = BenchmarkConfig(
                    scenes=(args.scene,),
                    targets=(args.target,),
                    methods="all",
                    trials=trials,
                    seed=args.seed,
                    jobs=args.jobs,
                    executor=executor,
                )
                out = Path(tmp) / f"{executor}{round_}"
                wall, cpu, records = run_once(executor, config, out)
                busy = sum(r["wall_time_s"] for r in records) / (args.jobs * wall)
                rates[executor].append(len(records) / wall)
                print(
                    f"round {round_} {executor:>7} x{args.jobs}: {len(records)} episodes in "
                    f"{wall:6.1f} s = {rates[executor][-1]:5.1f} episodes/s, workers busy "
                    f"{busy:.0%}, parent CPU {1000 * cpu / len(records):.1f} ms/episode",
                    flush=True,
                )
                if reference is None:
                    reference = comparable(records)
                elif comparable(records) != reference:
                    raise SystemExit(f"{executor}: records differ from the first run's")
    process, dask = (statistics.median(rates[e]) for e in ("process", "dask"))
    print(
        f"median: process {process:.1f} episodes/s, dask {dask:.1f} episodes/s, "
        f"dask / process = {dask / process:.2f} (aim >= 0.8)"
    )
    print(json.dumps({"process": rates["process"], "dask": rates["dask"]}))


if __name__ == "__main__":
    main()
