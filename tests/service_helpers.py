"""Shared pieces of the service tests (tests/test_service_*.py).

The small scene is tests/data/search/two_rooms.yaml (two rooms joined by a doorway; the cup
stands on the kitchen table or the counter): its episodes take a few views.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from slim_fg.service import ServiceConfig, create_app
from slim_fg.service.app import ServiceApp

ROOT = Path(__file__).resolve().parent.parent
SCENE = Path(__file__).parent / "data" / "search" / "two_rooms.yaml"


def data_dir(tmp_path: Path) -> Path:
    """A --data-dir holding maps/two_rooms.yaml and kb/tiny.json (the bundled captions KB)."""
    from slim_fg.paths import knowledge_dir

    (tmp_path / "maps").mkdir(parents=True)
    (tmp_path / "kb").mkdir()
    shutil.copy(SCENE, tmp_path / "maps" / "two_rooms.yaml")
    kb = knowledge_dir() / "kb"
    for suffix in (".json", ".npz"):
        if (kb / f"captions{suffix}").exists():
            shutil.copy(kb / f"captions{suffix}", tmp_path / "kb" / f"tiny{suffix}")
    return tmp_path


def simulated_app(**options: object) -> ServiceApp:
    """The service simulating two_rooms (``options`` go to :class:`ServiceConfig`)."""
    return create_app(ServiceConfig(simulate=SCENE, **options))  # type: ignore[arg-type]


def png_map(width: int, height: int) -> bytes:
    """A map_server image: free inside, a one-pixel occupied border (dark = occupied)."""
    from PIL import Image

    image = Image.new("L", (width, height), 254)
    for x in range(width):
        image.putpixel((x, 0), 0)
        image.putpixel((x, height - 1), 0)
    for y in range(height):
        image.putpixel((0, y), 0)
        image.putpixel((width - 1, y), 0)
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue()


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@contextlib.contextmanager
def live_server(app: ServiceApp) -> Iterator[str]:
    """Run ``app`` on uvicorn on a free loopback port in a thread; yield its URL."""
    import httpx
    import uvicorn

    port = free_port()
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning",
                       timeout_graceful_shutdown=1)
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            if httpx.get(f"{url}/health", timeout=2).status_code == 200:
                break
        except httpx.TransportError:
            pass
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("the test server did not start")
        time.sleep(0.05)
    try:
        yield url
    finally:
        server.should_exit = True
        thread.join(timeout=10)


def start_serve(*args: str) -> tuple[subprocess.Popen[str], str]:
    """Run ``slim-fg serve --port 0 ARGS`` in a subprocess; return it and its URL once healthy."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("SLIM_FG_TOKEN", None)
    process = subprocess.Popen(
        [sys.executable, "-m", "slim_fg.cli.main", "serve", "--port", "0", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )
    assert process.stdout is not None
    line = process.stdout.readline()
    match = re.search(r"http://[\d.]+:\d+", line)
    assert match, line + (process.stderr.read() if process.stderr else "")
    url = match.group(0)
    import httpx

    deadline = time.monotonic() + 60
    while True:
        try:
            if httpx.get(f"{url}/health", timeout=2).status_code == 200:
                return process, url
        except httpx.TransportError:
            pass
        assert process.poll() is None and time.monotonic() < deadline, "serve did not start"
        time.sleep(0.1)
