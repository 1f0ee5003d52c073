"""``slim-fg serve``: the search service (HTTP + JSON) with its live belief page.

::

    slim-fg serve [--host HOST] [--port PORT] [--token TOKEN] [--data-dir DIR]
                  [--simulate SCENE] [--idle-timeout S] [--max-sessions N]

    slim-fg serve --simulate apartment     # a bundled scene by name, or a scene file

Binds 127.0.0.1:8765 by default. A non-loopback ``--host`` needs a token (``--token`` or the
environment variable ``SLIM_FG_TOKEN``). Exit status 0 when stopped (Ctrl-C, SIGTERM), 2 on bad
input (a non-loopback host without a token, a missing --simulate scene or --data-dir, a port
that cannot be bound).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765


def register(subparsers: Any) -> None:
    """Add ``serve`` to the top-level parser."""
    parser = subparsers.add_parser(
        "serve",
        help="run the search service a robot can call, with a live belief page",
        description="Serve SearchAgent sessions over HTTP + JSON: POST /sessions, POST "
        "/sessions/ID/observations, GET /sessions/ID/next_view, GET /sessions/ID/belief, "
        "DELETE /sessions/ID, GET /health; the live page is /sessions/ID/view, the open "
        "sessions are listed at / and the OpenAPI schema is /openapi.json (docs/service.md).",
        epilog="exit status: 0 when stopped (Ctrl-C or SIGTERM end a service normally, where "
        "other commands exit 130); 2 on bad input (a non-loopback --host without a token, a "
        "missing --simulate scene or --data-dir, a port that cannot be bound); 3 internal error "
        "(one line; the traceback with slim-fg -v).",
    )
    parser.add_argument(
        "--host", default=DEFAULT_HOST,
        help=f"address to bind (default {DEFAULT_HOST}; any other needs a token)",
    )
    parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT,
        help=f"TCP port (default {DEFAULT_PORT}; 0 picks a free one and prints it)",
    )
    parser.add_argument(
        "--token", default=None,
        help="shared secret every request must carry (default: $SLIM_FG_TOKEN, which other "
        "users cannot read from the process list; required for a non-loopback --host)",
    )
    parser.add_argument(
        "--data-dir", default=None, metavar="DIR",
        help="extra folder of scenes (DIR/maps/NAME.yaml) and knowledge bases "
        "(DIR/kb/NAME.json), searched before the bundled ones",
    )
    parser.add_argument(
        "--simulate", default=None, metavar="SCENE",
        help="scene (a file, or a name: slim-fg scene list) whose simulated detector serves "
        "sessions created with simulate=true",
    )
    parser.add_argument(
        "--idle-timeout", type=float, default=900.0, metavar="S",
        help="delete a session unused this long [s] (default 900)",
    )
    parser.add_argument(
        "--max-sessions", type=int, default=64, metavar="N", help="sessions open at once (default 64)"
    )
    parser.add_argument(
        "--max-body-bytes", type=int, default=16 * 2**20, metavar="B",
        help="largest request body [bytes] (default 16 MiB)",
    )
    parser.add_argument(
        "--max-map-pixels", type=int, default=4_000_000, metavar="P",
        help="largest uploaded map [pixels, or 5 cm floor cells] (default 4000000)",
    )
    parser.set_defaults(func=_cmd_serve)


def _cmd_serve(args: argparse.Namespace) -> int:
    import logging
    import signal
    import socket
    import sys
    from pathlib import Path

    import uvicorn

    from slim_fg.errors import SlimError
    from slim_fg.service.app import create_app
    from slim_fg.service.config import TOKEN_ENV, ServiceConfig

    if not 0 <= args.port <= 65535:
        raise SlimError(f"--port must be in 0..65535, got {args.port}")
    from slim_fg.scene.catalog import resolve_scene

    token = args.token if args.token is not None else os.environ.get(TOKEN_ENV) or None
    simulate = resolve_scene(args.simulate) if args.simulate is not None else None
    config = ServiceConfig(
        host=args.host,
        token=token,
        data_dir=Path(args.data_dir) if args.data_dir is not None else None,
        simulate=simulate,
        idle_timeout_s=args.idle_timeout,
        max_sessions=args.max_sessions,
        max_body_bytes=args.max_body_bytes,
        max_map_pixels=args.max_map_pixels,
    )
    if config.simulate is not None:  # a bad scene is bad input (exit 2), found before binding
        from slim_fg.search.trial import load_world

        load_world(config.simulate)
    family = socket.AF_INET6 if ":" in args.host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((args.host, args.port))
    except OSError as exc:
        sock.close()
        raise SlimError(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}") from None
    port = sock.getsockname()[1]
    host = f"[{args.host}]" if family == socket.AF_INET6 else args.host
    verbose = logging.getLogger().isEnabledFor(logging.INFO)
    server = uvicorn.Server(
        uvicorn.Config(
            create_app(config),
            log_level="info" if verbose else "warning",
            access_log=verbose,
            timeout_graceful_shutdown=2,
            lifespan="on",
        )
    )
    print(
        f"slim-fg serve: http://{host}:{port} (simulating {args.simulate})"
        if args.simulate
        else f"slim-fg serve: http://{host}:{port}",
        flush=True,
    )
    # uvicorn shuts down on SIGINT / SIGTERM, then raises the signal again for the handler
    # that was there before: a stop is a clean exit (status 0), not an interruption.
    previous = signal.signal(signal.SIGTERM, lambda *_: None)
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        sock.close()
    sys.stdout.flush()
    return 0
