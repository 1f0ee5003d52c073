"""The exit-status contract of ``slim-fg`` (slim_fg/cli/main.py) and the checks before work."""

from __future__ import annotations

import argparse
import gzip
import re
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli import main as cli_main
from slim_fg.cli.main import EXIT_CODES, build_parser, main

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).parent / "data"
SCENE = str(DATA / "search" / "two_rooms.yaml")


def _parsers() -> list[tuple[str, argparse.ArgumentParser]]:
    out = []

    def walk(name: str, parser: argparse.ArgumentParser) -> None:
        out.append((name, parser))
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub_name, sub in action.choices.items():
                    walk(f"{name} {sub_name}", sub)

    walk("slim-fg", build_parser())
    return out


@pytest.mark.parametrize(("name", "parser"), _parsers(), ids=[n for n, _p in _parsers()])
def test_every_command_and_option_has_help_an_example_and_the_exit_codes(name, parser):
    text = parser.format_help()
    assert "exit status:" in text and "130" in text, name
    if name == "slim-fg":  # the whole table here, once
        assert EXIT_CODES.splitlines()[1].strip() in text
    else:  # an example that names the command; the table only in slim-fg --help
        assert EXIT_CODES.splitlines()[1].strip() not in text, name
        example = text.split("example:\n", 1)[1].splitlines()[0].strip()
        assert example.startswith(name), (name, example)
    assert parser.description or name == "slim-fg", f"{name}: no description"
    for action in parser._actions:
        if action.help == argparse.SUPPRESS:
            continue
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                assert choice.help, f"{name} {choice.dest}: no help"
            continue
        assert action.help, f"{name} {action.option_strings or action.dest}: no help"


def test_usage_errors_are_one_line_exit_2(capsys):
    for argv, needle in [
        (["search", "--seed", "-1"], "--seed: must be >= 0"),
        (["scene", "render", SCENE, "--out", "x.png", "--dpi", "0"], "--dpi: must be >= 10"),
        (["scene", "render", SCENE, "--out", "x.png", "--dpi", "100000"], "must be <= 1200"),
        (["fg", "solve", "g.fg", "--out", "m.json", "--damping", "nan"], "finite"),
        (["kb", "show", "--limit", "0"], "--limit: must be >= 1"),
        (["search", "--max-time", "inf"], "--max-time: must be a finite number"),
        (["nonsense"], "invalid choice"),
    ]:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and needle in err, (argv, err)


def _fake_command(monkeypatch, exc: BaseException) -> None:
    def boom(args: argparse.Namespace) -> int:
        raise exc

    original = cli_main.build_parser

    def patched() -> argparse.ArgumentParser:
        parser = original()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                action.choices["kb"]._actions[-1].choices["show"].set_defaults(func=boom)
        return parser

    monkeypatch.setattr(cli_main, "build_parser", patched)


