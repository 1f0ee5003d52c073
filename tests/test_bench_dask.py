"""The Dask executor: a small sweep on a LocalCluster gives the same records as a serial run."""

from __future__ import annotations

from pathlib import Path

import pytest

from slim_fg.benchmark import BenchmarkConfig, run_benchmark
from slim_fg.benchmark.synthetic import synthetic_episode, two_placements

distributed = pytest.importorskip("dask.distributed")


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
