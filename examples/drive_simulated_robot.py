"""Drive a whole simulated search over HTTP, as a robot would.

Start the service with a simulated scene, then run this client against it::

    slim-fg serve --simulate apartment &
    python examples/drive_simulated_robot.py --url http://127.0.0.1:8765 --target coffee_machine --seed 1 --keep

It creates a session (``simulate: true``), then loops: post the view (the server's simulated
detector looks from the camera pose), ask for the next view pose, "drive" there, until the
target is found, the belief converges or the time (300 s of robot time) runs out. Open the
printed page URL in a browser to watch the belief while it runs (``--delay 1`` slows it down).
At the end the session is deleted, and with it the page, unless ``--keep`` leaves it open (until
the server's idle timeout, ``slim-fg serve --idle-timeout``, 900 s unused); the last line says
which. The result equals ``slim-fg search --scene SCENE --target T --seed S`` (same views, path
and time).

Exit status: 0 when the target was found, 1 when the search ended without it, 2 on an error
(the service unreachable, bad input).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", default="http://127.0.0.1:8765", help="the service's URL")
    parser.add_argument("--target", required=True, help="target class (e.g. coffee_machine)")
    parser.add_argument("--seed", type=int, default=0, help="the episode's seed (default 0)")
    parser.add_argument("--method", default="ihs-unknown", help="search method (default ihs-unknown)")
    parser.add_argument("--placement", type=int, default=0, help="target placement (default 0)")
    parser.add_argument("--token", default=os.environ.get("SLIM_FG_TOKEN"),
                        help="the service's token (default: $SLIM_FG_TOKEN)")
    parser.add_argument("--delay", type=float, default=0.0,
                        help="pause after each view [s], to watch the page (default 0)")
    parser.add_argument("--keep", action="store_true",
                        help="keep the session (and its page) open at the end; without it the "
                        "session is deleted and the page's link answers 404")
    args = parser.parse_args(argv)

    import httpx

    from slim_fg.service import Client, ServiceError, drive_simulated_episode

    def pause(name: str, seconds: float) -> None:
        if name == "observations" and args.delay > 0:
            time.sleep(args.delay)

    try:
        with Client(args.url, token=args.token) as client:
            session = client.create_session(
                args.target, simulate=True, seed=args.seed, method=args.method,
                placement=args.placement,
            )
            print(f"session {session.id}: {session.target} in {session.scene} with {session.method}")
            print(f"watch it: {client.view_url(session.id)}", flush=True)
            result = drive_simulated_episode(client, session, on_step=pause)
            if args.keep:
                after = (f"the page stays at {client.view_url(session.id)} while the session is "
                         "open (until the server's idle timeout)")
            else:
                client.delete_session(session.id)
                after = "session deleted, and its page with it (pass --keep to keep them)"
    except ServiceError as exc:
        print(f"drive_simulated_robot: error: {exc.detail}", file=sys.stderr)
        return 2
    except httpx.HTTPError as exc:
        print(f"drive_simulated_robot: cannot reach {args.url}: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # refused before sending (pydantic checks the request here)
        print(f"drive_simulated_robot: error: {exc}", file=sys.stderr)
        return 2
    outcome = "FOUND" if result.success else f"NOT FOUND ({result.termination})"
    print(f"{outcome}\n  views: {result.views}\n  search time: {result.search_time_s:.1f} s\n"
          f"  path length: {result.path_length_m:.2f} m\n{after}")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main())
