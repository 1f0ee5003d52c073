"""Settings of one service instance, and where its scene and knowledge-base names resolve.

A client names data (``"scene": "apartment"``, ``"kb": "captions"``); it never sends a path.
A name resolves inside the server's ``--data-dir`` first (``DIR/maps/NAME.yaml``,
``DIR/kb/NAME.json``), then inside the bundled data (``maps/``, ``knowledge/kb/``), and only to a
regular file whose resolved path (links followed) stays inside that folder.
"""

from __future__ import annotations

import ipaddress
import re
from dataclasses import dataclass
from pathlib import Path

from slim_fg.errors import SlimError

#: Hosts that count as loopback without a token.
LOOPBACK_NAMES = ("localhost",)
#: Environment variable holding the token when ``--token`` is not given.
TOKEN_ENV = "SLIM_FG_TOKEN"
_NAME = re.compile(r"^[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*(/[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*)*$")


class ServiceInputError(SlimError, ValueError):
    """Bad input to the service; ``field`` names the request field (answered with 422)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) only listens on this machine."""
    if host.lower() in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class ServiceConfig:
    """Settings of one ``slim-fg serve``.

    Attributes
    ----------
    host : the address the server binds (only for the token rule: non-loopback needs one).
    token : shared secret every request but ``/health``, the page and its assets must carry
        (``Authorization: Bearer TOKEN`` or ``?token=TOKEN``); None: no check (loopback only).
    data_dir : extra folder of scenes (``maps/``) and knowledge bases (``kb/``), searched first.
    simulate : scene file (or a scene name, resolved by
        :func:`slim_fg.scene.catalog.resolve_scene`) whose simulated detector serves
        ``simulate: true`` sessions.
    idle_timeout_s : a session unused this long is deleted [s].
    max_sessions : sessions open at once.
    max_body_bytes : largest request body [bytes].
    max_map_pixels : largest uploaded map: image pixels, and navigation cells of an uploaded
        scene's floor (its bounds at 5 cm).
    """

    host: str = "127.0.0.1"
    token: str | None = None
    data_dir: Path | None = None
    simulate: Path | None = None
    idle_timeout_s: float = 900.0
    max_sessions: int = 64
    max_body_bytes: int = 16 * 2**20
    max_map_pixels: int = 4_000_000

    def __post_init__(self) -> None:
        if self.token is not None and len(self.token) < 8:
            raise SlimError("the token must have at least 8 characters")
        if self.token is None and not is_loopback(self.host):
            raise SlimError(
                f"binding {self.host} (not loopback) needs a token: pass --token or set "
                f"{TOKEN_ENV}"
            )
        if not self.idle_timeout_s > 0:
            raise SlimError(f"the idle timeout must be > 0 [s], got {self.idle_timeout_s}")
        if self.max_sessions < 1:
            raise SlimError(f"max sessions must be >= 1, got {self.max_sessions}")
        if self.max_body_bytes < 1024 or self.max_map_pixels < 1:
            raise SlimError("the body limit must be >= 1024 bytes and the pixel limit >= 1")
        if self.data_dir is not None and not Path(self.data_dir).is_dir():
            raise SlimError(f"--data-dir {self.data_dir}: not a folder")
        if self.simulate is not None and not Path(self.simulate).is_file():
            from slim_fg.scene.catalog import resolve_scene

            # a name (``apartment``) becomes its file; a miss raises the one message of a miss
            object.__setattr__(self, "simulate", resolve_scene(self.simulate))

    # --- names -------------------------------------------------------------------------------
    def scene_roots(self) -> list[Path]:
        from slim_fg.paths import maps_dir

        extra = [Path(self.data_dir) / "maps"] if self.data_dir is not None else []
        return [*extra, maps_dir()]

    def kb_roots(self) -> list[Path]:
        from slim_fg.paths import knowledge_dir

        extra = [Path(self.data_dir) / "kb"] if self.data_dir is not None else []
        return [*extra, knowledge_dir() / "kb"]

    def scene_names(self) -> list[str]:
        """The scenes a session may name: scene files only (a ROS map is imported first)."""
        from slim_fg.scene.catalog import scene_names

        return list(scene_names(self.scene_roots()))

    def resolve_scene(self, name: str, field: str = "scene") -> Path:
        """The scene file called ``name`` (``apartment``, ``virtualhome/TestScene1``): a name
        only, never a path (:func:`slim_fg.scene.catalog.find_scene`)."""
        from slim_fg.scene.catalog import find_scene, missing_scene_message

        found = find_scene(name, self.scene_roots())
        if found is None:
            raise ServiceInputError(field, missing_scene_message(name, self.scene_names()))
        return found

    def resolve_kb(self, name: str, field: str = "kb") -> Path:
        """The knowledge base called ``name`` (``default``, ``captions``)."""
        return _resolve(name, self.kb_roots(), (".json",), field, "knowledge base")


def _resolve(name: str, roots: list[Path], suffixes: tuple[str, ...], field: str, what: str) -> Path:
    if not _NAME.match(name) or ".." in name:
        raise ServiceInputError(
            field, f"{name!r} is not a {what} name (letters, digits, _ - . and / between parts)"
        )
    stem = name
    for suffix in suffixes:
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    for root in roots:
        base = root.resolve()
        for suffix in suffixes:
            candidate = (base / f"{stem}{suffix}").resolve()
            if candidate.is_relative_to(base) and candidate.is_file():
                return candidate
    available = sorted(
        {
            str(p.relative_to(r.resolve())).removesuffix(s)
            for r in roots
            if r.is_dir()
            for s in suffixes
            for p in r.resolve().rglob(f"*{s}")
            if p.is_file()
        }
    )
    raise ServiceInputError(
        field, f"no {what} called {name!r}; available: {', '.join(available[:40]) or 'none'}"
    )
