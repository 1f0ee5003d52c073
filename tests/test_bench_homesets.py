"""Sweeps over sets of homes: each home's own targets, skipped pairs, several instances of a
class, the home-set report, and reruns that extend or are refused."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from bench_helpers import listed_scene

from slim_fg.benchmark.config import BenchmarkConfig, BenchmarkError
from slim_fg.benchmark.homesets import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    home_set_of,
    parse_home_set,
)
from slim_fg.benchmark.intervals import bootstrap_interval
from slim_fg.benchmark.plan import plan_sweep, scene_target_classes, scene_time_model
from slim_fg.cli.main import main

REPO = Path(__file__).resolve().parents[1]
LISTED = [
    "--episode-fn", "slim_fg.benchmark.synthetic:synthetic_episode",
    "--placements-fn", "bench_helpers:listed_placements",
    "--targets-fn", "bench_helpers:listed_targets",
]  # fmt: skip


@pytest.fixture
def homes(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).parent))  # bench_helpers by name
    folder = tmp_path / "dev"
    folder.mkdir()
    return [
        listed_scene(folder, "a", "cup"),
        listed_scene(folder, "b", "cup, laptop"),
        listed_scene(folder, "c", "laptop"),
    ]


def bench(scenes, out, *extra, trials="2"):
    return [
        "bench", "--scene", *scenes, "--methods", "uds,ihs-unknown", "--trials", trials,
        "--jobs", "1", "--out", str(out), *LISTED, *extra,
    ]  # fmt: skip


def test_each_home_runs_its_own_targets(homes, tmp_path, capsys):
    out = tmp_path / "own"
    assert main(bench(homes, out)) == 0
    records = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    cells = sorted({(r["scene"], r["target"]) for r in records})
    assert cells == [("a", "cup"), ("b", "cup"), ("b", "laptop"), ("c", "laptop")]
    assert len(records) == 4 * 2 * 2
    assert "skipped" not in capsys.readouterr().out


def test_a_home_lacking_a_named_class_skips_the_pair(homes, tmp_path, capsys):
    out = tmp_path / "named"
    assert main(bench(homes, out, "--targets", "cup")) == 0
    printed = capsys.readouterr().out
    assert "skipped 1 (home, target) pair(s) whose home lacks the class, or any target object (c: cup)" in printed
    assert "Skipped (home, target) pairs: 1 (the home has no target of the class, or '(no target)': none at all): c: cup." in (
        out / "table.md"
    ).read_text()
    records = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    assert sorted({r["scene"] for r in records}) == ["a", "b"]
    # exit 2 only when no home has the class
    assert main(bench(homes, tmp_path / "none", "--targets", "coffee machine")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "no home of the 3 scene files has a target of class 'coffee machine'" in err
    assert not (tmp_path / "none").exists()
    assert main(bench(homes[:1], tmp_path / "one", "--targets", "laptop")) == 2
    assert "a.yaml: no target of class 'laptop'; its targets are ['cup']" in capsys.readouterr().err


def test_several_instances_of_a_class_are_one_cell_on_the_first_instance(tmp_path):
    pytest.importorskip("slim_fg.scene.scene_file")
    source = (REPO / "tests" / "data" / "scenes" / "small.yaml").read_text()
    cup = source[source.index("  - id: cup") :]
    two = source.replace(cup, (
        "  - id: cup_a\n    class: mug\n    target: true\n"
        "    placements:\n      - {position: [2.1, 1.6, 0.75], support: table}\n"
        "  - id: cup_b\n    class: mug\n    target: true\n"
        "    placements:\n      - {position: [3.0, 0.5, 0.0], yaw: 1.0}\n"
    ))  # fmt: skip
    path = tmp_path / "two_cups.yaml"
    path.write_text(two)
    assert scene_target_classes(str(path)) == ("cup",)  # one class, however many instances
    plan = plan_sweep(BenchmarkConfig(scenes=(str(path),), methods="uds", trials=4))
    assert [(s.target, s.placement) for s in plan.specs] == [("cup", 0)] * 4
    # an object with alternative placements keeps cycling through them, as before
    alt = tmp_path / "alternatives.yaml"
    alt.write_text(source)
    plan = plan_sweep(BenchmarkConfig(scenes=(str(alt),), methods="uds", trials=4))
    assert [s.placement for s in plan.specs] == [0, 1, 0, 1]
    assert scene_time_model(str(alt)) == {
        "robot_max_speed_mps": 1.0,
        "robot_observation_time_s": 10.0,
    }


def test_home_sets_by_folder_or_rule():
    assert home_set_of("homes/dev/h1.yaml") == "dev"
    assert home_set_of("homes/dev/h1.yaml", [("probe", "homes/dev/*")]) == "probe"
    assert home_set_of("homes/dev/h1.yaml", [("x", "h*.yaml")]) == "x"  # a file-name glob
    assert home_set_of("homes/dev/h1.yaml", [("x", "other/*")]) == "dev"
    assert parse_home_set("dev=homes/dev/*") == ("dev", "homes/dev/*")
    with pytest.raises(BenchmarkError, match="expected NAME=GLOB"):
        parse_home_set("dev")


def test_home_set_report_means_over_homes(homes, tmp_path, capsys):
    out = tmp_path / "sets"
    assert main(bench(homes, out, "--home-set", "pair=*/[ab].yaml")) == 0
    printed = capsys.readouterr().out
    for name in ("homesets.md", "homesets.csv", "homes.csv", "homes.png"):
        assert f"wrote {out / name}" in printed
    records = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    with open(out / "homes.csv", newline="") as handle:
        homes_rows = {(r["home"], r["method"]): r for r in csv.DictReader(handle)}
    per_home = {}
    for home in ("a", "b"):
        times = [r["search_time_s"] for r in records if r["scene"] == home and r["method"] == "uds"]
        per_home[home] = float(np.mean(times))
        assert float(homes_rows[(home, "uds")]["search_time_s"]) == pytest.approx(per_home[home])
        assert homes_rows[(home, "uds")]["home_set"] == "pair"
    assert homes_rows[("c", "uds")]["home_set"] == "dev"  # no rule matched: its folder
    with open(out / "homesets.csv", newline="") as handle:
        sets = {(r["home_set"], r["method"]): r for r in csv.DictReader(handle)}
    pair = sets[("pair", "uds")]
    assert pair["n_homes"] == "2"
    expected = bootstrap_interval(
        list(per_home.values()), bounds=(0.0, np.inf), n_resamples=BOOTSTRAP_RESAMPLES,
        seed=BOOTSTRAP_SEED,
    )  # fmt: skip
    assert float(pair["search_time_s_mean"]) == pytest.approx(np.mean(list(per_home.values())))
    assert float(pair["search_time_s_low"]) == pytest.approx(expected.low)
    assert float(pair["search_time_s_high"]) == pytest.approx(expected.high)
    assert 0.0 <= float(pair["success_rate_low"]) <= float(pair["success_rate_high"]) <= 1.0
    assert pair["time_vs_uds_mean"] == ""  # UDS against itself
    assert float(sets[("pair", "ihs-unknown")]["time_vs_uds_mean"]) > 0
    text = (out / "homesets.md").read_text()
    assert "## Home set `pair` (2 homes)" in text and "| `b` |" in text


def test_a_rerun_with_fewer_settings_is_refused_more_extends(homes, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(bench(homes[:2], out)) == 0
    before = (out / "episodes.jsonl").read_bytes()
    capsys.readouterr()
    assert main(bench(homes[:2], out, trials="1")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "holds a sweep that this run leaves part of out (trials 2 -> 1)" in err
    assert "--force-new" in err
    args = bench(homes[:2], out)
    args[args.index("uds,ihs-unknown")] = "uds"
    assert main(args) == 2
    assert "(methods - ihs-unknown)" in capsys.readouterr().err
    assert main(bench(homes[:1], out)) == 2
    assert "(scenes - b)" in capsys.readouterr().err
    assert (out / "episodes.jsonl").read_bytes() == before  # nothing written by a refusal
    assert main(bench(homes, out, trials="3")) == 0
    printed = capsys.readouterr().out
    assert f"extended the sweep in {out}: trials 2 -> 3; scenes + c" in printed
    assert "Trials per cell: 3" in (out / "table.md").read_text()
    extent = json.loads((out / "config.json").read_text())["plan_extent"]
    assert extent == {
        "trials": 3,
        "methods": ["uds", "ihs-unknown"],
        "rows": {"a": ["cup"], "b": ["cup", "laptop"], "c": ["laptop"]},
    }


def test_a_home_without_any_target_is_skipped_in_a_set_and_refused_alone(tmp_path):
    """An imported house whose every target instance failed the placement test has no target
    object: one such home in a set is a counted skip, not the end of the sweep."""
    scenes = []
    for name in ("a", "b"):
        path = tmp_path / f"{name}.yaml"
        path.write_text("# placeholder\n")
        scenes.append(str(path))
    config = BenchmarkConfig(scenes=tuple(scenes), methods=("uds",), trials=1, seed=0)
    plan = plan_sweep(
        config,
        n_placements=lambda scene, target: 1,
        targets=lambda scene: ("cup",) if scene.endswith("a.yaml") else (),
    )
    assert {spec.scene for spec in plan.specs} == {"a"}
    assert plan.skipped == (("b", "(no target)"),)
    alone = BenchmarkConfig(scenes=(scenes[1],), methods=("uds",), trials=1, seed=0)
    with pytest.raises(BenchmarkError, match="the home has no target object"):
        plan_sweep(alone, n_placements=lambda s, t: 1, targets=lambda s: ())
