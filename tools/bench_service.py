"""Load test of ``slim-fg serve`` on loopback: concurrent simulated episodes over HTTP.

Starts ``slim-fg serve --simulate SCENE`` in a subprocess on 127.0.0.1 (a free port), then

1. **HTTP**: ``--sessions`` threads at once, each with its own client and session, each runs a
   simulated episode (``drive_simulated_episode``; target ``--targets[i % n]``, seed ``i``, at
   most ``--max-views`` views). Times every ``observations`` and ``next_view`` request;
2. **in process, as loaded**: the same episodes with ``run_search`` in as many threads of this
   process (the server's situation without HTTP), timing every planning step;
3. **in process, alone**: the same episodes one after another.

Reports requests per second, p50 / p99 latency of both endpoints, p50 / p99 of the in-process
planning step in 2 and 3, the ratio of the HTTP p99 of ``next_view`` to each, failed requests,
and whether every HTTP episode equals its in-process twin (no session mixed with another).
Only 127.0.0.1 is contacted; every loop is bounded in count and by ``--deadline-s``.

Usage: ``.venv/bin/python tools/bench_service.py [--sessions 20] [--max-views 6] [--json OUT]``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"n": 0, "p50_ms": float("nan"), "p99_ms": float("nan")}
    v = np.asarray(values) * 1e3
    return {"n": int(v.size), "p50_ms": float(np.percentile(v, 50)),
            "p99_ms": float(np.percentile(v, 99)), "max_ms": float(v.max())}


def _start_server(scene: str, sessions: int) -> tuple[subprocess.Popen[str], str]:
    import httpx

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("SLIM_FG_TOKEN", None)
    process = subprocess.Popen(
        [sys.executable, "-m", "slim_fg.cli.main", "serve", "--host", "127.0.0.1", "--port", "0",
         "--simulate", scene, "--max-sessions", str(sessions + 8)],
        stdout=subprocess.PIPE, text=True, env=env,
    )
    assert process.stdout is not None
    match = re.search(r"http://127\.0\.0\.1:\d+", process.stdout.readline())
    if match is None:
        process.kill()
        raise SystemExit("bench_service: the server did not print its URL")
    url = match.group(0)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{url}/health", timeout=2).status_code == 200:
                return process, url
        except httpx.TransportError:
            time.sleep(0.2)
    process.kill()
    raise SystemExit("bench_service: the server did not become healthy in 120 s")


def _episodes(args: argparse.Namespace) -> list[tuple[str, int]]:
    targets = [t.strip() for t in args.targets.split(",") if t.strip()]
    return [(targets[i % len(targets)], i) for i in range(args.sessions)]


def run_http(url: str, args: argparse.Namespace) -> dict[str, Any]:
    from slim_fg.service import Client, ServiceError, drive_simulated_episode

    latencies: dict[str, list[float]] = {"observations": [], "next_view": []}
    results: dict[tuple[str, int], Any] = {}
    failures: list[str] = []
    lock = threading.Lock()
    stop_at = time.monotonic() + args.deadline_s

    def episode(job: tuple[str, int]) -> None:
        target, seed = job
        if time.monotonic() > stop_at:
            failures.append(f"{target}/{seed}: not started before the deadline")
            return

        def record(name: str, seconds: float) -> None:
            with lock:
                latencies[name].append(seconds)
            if time.monotonic() > stop_at:
                raise TimeoutError("deadline")

        try:
            with Client(url, timeout_s=300) as client:
                session = client.create_session(target, simulate=True, seed=seed, method=args.method)
                result = drive_simulated_episode(client, session, max_views=args.max_views,
                                                 on_step=record)
                client.belief(session.id, max_particles=1)
                client.delete_session(session.id)
            with lock:
                results[job] = result
        except (ServiceError, OSError, TimeoutError, ValueError) as exc:
            with lock:
                failures.append(f"{target}/{seed}: {exc}")

    jobs = _episodes(args)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        list(pool.map(episode, jobs))
    wall = time.perf_counter() - t0
    n_requests = sum(len(v) for v in latencies.values()) + 3 * len(results)  # + create, belief, delete
    return {
        "wall_s": wall,
        "requests": n_requests,
        "requests_per_s": n_requests / wall,
        "observations": _percentiles(latencies["observations"]),
        "next_view": _percentiles(latencies["next_view"]),
        "failures": failures,
        "results": results,
    }


def run_in_process(args: argparse.Namespace, threads: int) -> dict[str, Any]:
    from slim_fg.search.episode import (
        EpisodeConfig,
        instance_marginals,
        load_world,
        resolve_target,
        run_search,
    )
    from slim_fg.search.methods import get_method

    scene, world = load_world(args.scene)
    method = get_method(args.method)
    config = EpisodeConfig(max_views=args.max_views)

    def episode(job: tuple[str, int]) -> Any:
        target, seed = job
        obj = resolve_target(scene, target)
        marginals = instance_marginals(scene, obj) if method.use_context else None
        return job, run_search(scene, world, obj.class_name, method, marginals, seed=seed,
                               config=config)

    jobs = _episodes(args)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=threads) as pool:
        logs = dict(pool.map(episode, jobs))
    wall = time.perf_counter() - t0
    steps = [t for log in logs.values() for t in log.planning_times_s]
    return {"wall_s": wall, "planning_step": _percentiles(steps), "logs": logs}


def warm_up(url: str, args: argparse.Namespace) -> None:
    """A one-view episode per target on the server and in process: the imports and the maps'
    caches (marginals, observability per class, search trees) exist before any timing."""
    from slim_fg.service import Client, drive_simulated_episode

    targets = sorted({t for t, _ in _episodes(args)})
    with Client(url, timeout_s=300) as client:
        for target in targets:  # imports (gtsam, scikit-learn) happen on the first plan
            session = client.create_session(target, simulate=True, method=args.method)
            drive_simulated_episode(client, session, max_views=1)
            client.delete_session(session.id)
    warm = argparse.Namespace(**{**vars(args), "max_views": 1, "sessions": len(targets)})
    run_in_process(warm, threads=1)  # marginals, observability, trees: built once


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default=str(ROOT / "maps" / "apartment.yaml"))
    parser.add_argument("--sessions", type=int, default=20)
    parser.add_argument("--targets", default="coffee_machine,laptop,cup")
    parser.add_argument("--method", default="ihs-unknown")
    parser.add_argument("--max-views", type=int, default=6, help="views per episode at most")
    parser.add_argument("--deadline-s", type=float, default=900.0, help="HTTP phase time limit")
    parser.add_argument("--json", default=None, help="write the figures here")
    args = parser.parse_args(argv)
    if not 1 <= args.sessions <= 64:
        raise SystemExit("--sessions must be in 1..64")

    process, url = _start_server(args.scene, args.sessions)
    try:
        warm_up(url, args)
        http = run_http(url, args)
    finally:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
    loaded = run_in_process(args, threads=args.sessions)
    alone = run_in_process(args, threads=1)

    mixed = [
        f"{t}/{s}"
        for (t, s), result in http["results"].items()
        if result.view_poses != loaded["logs"][(t, s)].view_poses
        or result.search_time_s != loaded["logs"][(t, s)].search_time_s
    ]
    p99_http = http["next_view"]["p99_ms"]
    figures = {
        "cpus": os.cpu_count(),
        "sessions": args.sessions,
        "max_views": args.max_views,
        "http": {k: v for k, v in http.items() if k != "results"},
        "in_process_loaded": {k: v for k, v in loaded.items() if k != "logs"},
        "in_process_alone": {k: v for k, v in alone.items() if k != "logs"},
        "ratio_p99_next_view_to_loaded": p99_http / loaded["planning_step"]["p99_ms"],
        "ratio_p99_next_view_to_alone": p99_http / alone["planning_step"]["p99_ms"],
        "episodes_differing_from_in_process": mixed,
    }
    print(f"{args.sessions} concurrent sessions, {args.max_views} views at most, "
          f"{os.cpu_count()} CPUs, scene {Path(args.scene).name}, {args.method}")
    print(f"HTTP: {http['requests']} requests in {http['wall_s']:.1f} s = "
          f"{http['requests_per_s']:.1f} req/s, {len(http['failures'])} failed")
    for name in ("observations", "next_view"):
        p = http[name]
        print(f"  {name:<13} n={p['n']:4d}  p50 {p['p50_ms']:8.1f} ms  p99 {p['p99_ms']:8.1f} ms")
    for label, run in ((f"in process, {args.sessions} threads", loaded), ("in process, alone", alone)):
        p = run["planning_step"]
        print(f"  planning step ({label:<22}) n={p['n']:4d}  p50 {p['p50_ms']:8.1f} ms  "
              f"p99 {p['p99_ms']:8.1f} ms  (wall {run['wall_s']:.1f} s)")
    print(f"ratio p99 next_view / in-process planning step: loaded "
          f"{figures['ratio_p99_next_view_to_loaded']:.2f}x, alone "
          f"{figures['ratio_p99_next_view_to_alone']:.2f}x")
    print(f"episodes over HTTP equal to their in-process twin: "
          f"{len(http['results']) - len(mixed)}/{len(http['results'])}")
    for failure in http["failures"]:
        print(f"  failed: {failure}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1) + "\n", encoding="utf-8")
    return 0 if not http["failures"] and not mixed else 1


if __name__ == "__main__":
    sys.exit(main())
