"""``slim-fg bench`` smoke tests with the synthetic episode, progress bar and argument errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from slim_fg.benchmark import BenchmarkConfig, run_benchmark
from slim_fg.benchmark.synthetic import synthetic_episode, two_placements
from slim_fg.cli.main import main

FAKE = [
    "--episode-fn",
    "slim_fg.benchmark.synthetic:synthetic_episode",
    "--placements-fn",
    "slim_fg.benchmark.synthetic:two_placements",
]


@pytest.fixture
def scene_file(tmp_path: Path) -> str:
    path = tmp_path / "tiny.yaml"
    path.write_text("# placeholder scene: the synthetic episode never reads it\n")
    return str(path)


def bench_args(scene: str, out: Path, *extra: str) -> list[str]:
    return [
        "bench",
        "--scene",
        scene,
        "--targets",
        "cup,coffee_machine",
        "--methods",
        "uds,ihs-unknown",
        "--trials",
        "3",
        "--jobs",
        "1",
        "--out",
        str(out),
        *FAKE,
        *extra,
    ]


def test_bench_cli_smoke(scene_file, tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(bench_args(scene_file, out)) == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # no progress bar: stderr is not a terminal
    assert captured.out.splitlines()[0].startswith(
        "12 of 12 episodes recorded (12 run now, 0 already done)"
    )
    for name in ("episodes.jsonl", "table.md", "table.csv", "paths.png", "metrics.png"):
        assert (out / name).is_file(), name
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(records) == 12
    assert {r["target"] for r in records} == {"cup", "coffee machine"}
    assert sorted(r["placement"] for r in records if r["method"] == "uds") == [0, 0, 0, 0, 1, 1]
    assert all("trajectory" not in r and r["wall_time_s"] >= 0.0 for r in records)
    # the recorded metrics are the episode's, unchanged
    first = records[0]
    expected = synthetic_episode(
        first["scene_path"], first["target"], first["method"], first["seed"], first["placement"]
    )
    for name in ("success", "views", "search_time_s", "path_length_m", "oracle_path_length_m"):
        assert first[name] == expected[name]
    with open(out / "table.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["target"], r["method"], r["n"]) for r in rows] == [
        ("cup", "uds", "3"),
        ("cup", "ihs-unknown", "3"),
        ("coffee machine", "uds", "3"),
        ("coffee machine", "ihs-unknown", "3"),
    ]
    assert "| Target | Metric | UDS | IHS-Unknown |" in (out / "table.md").read_text()

    assert main(bench_args(scene_file, out)) == 0  # rerun: nothing left to do
    assert "(0 run now, 12 already done)" in capsys.readouterr().out
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 12


def test_bench_cli_exit_1_when_episodes_fail(scene_file, tmp_path, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).parent))  # import test_bench_harness by name
    out = tmp_path / "bench"
    args = bench_args(scene_file, out)
    args[args.index("slim_fg.benchmark.synthetic:synthetic_episode")] = (
        "test_bench_harness:raise_for_coffee_machine_uds"
    )
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "3 episode(s) failed; rerun the same command" in err
    assert "tiny__coffee_machine__uds__t002 failed: RuntimeError: planner exploded" in err
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 9


def test_progress_bar_only_when_asked_or_on_a_terminal(scene_file, tmp_path, capsys):
    config = BenchmarkConfig(scenes=(scene_file,), targets=("cup",), methods="uds", trials=2)
    run_benchmark(
        config,
        tmp_path / "a",
        episode_fn=synthetic_episode,
        n_placements=two_placements,
        report=False,
    )
    assert capsys.readouterr().err == ""  # progress=None and stderr is not a TTY
    run_benchmark(
        config,
        tmp_path / "b",
        episode_fn=synthetic_episode,
        n_placements=two_placements,
        report=False,
        progress=True,
    )
    err = capsys.readouterr().err
    assert "bench" in err and "2/2" in err


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("--methods", "uds,astar"), "unknown method(s) 'astar'"),
        (("--targets", "cup,teapot"), "teapot"),
        (("--trials", "0"), "trials must be >= 1"),
        (("--jobs", "0"), "jobs must be >= 1"),
        (("--scheduler", "tcp://127.0.0.1:1"), "needs executor 'dask'"),
        (("--seed", "-1"), "seed must be >= 0"),
    ],
)
def test_bench_cli_bad_arguments_exit_2(scene_file, tmp_path, capsys, change, message):
    out = tmp_path / "bench"
    args = bench_args(scene_file, out)
    flag, value = change
    if flag in args:
        args[args.index(flag) + 1] = value
    else:
        args += [flag, value]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("slim-fg bench: error:") and message in err
    assert not out.exists()  # nothing written


def test_bench_cli_missing_scene_exit_2(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(bench_args(str(tmp_path / "nowhere.yaml"), out)) == 2
    assert "scene file not found" in capsys.readouterr().err
    assert not out.exists()


def test_planning_summary_line():
    from slim_fg.cli.bench import planning_summary

    records = [
        {"scene": "a", "planning_times_s": [0.010, 0.030]},
        {"scene": "b", "planning_times_s": [0.100]},
        {"scene": "b"},  # an episode that found the target without planning
    ]
    assert planning_summary(records) == "planning step median 30 ms over 3 steps (a 20 ms, b 100 ms)"
    assert planning_summary([{"scene": "a", "planning_times_s": [0.05]}]) == (
        "planning step median 50 ms over 1 step"
    )
    assert planning_summary([{"scene": "a"}]) is None
