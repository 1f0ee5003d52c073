"""The Dask executor: a small sweep on a LocalCluster gives the same records as a serial run;
an episode that raises, or that kills every worker it runs on, is a failed episode (reported,
not recorded, retried by a rerun), never a lost one or a traceback. The sweep on separate
``dask scheduler`` / ``dask worker`` processes with a worker killed is in
test_bench_dask_cluster.py."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import re
from pathlib import Path

import pytest

from slim_fg.benchmark import BenchmarkConfig, run_benchmark
from slim_fg.benchmark.config import EpisodeSpec
from slim_fg.benchmark.executors import (
    WorkerCheck,
    WorkerMismatchError,
    checked_episode,
    on_worker,
    worker_check,
)
from slim_fg.benchmark.synthetic import one_placement, synthetic_episode, two_placements

distributed = pytest.importorskip("dask.distributed")
import dask  # noqa: E402  (installed with dask.distributed)


def on_cluster(tmp_path: Path, cluster, targets: tuple[str, ...], trials: int) -> BenchmarkConfig:
    """A uds sweep of a placeholder scene on ``cluster``."""
    scene = tmp_path / "tiny.yaml"
    scene.write_text("# placeholder scene\n")
    return BenchmarkConfig(
        scenes=(str(scene),),
        targets=targets,
        methods=("uds",),
        trials=trials,
        executor="dask",
        scheduler=cluster.scheduler_address,
    )


def strip(records):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in records]


@pytest.mark.slow
def test_dask_local_cluster_sweep_matches_serial(tmp_path: Path):
    scene = tmp_path / "tiny.yaml"
    scene.write_text("# placeholder scene\n")
    common = dict(
        scenes=(str(scene),),
        targets=("cup", "laptop"),
        methods=("uds", "ihs-unknown"),
        trials=2,
        seed=3,
    )
    serial = run_benchmark(
        BenchmarkConfig(**common, jobs=1),
        tmp_path / "serial",
        episode_fn=synthetic_episode,
        n_placements=two_placements,
        report=False,
    )
    with distributed.LocalCluster(
        n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        config = BenchmarkConfig(**common, executor="dask", scheduler=cluster.scheduler_address)
        out = tmp_path / "dask"
        first = run_benchmark(
            config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
        )
        assert (first.n_planned, first.n_run, first.failed) == (8, 8, {})
        assert strip(first.records) == strip(serial.records)
        assert len((out / "episodes.jsonl").read_text().splitlines()) == 8
        assert len(list((out / "trajectories").iterdir())) == 4  # trial 0 of 2 x 2 cells
        again = run_benchmark(
            config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
        )
        assert (again.n_run, again.n_skipped) == (0, 8)


def raising_episode(scene_path, target, method, seed, placement, kb_path=None):
    """The synthetic episode, except that laptop episodes on placement 1 raise."""
    if target == "laptop" and placement == 1:
        raise ValueError(f"no laptop at placement {placement}")
    return synthetic_episode(scene_path, target, method, seed, placement, kb_path)


def worker_killing_episode(scene_path, target, method, seed, placement, kb_path=None):
    """Ends the worker process that runs it, at once (as a segfault or the OOM killer would)."""
    os._exit(1)


def test_on_worker_makes_file_paths_absolute(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "home.yaml").write_text("#\n")
    (tmp_path / "kb.json").write_text("{}")
    spec = EpisodeSpec("maps/home.yaml", "home", "cup", "uds", 0, 1, 0, kb_path="kb.json")
    sent = on_worker(spec)
    assert sent.scene_path == str(tmp_path / "maps" / "home.yaml")
    assert sent.kb_path == str(tmp_path / "kb.json")
    assert sent.key == spec.key
    assert dataclasses.replace(sent, scene_path=spec.scene_path, kb_path=spec.kb_path) == spec
    # A bundled scene's name (no such file here) and no KB are sent as they are.
    named = dataclasses.replace(spec, scene_path="apartment", kb_path=None)
    assert on_worker(named) == named


def test_worker_check_names_what_the_worker_sees_otherwise(tmp_path: Path):
    scene = tmp_path / "home.yaml"
    scene.write_text("# placeholder scene\n")
    spec = on_worker(EpisodeSpec(str(scene), "home", "cup", "uds", 0, 1, 0))
    check = worker_check(spec)
    sha = hashlib.sha256(b"# placeholder scene\n").hexdigest()
    assert check.files[0] == ("scene", str(scene), sha)
    assert {what for what, _, _ in check.files} == {"scene", "knowledge base", "vocabulary"}
    expected = synthetic_episode(str(scene), "cup", "uds", 1, 0)
    assert checked_episode(synthetic_episode, spec, check)[0] == expected
    scene.write_text("# another scene\n")  # edited after the sweep was planned
    with pytest.raises(
        WorkerMismatchError,
        match=rf"has another scene {re.escape(str(scene))} \(sha256 [0-9a-f]{{12}}, not {sha[:12]}\)",
    ):
        checked_episode(synthetic_episode, spec, check)
    scene.unlink()
    with pytest.raises(
        WorkerMismatchError, match=rf"has no scene file {re.escape(str(scene))}; install"
    ):
        checked_episode(synthetic_episode, spec, check)
    older = WorkerCheck("0.0.1", ())
    with pytest.raises(WorkerMismatchError, match=r"has slim-fg \S+, not 0.0.1; install the same"):
        checked_episode(synthetic_episode, spec, older)


@pytest.mark.slow
def test_dask_episode_that_raises_is_failed_and_retried(tmp_path: Path):
    with distributed.LocalCluster(
        n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        config = on_cluster(tmp_path, cluster, ("cup", "laptop"), trials=2)
        out = tmp_path / "out"
        first = run_benchmark(
            config, out, episode_fn=raising_episode, n_placements=two_placements, report=False
        )
        assert first.failed == {"tiny__laptop__uds__t001": "ValueError: no laptop at placement 1"}
        assert sorted(r["key"] for r in first.records) == [
            "tiny__cup__uds__t000",
            "tiny__cup__uds__t001",
            "tiny__laptop__uds__t000",
        ]
        again = run_benchmark(
            config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
        )
        assert (again.n_run, again.n_skipped, again.failed) == (1, 3, {})


@pytest.mark.slow
def test_dask_episode_that_kills_its_workers_is_failed(tmp_path: Path):
    # The scheduler gives up on a task after its workers died allowed-failures + 1 times.
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 1}),
        distributed.LocalCluster(
            n_workers=1, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
    ):
        out = tmp_path / "out"
        result = run_benchmark(
            on_cluster(tmp_path, cluster, ("cup",), trials=1),
            out,
            episode_fn=worker_killing_episode,
            n_placements=one_placement,
            report=False,
        )
        assert list(result.failed) == ["tiny__cup__uds__t000"]
        assert result.failed["tiny__cup__uds__t000"].startswith("KilledWorker: ")
        assert result.records == ()
        assert not (out / "episodes.jsonl").exists()  # nothing recorded
