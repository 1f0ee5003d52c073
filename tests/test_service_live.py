"""The service on a real loopback socket: server-sent events, concurrent sessions, the CLI
and the example client, end to end."""

from __future__ import annotations

import json
import os
import py_compile
import signal
import subprocess
import sys
import threading

import httpx
from service_helpers import ROOT, SCENE, live_server, simulated_app, start_serve

from slim_fg.search.episode import run_episode
from slim_fg.service import Client, drive_simulated_episode

EXAMPLES = ROOT / "examples"


def _events(response: httpx.Response):
    """Parsed server-sent events ``(event, data)`` of a streaming response."""
    event = None
    for line in response.iter_lines():
        if line.startswith("event: "):
            event = line[len("event: "):]
        elif line.startswith("data: "):
            yield event, json.loads(line[len("data: "):])


def test_events_stream_after_every_change_and_on_close():
    with live_server(simulated_app()) as url, Client(url) as client:
        session = client.create_session("cup", simulate=True, seed=3)
        with httpx.Client(base_url=url, timeout=30) as http, \
                http.stream("GET", f"/sessions/{session.id}/events") as response:
            assert response.headers["content-type"].startswith("text/event-stream")
            events = _events(response)
            assert next(events) == ("state", {"version": 0})
            client.observe(session.id, session.start_camera_pose)
            assert next(events) == ("state", {"version": 1})
            start = session.start_pose
            client.next_view(session.id, start.x, start.y, start.yaw)
            assert next(events) == ("state", {"version": 2})
            client.delete_session(session.id)
            assert next(events) == ("closed", {})


def test_concurrent_sessions_each_give_their_own_episode():
    """Three episodes at once over HTTP: each equals its in-process run (nothing mixed)."""
    seeds = (1, 3, 4)
    expected = {s: run_episode(str(SCENE), "cup", "ihs-unknown", s, 0, oracle=False) for s in seeds}
    got: dict[int, object] = {}
    errors: list[BaseException] = []
    with live_server(simulated_app()) as url:
        def drive(seed: int) -> None:
            try:
                with Client(url) as client:
                    session = client.create_session("cup", simulate=True, seed=seed)
                    got[seed] = drive_simulated_episode(client, session)
            except BaseException as exc:  # reported below
                errors.append(exc)

        threads = [threading.Thread(target=drive, args=(s,)) for s in seeds]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=300)
    assert not errors, errors
    for seed in seeds:
        result, reference = got[seed], expected[seed]
        assert result.view_poses == reference["view_poses"], seed  # type: ignore[attr-defined]
        assert result.search_time_s == reference["search_time_s"], seed  # type: ignore[attr-defined]
        assert result.success == reference["success"], seed  # type: ignore[attr-defined]


def test_serve_cli_with_the_example_client_finds_the_coffee_machine():
    """The issue's "done when": ``slim-fg serve --simulate maps/apartment.yaml`` and the example
    client find the coffee machine over HTTP, as ``slim-fg search`` does with that seed."""
    process, url = start_serve("--simulate", "apartment")  # the README's line: a scene name
    try:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        drive = subprocess.run(
            [sys.executable, str(EXAMPLES / "drive_simulated_robot.py"), "--url", url,
             "--target", "coffee_machine", "--seed", "1", "--keep"],
            capture_output=True, text=True, timeout=300, env=env,
        )
        assert drive.returncode == 0, drive.stdout + drive.stderr
        assert "FOUND" in drive.stdout and "/view" in drive.stdout
        page = drive.stdout.split("watch it: ", 1)[1].split()[0]
        assert httpx.get(page, timeout=30).status_code == 200  # the page outlives the search
        assert drive.stdout.rstrip().endswith("(until the server's idle timeout)")
        drive_out = drive.stdout.rstrip().rsplit("\n", 1)[0] + "\n"  # without that last line
        search = subprocess.run(
            [sys.executable, "-m", "slim_fg.cli.main", "search", "--target", "coffee_machine",
             "--seed", "1"],
            capture_output=True, text=True, timeout=300, env=env,
        )
        assert search.returncode == 0
        tail = search.stdout[search.stdout.index("views:"):]  # views, search time, path length
        assert drive_out.endswith(tail.split("wrote")[0]), (drive.stdout, search.stdout)
        bad = subprocess.run(
            [sys.executable, str(EXAMPLES / "drive_simulated_robot.py"), "--url", url,
             "--target", "sofa"],
            capture_output=True, text=True, timeout=120, env=env,
        )
        assert bad.returncode == 2 and "no target of class 'sofa'" in bad.stderr
        port = url.rsplit(":", 1)[1]
        taken = subprocess.run(
            [sys.executable, "-m", "slim_fg.cli.main", "serve", "--port", port],
            capture_output=True, text=True, timeout=60, env=env,
        )
        assert taken.returncode == 2 and "cannot listen" in taken.stderr
    finally:
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 0


def test_serve_stops_cleanly_on_sigterm():
    process, _ = start_serve()
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=30) == 0


def test_example_client_exits_2_without_a_service():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "drive_simulated_robot.py"), "--url",
         "http://127.0.0.1:9", "--target", "cup"],
        capture_output=True, text=True, timeout=60, env=env,
    )
    assert result.returncode == 2 and "cannot reach" in result.stderr


def test_ros2_example_compiles_and_serve_help_states_exit_codes(capsys):
    py_compile.compile(str(EXAMPLES / "ros2_node.py"), doraise=True)
    from slim_fg.cli.main import main

    assert main(["serve", "--help"]) == 0
    printed = " ".join(capsys.readouterr().out.split())
    for option in ("--host", "--port", "--token", "--data-dir", "--simulate"):
        assert option in printed
    assert "exit status: 0 when stopped" in printed and "2 on bad input" in printed