def test_internal_error_is_exit_3_one_line_traceback_only_with_v(monkeypatch, capsys):
    _fake_command(monkeypatch, RuntimeError("a bug"))
    assert main(["kb", "show"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: RuntimeError: a bug" in err
    assert "please report" in err and "-v" in err and "Traceback" not in err
    assert main(["-v", "kb", "show"]) == 3
    assert "Traceback (most recent call last)" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("exc", "status", "needle"),
    [
        (BrokenPipeError(32, "Broken pipe"), 141, ""),
        (KeyboardInterrupt(), 130, "interrupted"),
        (IsADirectoryError(21, "Is a directory", "some/dir"), 2, "some/dir: Is a directory"),
        (OSError(28, "No space left on device", "/dev/full"), 2, "/dev/full: No space left"),
        (UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte"), 2, "cannot read"),
        (MemoryError(), 3, "out of memory"),
    ],
)
def test_exceptions_map_to_the_contract(monkeypatch, capsys, exc, status, needle):
    _fake_command(monkeypatch, exc)
    assert main(["kb", "show"]) == status
    err = capsys.readouterr().err
    assert err.count("\n") == (1 if needle else 0) and needle in err


def test_exit_codes_are_in_the_readme():
    readme = (ROOT / "README.md").read_text()
    for code in re.findall(r"^  (\d+) ", EXIT_CODES, re.M):
        assert f"| {code} |" in readme


def test_json_outputs_forbid_nan():
    for path in [*(ROOT / "slim_fg" / "cli").glob("*.py"), ROOT / "slim_fg/knowledge_base/store.py"]:
        if path.name == "bench.py":
            continue
        for call in re.findall(r"json\.dumps?\((.*)", path.read_text()):
            if "payload" in call or "item" in call or "value" in call or "result" in call \
                    or "doc" in call or "data" in call:
                assert "allow_nan=False" in call, f"{path.name}: json.dump without allow_nan=False"


# --------------------------------------------------------------- evidence and size guards
CONTRADICTION = "3\n\n1\n0\n2\n2\n0 1\n1 0\n\n1\n0\n2\n1\n1 1\n\n1\n1\n2\n2\n0 0.4\n1 0.6\n"


@pytest.mark.parametrize("method", ["bp", "exact"])
def test_contradicting_factors_are_an_error_naming_them(tmp_path, capsys, method):
    graph = tmp_path / "contra.fg"
    graph.write_text(CONTRADICTION)
    out = tmp_path / "m.json"
    assert main(["fg", "solve", str(graph), "--method", method, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "partition function 0" in err and "factor 0 over [0], factor 1 over [0]" in err
    assert not out.exists()


def test_contradiction_through_a_pairwise_factor(tmp_path):
    from slim_fg.errors import InconsistentEvidenceError
    from slim_fg.relation_graph.compiled import CompiledFactorGraph
    from slim_fg.relation_graph.loopy_bp import run_loopy_bp

    equal = np.eye(2)  # a == b, a = 0, b = 1
    graph = CompiledFactorGraph.from_arrays(
        ["a", "b"], [2, 2], [[0, 1], [0], [1]], [equal, np.array([1.0, 0.0]), np.array([0.0, 1.0])]
    )
    with pytest.raises(InconsistentEvidenceError, match="no state with positive weight"):
        run_loopy_bp(graph)


def test_exact_inference_refuses_large_graphs_at_once(tmp_path, capsys):
    import time

    out = tmp_path / "m.json"
    t0 = time.perf_counter()
    code = main(["fg", "solve", str(DATA / "bp" / "slim_N8.fg.gz"), "--method", "exact",
                 "--out", str(out)])
    assert code == 2 and time.perf_counter() - t0 < 5.0
    err = capsys.readouterr().err
    assert "above the limit of 1e+08" in err and "--method bp" in err and not out.exists()


def test_long_corpus_lines_fail_or_are_skipped_and_reported(tmp_path, capsys):
    corpus = tmp_path / "c.txt.gz"
    with gzip.open(corpus, "wt") as handle:
        handle.write("a cup on a table\n" + "a cup on the table " * 20_000 + "\na mug in a kitchen\n")
    out = tmp_path / "kb.json"
    assert main(["kb", "build", str(corpus), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "c.txt.gz:2: line longer than the limit of 100000 bytes" in err and not out.exists()
    assert main(["kb", "build", str(corpus), "--skip-bad-lines", "--out", str(out)]) == 0
    assert "skipped 1 malformed line(s)" in capsys.readouterr().err and out.exists()


# --------------------------------------------------------------- nothing half-written
def test_demo_with_a_bad_method_leaves_nothing(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--method", "magic", "--out", str(out)]) == 2
    assert "unknown method 'magic'" in capsys.readouterr().err
    assert not out.exists()


def test_search_outputs_are_all_or_nothing(tmp_path, capsys):
    js = tmp_path / "e.json"
    code = main(["search", "--scene", SCENE, "--max-time", "20", "--json", str(js),
                 "--gif", "/dev/full"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "/dev/full" in err
    assert list(tmp_path.iterdir()) == []  # the JSON was written first, then rolled back


# --------------------------------------------------------------- the API
@pytest.fixture(scope="module")
def robot_world():
    from slim_fg.scene import Box, Room, SceneObject
    from slim_fg.search import SearchWorld

    rooms = [Room("kitchen", "kitchen", np.array([[0, 0], [4, 0], [4, 3], [0, 3]]))]
    table = SceneObject("table", "table", Box(center=np.array([2.0, 1.5, 0.375]),
                                              size=np.array([1.2, 0.8, 0.75])))
    return SearchWorld.from_occupancy_map(str(ROOT / "maps/ros/sample_map.yaml"), rooms, [table])


def test_automatic_start_pose_avoids_the_landmarks(robot_world):
    x, y, _yaw = robot_world.scene.start_pose
    radius = robot_world.scene.robot.radius_m
    assert not (abs(x - 2.0) < 0.6 + radius and abs(y - 1.5) < 0.4 + radius)
    assert 0 + radius <= x <= 4 - radius and 0 + radius <= y <= 3 - radius


def test_agent_api_rejects_what_cannot_work(robot_world):
    from slim_fg.errors import SearchError
    from slim_fg.search import SearchAgent

    with pytest.raises(SearchError, match=r"'table'.*is also a landmark of this map"):
        SearchAgent.create(robot_world, "table", method="uds")
    agent = SearchAgent.create(robot_world, "cup", method="uds", seed=0)
    sheared = np.eye(4)
    sheared[0, 1] = 0.3
    with pytest.raises(SearchError, match="not a rigid transform"):
        robot_world.observation(sheared)
    scaled = np.diag([2.0, 2.0, 2.0, 1.0])
    with pytest.raises(SearchError, match="not a rigid transform"):
        robot_world.observation(scaled)
    with pytest.raises(SearchError, match="outside the map"):
        agent.plan(np.array([50.0, 0.5, 0.0]))
    with pytest.raises(SearchError, match="finite"):
        agent.plan(np.array([np.nan, 0.5]))


def test_non_finite_numbers_become_null_in_json_outputs():
    import json

    from slim_fg.io_utils import finite_or_null

    data = {"oracle_path_length_m": float("inf"), "x": [1.0, float("nan"), np.float64(-np.inf)],
            "n": 3, "s": "inf"}
    assert json.loads(json.dumps(finite_or_null(data), allow_nan=False)) == {
        "oracle_path_length_m": None, "x": [1.0, None, None], "n": 3, "s": "inf"}


def test_closed_stdout_ends_quietly_with_141():
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "slim_fg.cli.main", "kb", "show", "--limit", "5000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=ROOT,
    )
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.readline().startswith(b"knowledge base")
    proc.stdout.close()  # `| head -1`
    assert proc.wait(timeout=60) == 141
    assert proc.stderr.read() == b""


@pytest.mark.parametrize(("value", "quoted"), [("nan", "a NaN entry (nan)"),
                                               ("inf", "an infinite entry (inf)"),
                                               ("-0.5", "a negative entry (-0.5)")])
def test_fg_messages_quote_the_bad_value(tmp_path, capsys, value, quoted):
    text = (DATA / "bp" / "slim_N5.fg").read_text()
    graph = tmp_path / "bad.fg"
    graph.write_text(re.sub(r"^0 0\.2195124698718326$", f"0 {value}", text, count=1, flags=re.M))
    assert main(["fg", "solve", str(graph), "--out", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err
    assert quoted in err and "factor 0 over ['0']" in err, err


@pytest.mark.parametrize("command", sorted(cli_main.EXAMPLES))
def test_every_help_example_parses(command):
    for line in cli_main.EXAMPLES[command]:
        argv = line.split()
        assert argv[0] == "slim-fg" and " ".join(argv[1:]).startswith(command)
        build_parser().parse_args(argv[1:])  # a usage error would exit 2
