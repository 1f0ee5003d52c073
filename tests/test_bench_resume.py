"""A sweep folder never mixes configurations: what differs is refused, the same resumes."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from bench_helpers import FAKE, placeholder_scene

from slim_fg.benchmark import BenchmarkConfig, BenchmarkError, run_benchmark
from slim_fg.benchmark.identity import SweepIdentity, differences, sweep_identity
from slim_fg.benchmark.synthetic import synthetic_episode, two_placements
from slim_fg.cli.main import main
from slim_fg.paths import default_kb_path

REPO = Path(__file__).resolve().parent.parent



@pytest.fixture
def scene_file(tmp_path: Path) -> str:
    return placeholder_scene(tmp_path)


def args(scene: str, out: Path, *extra: str, trials: str = "2") -> list[str]:
    return [
        "bench", "--scene", scene, "--targets", "cup", "--methods", "uds,ihs-unknown",
        "--trials", trials, "--jobs", "1", "--out", str(out), *FAKE, *extra,
    ]  # fmt: skip


def snapshot(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".lock"}


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (("--seed", "123"), "seed 0 -> 123"),
        (("--variant", "noisy"), "variant 'default' -> 'noisy'"),
        (("--kb", str(REPO / "knowledge" / "kb" / "captions.json")), "kb_sha256"),
    ],
)
def test_a_rerun_with_another_configuration_is_refused(
    scene_file, tmp_path, capsys, change, named
):
    out = tmp_path / "run"
    assert main(args(scene_file, out)) == 0
    with open(out / "episodes.jsonl", "ab") as handle:  # a write cut short: left as it is
        handle.write(b'{"key": "tiny__cup__uds__t0')
    before = snapshot(out)
    capsys.readouterr()
    assert main(args(scene_file, out, *change)) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert "holds 4 episodes of another configuration" in err and named in err
    assert "new --out folder" in err and "--force-new" in err
    assert snapshot(out) == before  # nothing rewritten, config.json included


def test_a_changed_scene_file_is_refused_a_new_scene_joins(scene_file, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(args(scene_file, out)) == 0
    other = tmp_path / "other.yaml"
    other.write_text("# a second placeholder scene\n")
    assert main(args(scene_file, out, "--scene", str(other))) == 0  # adds a scene
    assert "(4 run now, 4 already done)" in capsys.readouterr().out
    Path(scene_file).write_text("# edited\n")
    assert main(args(scene_file, out)) == 2
    assert "scene 'tiny' sha256" in capsys.readouterr().err


def test_same_configuration_resumes_and_extends(scene_file, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(args(scene_file, out)) == 0
    # trials, targets, methods, jobs do not change an episode: the folder is reused
    assert main(args(scene_file, out, trials="3")) == 0
    assert "(2 run now, 4 already done)" in capsys.readouterr().out
    # the same KB bytes at another path are the same configuration
    kb = tmp_path / "copy.json"
    shutil.copy(default_kb_path(), kb)
    assert main(args(scene_file, out, "--kb", str(kb), trials="3")) == 0
    assert "(0 run now, 6 already done)" in capsys.readouterr().out
    config = json.loads((out / "config.json").read_text())
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert {r["config_hash"] for r in records} == {config["config_hash"]}
    assert {r["scene_sha256"] for r in records} == {config["scene_files"]["tiny"]["sha256"]}
    assert config["seed"] == 0 and config["identity"]["seed"] == 0


def test_force_new_archives_the_old_sweep_and_starts_afresh(scene_file, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(args(scene_file, out)) == 0
    (out / "notes.txt").write_text("mine\n")
    old = snapshot(out)
    capsys.readouterr()
    assert main(args(scene_file, out, "--seed", "7", "--force-new")) == 0
    printed = capsys.readouterr().out
    assert "moved the previous sweep to" in printed and "(4 run now, 0 already done)" in printed
    (archive,) = (out / "archive").iterdir()
    config_hash = json.loads(old["config.json"])["config_hash"]
    assert archive.name.endswith(config_hash)
    for name, data in old.items():  # every old file kept, byte for byte
        assert (out / name if name == "notes.txt" else archive / name).read_bytes() == data
    assert (archive / "trajectories").is_dir()
    assert json.loads((out / "config.json").read_text())["seed"] == 7


def test_a_folder_without_a_configuration_hash_is_refused(scene_file, tmp_path, capsys):
    out = tmp_path / "old"
    assert main(args(scene_file, out)) == 0
    lines = (out / "episodes.jsonl").read_text().splitlines()
    legacy = [json.dumps({k: v for k, v in json.loads(x).items() if k != "config_hash"}) for x in lines]
    (out / "episodes.jsonl").write_text("\n".join(legacy) + "\n")
    assert main(args(scene_file, out)) == 2  # records without hashes: cannot be checked
    assert "carry another configuration hash" in capsys.readouterr().err
    (out / "config.json").write_text(json.dumps({"seed": 0, "trials": 2}))  # an old config.json
    assert main(args(scene_file, out)) == 2
    err = capsys.readouterr().err
    assert "recorded without a configuration hash" in err and "--force-new" in err
    assert main(args(scene_file, out, "--force-new")) == 0
    assert (out / "archive").is_dir()
    assert main(args(scene_file, out)) == 0  # and now it resumes


def test_identity_ignores_the_plan_and_names_what_differs(scene_file, tmp_path):
    base = BenchmarkConfig(scenes=(scene_file,), targets=("cup",), methods="uds", trials=2)
    wider = BenchmarkConfig(
        scenes=(scene_file,), targets=("cup", "laptop"), methods="all", trials=9, jobs=3
    )
    a, b = sweep_identity(base), sweep_identity(wider)
    assert a.config_hash == b.config_hash and differences(a, b) == []
    c = sweep_identity(BenchmarkConfig(scenes=(scene_file,), seed=4, variant="paper"))
    found = differences(a, c)
    assert found[0] == "variant 'default' -> 'paper'" and "seed 0 -> 4" in found
    assert found[-1].startswith("and ") and len(found) == 7  # long lists are cut
    stored = SweepIdentity.from_json(json.loads(json.dumps(a.to_json())))
    assert stored is not None and stored.config_hash == a.config_hash
    assert SweepIdentity.from_json({"seed": 0}) is None


def test_the_hash_is_the_same_in_every_process_and_differs_for_every_variant(scene_file):
    from slim_fg.search.variants import ABLATIONS

    hashes = {
        v: sweep_identity(BenchmarkConfig(scenes=(scene_file,), variant=v)).config_hash
        for v in ABLATIONS
    }
    assert len(set(hashes.values())) == len(hashes)  # every variant changes some setting
    code = (
        "import sys; from slim_fg.benchmark import BenchmarkConfig; "
        "from slim_fg.benchmark.identity import sweep_identity; "
        "print(sweep_identity(BenchmarkConfig(scenes=(sys.argv[1],), variant='paper')).config_hash)"
    )
    other = subprocess.run(
        [sys.executable, "-c", code, scene_file],
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        check=True,
    )
    assert other.stdout.strip() == hashes["paper"]  # no addresses or salted hashes inside


def test_a_tampered_record_is_refused(scene_file, tmp_path):
    config = BenchmarkConfig(scenes=(scene_file,), targets=("cup",), methods="uds", trials=2)
    out = tmp_path / "run"
    run_benchmark(config, out, episode_fn=synthetic_episode, n_placements=two_placements)
    lines = (out / "episodes.jsonl").read_text().splitlines()
    record = json.loads(lines[0])
    record["config_hash"] = "0" * 16
    (out / "episodes.jsonl").write_text("\n".join([json.dumps(record), *lines[1:]]) + "\n")
    with pytest.raises(BenchmarkError, match=r"1 of 2 episodes .* carry another configuration"):
        run_benchmark(config, out, episode_fn=synthetic_episode, n_placements=two_placements)


STOPS_AFTER_THREE = textwrap.dedent(
    """
    import os, sys
    from slim_fg.benchmark.synthetic import synthetic_episode
    from slim_fg.cli.main import main

    calls = 0

    def stops_after_three(*args):
        global calls
        calls += 1
        if calls == 4:
            os._exit(9)  # the sweep dies mid-run, as with kill -9
        return synthetic_episode(*args)

    sys.modules["stopper"] = sys.modules["__main__"]
    sys.exit(main(sys.argv[1:]))
    """
)


def test_an_interrupted_sweep_resumed_gives_the_table_of_a_straight_run(scene_file, tmp_path):
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    assert main(args(scene_file, straight, trials="3")) == 0
    killed = args(scene_file, resumed, trials="3")
    killed[killed.index("slim_fg.benchmark.synthetic:synthetic_episode")] = (
        "stopper:stops_after_three"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-c", STOPS_AFTER_THREE, *killed], env=env, capture_output=True, timeout=120
    )
    assert proc.returncode == 9, proc.stderr.decode()
    assert len((resumed / "episodes.jsonl").read_text().splitlines()) == 3
    assert main(args(scene_file, resumed, trials="3")) == 0
    for name in ("table.md", "table.csv"):
        assert (resumed / name).read_bytes() == (straight / name).read_bytes(), name


def test_compare_runs_reads_old_and_new_folders_and_refuses_mixed_ones(scene_file, tmp_path):
    new, old, mixed = tmp_path / "new", tmp_path / "old", tmp_path / "mixed"
    assert main(args(scene_file, new)) == 0
    lines = (new / "episodes.jsonl").read_text().splitlines()
    records = [json.loads(line) for line in lines]
    for folder, changed in (
        (old, [{k: v for k, v in r.items() if k != "config_hash"} for r in records]),
        (mixed, [records[0], *({**r, "config_hash": "f" * 16} for r in records[1:])]),
    ):
        folder.mkdir()
        (folder / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in changed))

    def compare(*runs: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, str(REPO / "tools" / "compare_runs.py"), *runs],
            env={**os.environ, "PYTHONPATH": str(REPO)},
            capture_output=True,
            text=True,
            timeout=60,
        )

    both = compare(f"new={new}", f"old={old}")
    assert both.returncode == 0, both.stderr
    assert "| new | uds |" in both.stdout and "| old | uds |" in both.stdout
    refused = compare(f"mixed={mixed}")
    assert refused.returncode == 2 and "records of 2 configurations" in refused.stderr
