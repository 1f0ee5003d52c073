"""Workers die with their parent; Ctrl-C prints one line and exits 130 (bench and kb build)."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bench_helpers import placeholder_scene

from slim_fg.benchmark.synthetic import synthetic_episode

REPO = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent

pytestmark = pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="reads the process tree from /proc (Linux)"
)


def sleeping_episode(scene_path, target, method, seed, placement, kb_path=None):
    """An episode that says it started (a file named by its pid) and then takes a minute."""
    Path(os.environ["SLIM_TEST_PIDS"], str(os.getpid())).touch()
    time.sleep(60)
    return synthetic_episode(scene_path, target, method, seed, placement, kb_path)


def descendants(pid: int) -> set[int]:
    found: set[int] = set()
    for children in Path(f"/proc/{pid}/task").glob("*/children"):
        for child in children.read_text().split():
            found |= {int(child)} | descendants(int(child))
    return found


def running(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status


def start(argv: list[str], tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    pids = tmp_path / "pids"
    pids.mkdir()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)]),
        "SLIM_TEST_PIDS": str(pids),
    }
    proc = subprocess.Popen(
        [sys.executable, "-m", "slim_fg.cli.main", *argv],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, as a terminal's foreground job
    )
    return proc, pids


def wait_for(condition, timeout: float, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            raise AssertionError(f"exited early: {proc.communicate()[1].decode()}")
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def bench_argv(tmp_path: Path, *extra: str) -> list[str]:
    scene = placeholder_scene(tmp_path)
    return [
        "bench", "--scene", scene, "--targets", "cup", "--methods", "uds,ihs-unknown",
        "--trials", "1", "--jobs", "2", "--out", str(tmp_path / "out"),
        "--episode-fn", "test_bench_workers:sleeping_episode",
        "--placements-fn", "slim_fg.benchmark.synthetic:two_placements", *extra,
    ]  # fmt: skip


def assert_all_end(pids: set[int], within_s: float) -> float:
    started = time.monotonic()
    while any(running(pid) for pid in pids):
        assert time.monotonic() - started < within_s, [p for p in pids if running(p)]
        time.sleep(0.05)
    return time.monotonic() - started


@pytest.mark.parametrize("executor", ["process", pytest.param("dask", marks=pytest.mark.slow)])
def test_workers_die_within_seconds_of_a_sigkilled_bench(tmp_path, executor):
    if executor == "dask":
        pytest.importorskip("dask.distributed")
    proc, pids = start(bench_argv(tmp_path, "--executor", executor), tmp_path)
    tree: set[int] = set()
    try:
        wait_for(lambda: len(list(pids.iterdir())) >= 2, 60.0, proc)
        workers = {int(p.name) for p in pids.iterdir()}
        tree = descendants(proc.pid)
        assert workers <= tree
        proc.kill()
        proc.wait()
        assert_all_end(tree, within_s=5.0)
    finally:
        if proc.poll() is None:
            proc.kill()
        for pid in tree:  # a failed test leaves no orphans behind
            if running(pid):
                os.kill(pid, signal.SIGKILL)


def assert_interrupted(proc: subprocess.Popen, command: str) -> None:
    tree = descendants(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C signals the whole foreground group
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err.decode()
    assert err.decode().splitlines() == [f"slim-fg {command}: interrupted"]
    assert_all_end(tree, within_s=5.0)


@pytest.mark.parametrize(
    "how",
    [
        ("--executor", "process"),
        ("--jobs", "1"),
        pytest.param(("--executor", "dask"), marks=pytest.mark.slow),
    ],
    ids=["process", "serial", "dask"],
)
def test_ctrl_c_during_bench_prints_one_line_and_exits_130(tmp_path, how):
    if "dask" in how:
        pytest.importorskip("dask.distributed")
    proc, pids = start(bench_argv(tmp_path, *how), tmp_path)
    started = 1 if "1" in how else 2
    try:
        wait_for(lambda: len(list(pids.iterdir())) >= started, 60.0, proc)
        assert_interrupted(proc, "bench")
        assert not (tmp_path / "out").exists()  # nothing recorded: nothing left behind
    finally:
        if proc.poll() is None:
            proc.kill()


def start_kb_build(tmp_path: Path) -> subprocess.Popen:
    """``kb build --jobs 2`` on a corpus of ~10 s of mining, once its 2 workers are mining."""
    rng = random.Random(0)
    words = ["cup", "table", "laptop", "desk", "sofa", "kitchen", "sink", "fridge", "bed"]
    corpus = tmp_path / "captions.txt"
    with open(corpus, "w") as handle:
        for _ in range(300_000):
            a, b, c = rng.choice(words), rng.choice(words), rng.choice(words)
            handle.write(f"a {a} on the {b} next to the {c}\n")
    out = tmp_path / "kb.json"
    argv = ["kb", "build", "--jobs", "2", "--format", "text", str(corpus), "--out", str(out)]
    proc, _ = start(argv, tmp_path)
    wait_for(lambda: len(descendants(proc.pid)) >= 2, 60.0, proc)
    time.sleep(1.0)
    return proc


def test_ctrl_c_during_kb_build_with_two_jobs(tmp_path):
    proc = start_kb_build(tmp_path)
    try:
        assert_interrupted(proc, "kb build")
        assert list(tmp_path.glob("*.json")) == [] and list(tmp_path.glob(".kb.json*")) == []
    finally:
        if proc.poll() is None:
            proc.kill()


def test_kb_build_workers_die_with_a_sigkilled_parent(tmp_path):
    proc = start_kb_build(tmp_path)
    tree = descendants(proc.pid)
    try:
        proc.kill()
        proc.wait()
        assert_all_end(tree, within_s=5.0)
    finally:
        for pid in tree:
            if running(pid):
                os.kill(pid, signal.SIGKILL)
