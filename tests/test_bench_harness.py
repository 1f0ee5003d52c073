"""Benchmark harness: planning, seeds, the episodes file, resume after a kill, failures."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from slim_fg.benchmark import (
    METHODS,
    BenchmarkConfig,
    BenchmarkError,
    EpisodeSpec,
    EpisodeStore,
    episode_seed,
    parse_methods,
    parse_targets,
    plan_episodes,
    run_benchmark,
)
from slim_fg.benchmark.harness import make_record
from slim_fg.benchmark.metrics import summarize
from slim_fg.benchmark.synthetic import synthetic_episode, two_placements

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def scene_file(tmp_path: Path) -> str:
    path = tmp_path / "tiny.yaml"
    path.write_text("# placeholder scene: the fake episodes never read it\n")
    return str(path)


def small_config(scene: str, **changes) -> BenchmarkConfig:
    values = dict(
        scenes=(scene,),
        targets=("cup", "coffee machine"),
        methods=("uds", "ids-unknown", "ihs-unknown"),
        trials=3,
        seed=5,
        jobs=1,
    )
    values.update(changes)
    return BenchmarkConfig(**values)


def without_wall_time(records):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in records]


def reference_records(scene: str, tmp_path: Path, **changes) -> list[dict]:
    out = tmp_path / "reference"
    result = run_benchmark(
        small_config(scene, **changes),
        out,
        episode_fn=synthetic_episode,
        n_placements=two_placements,
        report=False,
    )
    return without_wall_time(result.records)


# --- names and plan ----------------------------------------------------------------------------


def test_parse_methods():
    assert parse_methods("all") == METHODS
    assert parse_methods("IHS_Unknown, uds,uds") == ("ihs-unknown", "uds")
    with pytest.raises(BenchmarkError, match=r"unknown method.*'ids'.*valid: all, uds"):
        parse_methods("ids")


def test_parse_targets_canonical_names():
    assert parse_targets("cup,laptop,coffee_machine") == ("cup", "laptop", "coffee machine")
    assert parse_targets("Coffee Machine,cups") == ("coffee machine", "cup")
    with pytest.raises(ValueError, match="teapot"):
        parse_targets("teapot")
    with pytest.raises(BenchmarkError, match="room class"):
        parse_targets("kitchen")


def test_seeds_are_method_independent_and_distinct(scene_file):
    config = small_config(scene_file, methods="all", trials=4)
    specs = plan_episodes(config, two_placements)
    assert len(specs) == 1 * 2 * 5 * 4
    assert len({s.key for s in specs}) == len(specs)
    by_trial: dict[tuple[str, int], set[int]] = {}
    for spec in specs:
        by_trial.setdefault((spec.target, spec.trial), set()).add(spec.seed)
        assert spec.placement == spec.trial % 2
    assert all(len(seeds) == 1 for seeds in by_trial.values())  # same seed for every method
    seeds = [next(iter(s)) for s in by_trial.values()]
    assert len(set(seeds)) == len(seeds)  # trials and targets differ
    # a pure function of (seed, scene label, target, trial): stable across runs and machines
    assert episode_seed(5, "tiny", "cup", 0) == specs[0].seed
    assert episode_seed(5, "tiny", "cup", 0) == episode_seed(5, "tiny", "cup", 0)
    assert episode_seed(6, "tiny", "cup", 0) != episode_seed(5, "tiny", "cup", 0)
    assert 0 <= specs[0].seed < 2**32


def test_placements_cycle_through_the_scene_count(scene_file):
    specs = plan_episodes(small_config(scene_file, trials=7), lambda path, target: 3)
    assert [s.placement for s in specs if s.method == "uds" and s.target == "cup"] == [
        0,
        1,
        2,
        0,
        1,
        2,
        0,
    ]


def test_config_rejects_bad_values(scene_file):
    with pytest.raises(BenchmarkError, match="trials must be >= 1"):
        small_config(scene_file, trials=0)
    with pytest.raises(BenchmarkError, match="jobs must be >= 1"):
        small_config(scene_file, jobs=0)
    with pytest.raises(BenchmarkError, match="distinct names"):
        small_config(scene_file, scenes=(scene_file, scene_file))
    with pytest.raises(BenchmarkError, match="needs executor 'dask'"):
        small_config(scene_file, scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(FileNotFoundError, match="scene file not found"):
        plan_episodes(small_config("/nonexistent/scene.yaml"), two_placements)


def test_make_record_checks_the_episode_fields():
    spec = EpisodeSpec("s.yaml", "s", "cup", "uds", 0, 1, 0)
    good = {"success": True, "views": 2, "search_time_s": 3, "path_length_m": 1.5}
    record = make_record(spec, {**good, "trajectory": [[0, 0, 0]], "scene": "x"}, 0.25)
    assert "trajectory" not in record
    assert record["scene"] == "s" and record["scene_path"] == "s.yaml"
    assert record["search_time_s"] == 3.0 and record["wall_time_s"] == 0.25
    assert record["key"] == "s__cup__uds__t000"
    timed = make_record(spec, {**good, "planning_times_s": [1, 0.5]}, 0.0)
    assert timed["planning_times_s"] == [1.0, 0.5]
    for bad, message in [
        ({"success": 1}, "success must be a bool"),
        ({"views": 2.5}, "views must be an int"),
        ({"path_length_m": float("nan")}, "path_length_m must be finite"),
        ({"oracle_path_length_m": -1.0}, "oracle_path_length_m must be finite and >= 0"),
        ({"planning_times_s": [0.1, -0.2]}, "planning_times_s must be a list of finite"),
        ({"planning_times_s": 0.1}, "planning_times_s must be a list"),
    ]:
        with pytest.raises(BenchmarkError, match=message):
            make_record(spec, {**good, **bad}, 0.0)
    with pytest.raises(BenchmarkError, match="lacks"):
        make_record(spec, {"success": True}, 0.0)


# --- the episodes file -------------------------------------------------------------------------


def test_store_repairs_a_truncated_last_line(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.jsonl")
    store.append({"key": "a", "views": 1})
    store.append({"key": "b", "views": 2})
    intact = store.path.read_bytes()
    with open(store.path, "ab") as handle:
        handle.write(b'{"key": "c", "vie')  # killed mid-write
    assert list(store.load(repair=False)) == ["a", "b"]
    assert store.path.read_bytes().endswith(b'"vie')  # repair=False leaves the file alone
    assert list(store.load()) == ["a", "b"]
    assert store.path.read_bytes() == intact
    store.append({"key": "c", "views": 3})
    assert list(store.load()) == ["a", "b", "c"]


def test_store_keeps_a_complete_last_line_without_newline(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.jsonl")
    store.path.write_bytes(b'{"key": "a"}\n{"key": "b"}')
    assert list(store.load()) == ["a", "b"]
    assert store.path.read_bytes() == b'{"key": "a"}\n{"key": "b"}\n'


def test_store_rejects_a_malformed_middle_line(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.jsonl")
    store.path.write_bytes(b'{"key": "a"}\n{"key": \n{"key": "c"}\n')
    with pytest.raises(BenchmarkError, match=r"episodes\.jsonl:2: malformed JSON"):
        store.load()
    store.path.write_bytes(b'{"key": "a"}\n{"views": 3}\n')
    with pytest.raises(BenchmarkError, match=r"episodes\.jsonl:2: record without a 'key'"):
        store.load()


# --- running and resuming ----------------------------------------------------------------------


def test_rerun_skips_finished_episodes(scene_file, tmp_path):
    config = small_config(scene_file)
    out = tmp_path / "run"
    first = run_benchmark(
        config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
    )
    assert (first.n_planned, first.n_run, first.n_skipped) == (18, 18, 0)
    assert first.complete and not first.failed
    trajectories = sorted(p.name for p in (out / "trajectories").iterdir())
    assert len(trajectories) == 2 * 3  # trial 0 of every (target, method)
    assert all("__t000" in name for name in trajectories)
    second = run_benchmark(
        config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
    )
    assert (second.n_run, second.n_skipped) == (0, 18)
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 18
    config_json = json.loads((out / "config.json").read_text())
    assert config_json["seed"] == 5 and config_json["trials"] == 3


KILL_SCRIPT = textwrap.dedent(
    """
    import os, sys
    from slim_fg.benchmark import BenchmarkConfig, run_benchmark
    from slim_fg.benchmark.synthetic import synthetic_episode, two_placements

    calls = 0

    def dies_after_four(*args):
        global calls
        calls += 1
        if calls == 5:
            os._exit(17)  # the whole benchmark process dies, as with kill -9
        return synthetic_episode(*args)

    config = BenchmarkConfig(
        scenes=(sys.argv[1],), targets=("cup", "coffee machine"),
        methods=("uds", "ids-unknown", "ihs-unknown"), trials=3, seed=5, jobs=1,
    )
    run_benchmark(config, sys.argv[2], episode_fn=dies_after_four, n_placements=two_placements)
    """
)


def test_resume_after_a_killed_run_loses_and_duplicates_nothing(scene_file, tmp_path):
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-c", KILL_SCRIPT, scene_file, str(out)],
        env=env,
        capture_output=True,
        timeout=120,
    )
    assert proc.returncode == 17, proc.stderr.decode()
    lines = (out / "episodes.jsonl").read_bytes().splitlines()
    assert len(lines) == 4
    with open(out / "episodes.jsonl", "ab") as handle:  # and a write cut short on top
        handle.write(b'{"key": "tiny__cup__uds__t00')
    config = small_config(scene_file)
    resumed = run_benchmark(
        config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
    )
    assert (resumed.n_skipped, resumed.n_run) == (4, 14)
    keys = [json.loads(line)["key"] for line in (out / "episodes.jsonl").read_bytes().splitlines()]
    assert len(keys) == 18 and len(set(keys)) == 18
    assert without_wall_time(resumed.records) == reference_records(scene_file, tmp_path)


def crash_worker_on_trial_1(scene, target, method, seed, placement, kb_path):
    """Episode whose worker process dies in trial 1 of the cup with ihs-unknown."""
    if target == "cup" and method == "ihs-unknown" and placement == 1:
        os._exit(3)
    return synthetic_episode(scene, target, method, seed, placement, kb_path)


def raise_for_coffee_machine_uds(scene, target, method, seed, placement, kb_path):
    """Episode that raises for every coffee-machine episode of uds."""
    if target == "coffee machine" and method == "uds":
        raise RuntimeError("planner exploded")
    return synthetic_episode(scene, target, method, seed, placement, kb_path)


def test_failed_episodes_are_reported_not_recorded_and_retried(scene_file, tmp_path):
    config = small_config(scene_file)
    out = tmp_path / "fails"
    first = run_benchmark(
        config,
        out,
        episode_fn=raise_for_coffee_machine_uds,
        n_placements=two_placements,
        report=False,
    )
    assert sorted(first.failed) == [f"tiny__coffee_machine__uds__t00{k}" for k in range(3)]
    assert first.failed["tiny__coffee_machine__uds__t000"] == "RuntimeError: planner exploded"
    assert (first.n_run, len(first.records), first.complete) == (15, 15, False)
    second = run_benchmark(
        config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
    )
    assert (second.n_skipped, second.n_run, second.complete) == (15, 3, True)
    assert without_wall_time(second.records) == reference_records(scene_file, tmp_path)


@pytest.mark.slow
def test_process_pool_survives_a_dying_worker_and_resumes(scene_file, tmp_path):
    config = small_config(scene_file, jobs=2)
    out = tmp_path / "pool"
    first = run_benchmark(
        config, out, episode_fn=crash_worker_on_trial_1, n_placements=two_placements, report=False
    )
    assert first.failed  # the broken pool fails the episodes that were still pending
    assert all("BrokenProcessPool" in message for message in first.failed.values())
    assert first.n_run + len(first.failed) == 18
    second = run_benchmark(
        config, out, episode_fn=synthetic_episode, n_placements=two_placements, report=False
    )
    assert second.n_skipped == first.n_run and second.complete
    assert without_wall_time(second.records) == reference_records(scene_file, tmp_path)


def test_placements_are_read_from_the_scene_file(tmp_path):
    scene_file = pytest.importorskip("slim_fg.scene.scene_file")
    from slim_fg.benchmark.plan import scene_n_placements
    from slim_fg.scene.model import Box, Placement, Room, Scene, SceneObject

    table = SceneObject("table", "table", Box([2.0, 0.0, 0.375], [1.0, 0.8, 0.75]))
    cup = SceneObject(
        "cup",
        "cup",
        Box([2.0, 0.0, 0.8], [0.1, 0.1, 0.1]),
        is_target=True,
        placements=(
            Placement([2.0, 0.0, 0.8], support="table"),
            Placement([2.2, 0.2, 0.8], support="table"),
        ),
    )
    scene = Scene(
        name="tiny",
        source="test",
        bounds_min=[-1.0, -2.0, 0.0],
        bounds_max=[4.0, 2.0, 2.5],
        rooms=(Room("kitchen", "kitchen", [[-1, -2], [4, -2], [4, 2], [-1, 2]]),),
        objects=(table, cup),
    )
    path = str(scene_file.save_scene(scene, tmp_path / "tiny.yaml"))
    assert scene_n_placements(path, "cup") == 2
    with pytest.raises(
        BenchmarkError, match=r"no target of class 'laptop'; its targets are \['cup'\]"
    ):
        scene_n_placements(path, "laptop")
    specs = plan_episodes(
        BenchmarkConfig(scenes=(path,), targets=("cup",), methods="uds", trials=3)
    )
    assert [s.placement for s in specs] == [0, 1, 0]


def test_two_sweeps_cannot_share_a_folder(scene_file, tmp_path):
    fcntl = pytest.importorskip("fcntl")
    out = tmp_path / "locked"
    out.mkdir()
    with open(out / ".lock", "a") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)  # another sweep holds the folder
        with pytest.raises(BenchmarkError, match="another slim-fg bench is running"):
            run_benchmark(
                small_config(scene_file),
                out,
                episode_fn=synthetic_episode,
                n_placements=two_placements,
                report=False,
            )
    assert not (out / "episodes.jsonl").exists()
    result = run_benchmark(
        small_config(scene_file),
        out,
        episode_fn=synthetic_episode,
        n_placements=two_placements,
        report=False,
    )
    assert result.complete


# --- unsearchable placements -------------------------------------------------------------------


def unsearchable_episode(scene_path, target, method, seed, placement, kb_path=None):
    """A fake episode whose placement 1 no reachable pose can detect (oracle inf)."""
    return {
        "success": False,
        "views": 4,
        "search_time_s": 300.0,
        "path_length_m": 12.0,
        "termination": "timeout",
        "oracle_path_length_m": float("inf") if placement == 1 else 2.0,
    }


def test_an_unsearchable_episode_is_recorded_not_lost(scene_file, tmp_path):
    config = small_config(scene_file, targets=("cup",), methods=("uds",), trials=2)
    result = run_benchmark(
        config, tmp_path / "out", episode_fn=unsearchable_episode, n_placements=two_placements
    )
    assert result.failed == {} and result.complete
    normal, hidden = result.records
    assert normal["termination"] == "timeout" and normal["oracle_path_length_m"] == 2.0
    assert hidden["placement"] == 1
    assert (hidden["success"], hidden["termination"], hidden["oracle_path_length_m"]) == (
        False,
        "unsearchable",
        None,
    )
    assert hidden["episode_termination"] == "timeout" and hidden["episode_success"] is False
    (line,) = [
        r for r in (tmp_path / "out" / "table.csv").read_text().splitlines() if r.startswith("tiny")
    ]
    assert line.endswith(",1,,0")  # n_unsearchable 1, no planning times, n_no_oracle 0
    # SPL over the one trial with an oracle path: a failure scores 0
    cells = summarize(result.records)
    assert cells[0].spl.mean == 0.0 and cells[0].spl.n == 1 and cells[0].n == 2


def test_trials_cycle_through_the_searchable_placements(tmp_path):
    scene_file = pytest.importorskip("slim_fg.scene.scene_file")
    from slim_fg.benchmark.plan import scene_n_placements, scene_placements

    path = tmp_path / "marked.yaml"
    source = (REPO / "tests" / "data" / "scenes" / "small.yaml").read_text()
    path.write_text(
        source.replace(
            "      - {position: [3.0, 0.5, 0.0], yaw: 1.0}",
            "      - {position: [1.0, 2.0, 0.0], searchable: false}\n"
            "      - {position: [3.0, 0.5, 0.0], yaw: 1.0}",
        )
    )
    assert [p.searchable for p in scene_file.load_scene(path).target("cup").placements] == [
        True,
        False,
        True,
    ]
    assert scene_placements(str(path), "cup") == (0, 2)
    assert scene_n_placements(str(path), "cup") == 2
    specs = plan_episodes(
        BenchmarkConfig(scenes=(str(path),), targets=("cup",), methods="uds", trials=5)
    )
    assert [s.placement for s in specs] == [0, 2, 0, 2, 0]
    none = tmp_path / "none_searchable.yaml"  # another name: scenes are cached per path
    none.write_text(
        source.replace("support: table}", "support: table, searchable: false}").replace(
            "yaw: 1.0}", "yaw: 1.0, searchable: false}"
        )
    )
    with pytest.raises(BenchmarkError, match="every placement of 'cup' is marked"):
        scene_placements(str(none), "cup")
