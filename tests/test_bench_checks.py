"""``slim-fg bench`` checks every input and the output folder before the first episode."""

from __future__ import annotations

import socket
import time
from pathlib import Path

import pytest
from bench_helpers import FAKE, placeholder_scene

from slim_fg.benchmark import BenchmarkConfig, run_benchmark
from slim_fg.benchmark.synthetic import two_placements
from slim_fg.cli.main import main

CALLS: list[str] = []


def counting_episode(*args, **kwargs):
    """An episode that only counts its calls (none may happen when a check fails)."""
    CALLS.append(args[0])
    raise AssertionError("an episode ran")


@pytest.fixture
def scene_file(tmp_path: Path) -> str:
    return placeholder_scene(tmp_path)


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("slim-fg bench: error:"), captured.err
    assert "Traceback" not in captured.err
    return lines[0]


def fake_args(scene: str, out: Path, *extra: str) -> list[str]:
    return [
        "bench", "--scene", scene, "--targets", "cup", "--methods", "uds", "--trials", "1",
        "--jobs", "1", "--out", str(out), *FAKE, *extra,
    ]  # fmt: skip


def real_args(out: Path, *extra: str) -> list[str]:
    """The real episode on the bundled apartment (no episode may run: each check fails)."""
    return [
        "bench", "--targets", "cup", "--methods", "uds", "--trials", "1", "--jobs", "1",
        "--out", str(out), *extra,
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b'{"not": "a kb"}', "not a slim-fg knowledge base"),
        (b"\x00\x01garbage", "garbage.json"),
        (b"", "garbage.json"),
    ],
)
def test_a_bad_kb_fails_before_any_episode(tmp_path, capsys, content, message):
    kb = tmp_path / "garbage.json"
    kb.write_bytes(content)
    out = tmp_path / "out"
    assert main(real_args(out, "--kb", str(kb))) == 2
    assert message in one_line_error(capsys)
    assert not out.exists()


def test_a_kb_that_is_a_folder_or_missing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(real_args(out, "--kb", str(tmp_path))) == 2
    assert "is not a file" in one_line_error(capsys)
    assert main(real_args(out, "--kb", str(tmp_path / "none.json"))) == 2
    assert "not found" in one_line_error(capsys)
    assert not out.exists()


def test_a_bad_scene_fails_before_any_episode(tmp_path, capsys):
    scene = tmp_path / "broken.yaml"
    scene.write_text("rooms: [unclosed\n")
    out = tmp_path / "out"
    assert main(real_args(out, "--scene", str(scene))) == 2
    assert "broken.yaml" in one_line_error(capsys)
    assert not out.exists()


def test_unknown_variant_and_target_fail_before_any_episode(scene_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(fake_args(scene_file, out, "--variant", "noisy,loud")) == 2
    assert "unknown variant 'loud'" in one_line_error(capsys)
    assert main(real_args(out, "--targets", "cup,kitchen")) == 2
    assert "room class" in one_line_error(capsys)
    assert not out.exists()


def test_the_output_folder_is_checked_first(scene_file, tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    assert main(fake_args(scene_file, a_file)) == 2
    assert "exists and is not a folder" in one_line_error(capsys)
    assert main(fake_args(scene_file, a_file / "sub" / "out")) == 2
    assert "cannot create it" in one_line_error(capsys)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "episodes.jsonl").mkdir()
    assert main(fake_args(scene_file, tmp_path / "out")) == 2
    assert "is not a file" in one_line_error(capsys)
    assert a_file.read_text() == "x"


def test_api_checks_run_before_any_episode(scene_file, tmp_path):
    CALLS.clear()
    config = BenchmarkConfig(
        scenes=(scene_file,), targets=("cup",), methods="uds", trials=1, kb_path=scene_file
    )
    with pytest.raises(Exception, match=r"tiny\.yaml"):
        run_benchmark(
            config, tmp_path / "out", episode_fn=counting_episode, n_placements=two_placements
        )
    assert CALLS == [] and not (tmp_path / "out").exists()


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_an_unreachable_dask_scheduler_fails_fast(scene_file, tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "out"
    started = time.perf_counter()
    address = f"tcp://127.0.0.1:{free_port()}"
    assert main(fake_args(scene_file, out, "--executor", "dask", "--scheduler", address)) == 2
    assert time.perf_counter() - started < 5.0
    assert f"cannot reach the Dask scheduler at {address}" in one_line_error(capsys)
    assert main(fake_args(scene_file, out, "--executor", "dask", "--scheduler", "tcp://host")) == 2
    assert "expected tcp://HOST:PORT" in one_line_error(capsys)
    assert not out.exists()


def test_a_port_that_accepts_but_never_answers_fails_within_seconds(scene_file, tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        address = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        started = time.perf_counter()
        argv = fake_args(scene_file, tmp_path / "out", "--executor", "dask", "--scheduler", address)
        assert main(argv) == 2
        assert time.perf_counter() - started < 8.0  # Dask alone would wait for ever
    assert "no answer within 3 s" in one_line_error(capsys)
    assert not (tmp_path / "out").exists()



def test_an_output_folder_that_cannot_be_written(scene_file, tmp_path, capsys, monkeypatch):
    import slim_fg.benchmark.store as store

    def read_only(*args, **kwargs):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(store.tempfile, "mkstemp", read_only)  # root ignores chmod; EROFS does not
    assert main(fake_args(scene_file, tmp_path / "new" / "out")) == 2
    line = one_line_error(capsys)
    assert "cannot write there (in " in line and "Read-only file system" in line
    assert not (tmp_path / "new").exists()
