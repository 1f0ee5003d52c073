"""A sweep on a real Dask cluster survives the loss of a worker.

The test starts ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1 (separate OS
processes, each in its own session so that a worker's nanny and its worker process go together),
runs ``slim-fg bench --executor dask --scheduler tcp://127.0.0.1:PORT`` (the real CLI, in a
subprocess, from the repository root with a relative scene path while the workers run in another
folder), SIGKILLs one worker's process group once ``episodes.jsonl`` holds some episodes and the
worker has episodes in flight, and checks that the sweep still completes with every episode
exactly once and with the records of a process-pool run of the same sweep (timings aside).

The sweep is real: every search method on the two-room test scene (about 50 ms an episode).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

distributed = pytest.importorskip("dask.distributed")

REPO = Path(__file__).resolve().parents[1]
SCENE = "tests/data/search/two_rooms.yaml"  # relative to REPO, where the bench runs
TRIALS = 12
METHODS = 5
N_EPISODES = TRIALS * METHODS
SWEEP = f"--scene {SCENE} --targets cup --methods all --trials {TRIALS} --seed 11".split()
#: Episodes recorded before the kill: past every worker's first (slow, world-loading) episode.
KILL_AFTER = 12
#: Record fields that are timings (they differ between any two runs).
TIMINGS = ("wall_time_s", "planning_time_s", "planning_times_s")
WAIT_S = 60.0


def dask_cli() -> list[str]:
    """The venv's ``dask`` command (``python -m dask`` where the script is not installed)."""
    script = Path(sys.executable).with_name("dask")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "dask"]


def slim_fg_bench(*args: str) -> list[str]:
    return [sys.executable, "-m", "slim_fg.cli.main", "bench", *args]


def wait_for(condition, what: str, logs: list[Path], timeout: float = WAIT_S):
    """Poll ``condition()`` every 20 ms until it returns a true value; fail naming ``what``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}\n{tails(logs)}")


def tails(logs: list[Path]) -> str:
    return "\n".join(f"--- {log.name}\n{log.read_text()[-3000:]}" for log in logs if log.is_file())


def count_lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.is_file() else 0


@contextlib.contextmanager
def cluster(folder: Path) -> Iterator[tuple[str, dict[str, subprocess.Popen], list[Path]]]:
    """A scheduler and two workers (``w0``, ``w1``), every process killed at the end.

    Yields the scheduler address, the worker processes by name and the log files. The scheduler
    exits by itself after 120 s without work and the workers 60 s after losing it, so nothing
    outlives a test process that is itself killed.
    """
    procs: list[subprocess.Popen] = []
    logs: list[Path] = []

    def start(name: str, argv: list[str]) -> subprocess.Popen:
        log = folder / f"{name}.log"
        logs.append(log)
        with log.open("wb") as sink:
            proc = subprocess.Popen(
                argv, cwd=folder, stdout=sink, stderr=subprocess.STDOUT, start_new_session=True
            )
        procs.append(proc)
        return proc

    try:
        scheduler_file = folder / "scheduler.json"
        start(
            "scheduler",
            [
                *dask_cli(),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(scheduler_file),
                "--idle-timeout",
                "120",
            ],
        )

        def address() -> str | None:
            with contextlib.suppress(OSError, ValueError):
                return json.loads(scheduler_file.read_text())["address"]
            return None

        where = wait_for(address, "the scheduler file", logs)
        workers = {
            name: start(
                name,
                [
                    *dask_cli(),
                    "worker",
                    where,
                    "--name",
                    name,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--death-timeout",
                    "60",
                    "--local-directory",
                    str(folder / name),
                ],
            )
            for name in ("w0", "w1")
        }
        yield where, workers, logs
    finally:
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        for proc in procs:
            proc.wait(timeout=10)


def records(out: Path) -> dict[str, dict]:
    """The records of ``out/episodes.jsonl`` by key, timings replaced by the number of steps;
    fails if a key is recorded twice."""
    lines = (out / "episodes.jsonl").read_text().splitlines()
    by_key: dict[str, dict] = {}
    for line in lines:
        record = json.loads(line)
        assert record["key"] not in by_key, f"{record['key']} recorded twice"
        record["n_steps"] = len(record.get("planning_times_s") or [])
        by_key[record["key"]] = {k: v for k, v in record.items() if k not in TIMINGS}
    return by_key


@pytest.mark.slow
def test_sweep_survives_a_killed_worker(tmp_path: Path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    on_cluster = tmp_path / "dask"
    with cluster(tmp_path) as (address, workers, logs):
        client = distributed.Client(address, timeout="30s")
        try:
            client.wait_for_workers(2, timeout=WAIT_S)
            names = {
                info["name"]: addr for addr, info in client.scheduler_info()["workers"].items()
            }
            bench_log = tmp_path / "bench.log"
            logs.append(bench_log)
            with bench_log.open("wb") as sink:
                bench = subprocess.Popen(
                    slim_fg_bench(
                        *SWEEP,
                        "--executor",
                        "dask",
                        "--scheduler",
                        address,
                        "--out",
                        str(on_cluster),
                    ),
                    cwd=REPO,
                    env=env,
                    stdout=sink,
                    stderr=subprocess.STDOUT,
                )
            try:
                episodes = on_cluster / "episodes.jsonl"

                def victim_busy() -> tuple[str, ...]:
                    assert bench.poll() is None, f"the sweep ended before the kill\n{tails(logs)}"
                    if count_lines(episodes) < KILL_AFTER:
                        return ()
                    return tuple(client.processing(workers=[names["w0"]])[names["w0"]])

                wait_for(victim_busy, f"{KILL_AFTER} episodes and a busy w0", logs)
                os.killpg(workers["w0"].pid, signal.SIGKILL)
                recorded_at_kill = count_lines(episodes)
                rc = bench.wait(timeout=2 * WAIT_S)
            finally:
                if bench.poll() is None:
                    bench.kill()
            assert rc == 0, tails(logs)
            assert list(client.scheduler_info()["workers"]) == [names["w1"]]  # w0 is gone
            # The scheduler's account of w0's end: the tasks it had (running or queued there).
            (removal,) = [
                e for _, e in client.get_events(names["w0"]) if e.get("action") == "remove-worker"
            ]
            assert removal["expected"] is False
            in_flight = removal["processing-tasks"]
        finally:
            client.close()
    assert recorded_at_kill < N_EPISODES  # the kill landed in the middle of the sweep
    in_pool = tmp_path / "pool"
    pool = subprocess.run(
        slim_fg_bench(*SWEEP, "--executor", "process", "--jobs", "2", "--out", str(in_pool)),
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=2 * WAIT_S,
    )
    assert pool.returncode == 0, pool.stderr
    dask_records, pool_records = records(on_cluster), records(in_pool)
    assert len(dask_records) == N_EPISODES
    # The episodes w0 had when it died (task keys are "<episode key>-<run>") were run again on
    # w1 and recorded once.
    lost = {task.rsplit("-", 1)[0] for task in in_flight}
    assert lost and lost <= set(dask_records)
    assert dask_records == pool_records
    for trajectory in (in_pool / "trajectories").iterdir():
        assert (on_cluster / "trajectories" / trajectory.name).read_text() == trajectory.read_text()
