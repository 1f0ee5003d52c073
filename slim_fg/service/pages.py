"""The HTML the service serves to people: the index of sessions (``GET /``), the live page
(``GET /sessions/{id}/view``) with the session's state embedded, and the favicon.

Everything a session's client chose (scene names, class names, ids) reaches the HTML escaped:
text through :func:`html.escape`, the embedded state as JSON with ``<``, ``>`` and ``&``
written as ``\\u`` escapes (so no string can close the ``<script>`` element that holds it).
"""

from __future__ import annotations

import html
import json
import time
from importlib import resources
from typing import Any
from urllib.parse import quote

from slim_fg import __version__

#: Particles per object the page draws (the heaviest; embedded and fetched alike).
PAGE_PARTICLES = 2000
#: Where the live page's template marks the embedded state.
STATE_MARK = "<!--initial-state-->"
#: The favicon: a target's red particles around a green view pose (SVG, served as is).
FAVICON_SVG = (
    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 32 32">'
    '<rect width="32" height="32" rx="6" fill="#263238"/>'
    '<circle cx="21" cy="11" r="4" fill="#d62728"/><circle cx="14" cy="8" r="2.5" fill="#d62728"/>'
    '<circle cx="25" cy="19" r="2.5" fill="#d62728"/>'
    '<path d="M5 27 L13 14 L17 24 Z" fill="#2ca02c"/></svg>'
)
_ICON_LINK = '<link rel="icon" href="/favicon.ico" type="image/svg+xml">'


def _static(name: str) -> str:
    return resources.files("slim_fg.service").joinpath(f"static/{name}").read_text("utf-8")


def script_json(value: Any) -> str:
    """JSON safe inside an HTML ``<script>`` element (no ``</script>``, no ``<!--``)."""
    text = json.dumps(value, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def view_page(state: dict[str, Any]) -> str:
    """The live page of one session with ``state`` (``map``, ``belief``, ...) embedded, so it
    draws on load, before (and without) the event stream."""
    embedded = f'<script id="initial-state" type="application/json">{script_json(state)}</script>'
    return _static("view.html").replace(STATE_MARK, embedded)


def missing_session_page(session_id: str, idle_timeout_s: float, token_query: str) -> str:
    """The page a browser gets for a session that does not exist (status 404)."""
    return _page(
        "slim-fg: no such session",
        f"<p>There is no session <code>{html.escape(session_id)}</code>: it was never created, "
        f"was deleted, or expired after {idle_timeout_s:g} s unused.</p>"
        f'<p><a href="/{token_query}">All open sessions</a></p>',
    )


def index_page(
    rows: list[dict[str, Any]],
    *,
    base_url: str,
    token_query: str,
    simulate: str | None,
    scenes: list[str] | None = None,
) -> str:
    """``GET /``: the open sessions with links to their pages; when there are none, how to
    start one. ``rows``: ``id``, ``scene``, ``target``, ``method``, ``seed``, ``simulated``,
    ``observations``, ``found``, ``started`` (epoch s), ``idle_s``; ``scenes``: the scene names
    a session may use (``GET /scenes``)."""
    base = base_url.rstrip("/")
    if simulate is not None:
        body = '{"target": "coffee machine", "simulate": true}'
        example = (
            f"python examples/drive_simulated_robot.py --url {base} --target coffee_machine "
            "--seed 1 --keep"
        )
        hint = (
            f"<p>This server simulates <code>{html.escape(simulate)}</code>: drive a whole "
            f"simulated search and keep its session open with</p><pre>{html.escape(example)}</pre>"
        )
    else:
        body = '{"target": "cup", "scene": "apartment"}'
        hint = ""
    curl = f"curl -X POST {base}/sessions -H 'content-type: application/json' -d '{body}'"
    how = (
        "<p>Create a session with <code>POST /sessions</code> (the API is described at "
        f'<a href="/docs">/docs</a>, its schema at <a href="/openapi.json">/openapi.json</a>), '
        f"for example</p><pre>{html.escape(curl)}</pre>{hint}"
        + (
            "<p>Scenes this server loads by name (<code>\"scene\"</code>; "
            '<a href="/scenes">/scenes</a>): '
            + ", ".join(f"<code>{html.escape(n)}</code>" for n in scenes)
            + "</p>"
            if scenes
            else ""
        )
        +
        "<p>then reload this page: each session links to its live page.</p>"
    )
    if not rows:
        listing = f"<p><strong>No sessions are open.</strong></p>{how}"
    else:
        cells = []
        for r in rows:
            link = f"/sessions/{quote(r['id'], safe='')}/view{token_query}"
            started = time.strftime("%H:%M:%S", time.localtime(r["started"]))
            state = "found" if r["found"] else "searching"
            cells.append(
                "<tr>"
                f'<td><a href="{html.escape(link)}">{html.escape(r["id"])}</a></td>'
                f"<td>{html.escape(r['target'])}</td><td>{html.escape(r['scene'])}</td>"
                f"<td>{html.escape(r['method'])}</td><td class=\"num\">{r['seed']}</td>"
                f"<td>{'yes' if r['simulated'] else 'no'}</td>"
                f"<td class=\"num\">{r['observations']}</td><td>{state}</td>"
                f"<td>{started}</td><td class=\"num\">{r['idle_s']:.0f} s</td>"
                "</tr>"
            )
        listing = (
            f"<p>{len(rows)} open session{'s' if len(rows) != 1 else ''} (newest last; reload "
            "to update). Each link opens its live page.</p>"
            '<table class="sessions"><thead><tr><th>session</th><th>target</th><th>scene</th>'
            '<th>method</th><th class="num">seed</th><th>simulated</th>'
            '<th class="num">observations</th><th>state</th><th>started</th>'
            f'<th class="num">unused for</th></tr></thead><tbody>{"".join(cells)}</tbody></table>'
            f"<details><summary>Start another</summary>{how}</details>"
        )
    return _page("slim-fg search service", f"<h2>Sessions</h2>{listing}")


def _page(title: str, content: str) -> str:
    return (
        '<!doctype html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n"
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f'{_ICON_LINK}\n<link rel="stylesheet" href="/static/view.css">\n</head>\n'
        f'<body class="doc">\n<header><h1>slim-fg search service</h1>'
        f'<span class="version">version {html.escape(__version__)}</span></header>\n'
        f"<main class=\"doc\">{content}</main>\n</body>\n</html>\n"
    )
