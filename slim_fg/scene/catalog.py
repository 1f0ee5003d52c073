"""Scene names: the bundled scenes under ``maps/`` and how a name or a path becomes a file.

A scene is named by its path under a maps folder without the suffix: ``apartment``,
``kitchen_living``, ``virtualhome/TestScene1``. :func:`resolve_scene` is the one rule the CLI
(``--scene``), the library (:func:`slim_fg.search.trial.load_world`) and the service follow: an
existing file is itself; anything else is a scene name looked up in the bundled ``maps/`` folder
(:func:`slim_fg.paths.maps_dir`, found next to the installed package, so names work from any
working directory). The service looks names up only (a client never sends a path), in its
``--data-dir`` first, with :func:`find_scene`.

Only scene files count: a ROS map_server ``.yaml`` (``maps/ros/sample_map.yaml``) is a map a
scene is imported from (``slim-fg scene import --format occupancy``), not a scene, and is neither
listed nor resolved by name. Every miss reads alike (:func:`missing_scene_message`).
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence
from pathlib import Path

from slim_fg.errors import SceneError, SlimError

__all__ = [
    "SCENE_SUFFIXES",
    "bundled_scenes",
    "find_scene",
    "is_scene_file",
    "missing_scene_message",
    "resolve_scene",
    "scene_names",
]

#: Suffixes of scene files, in the order a name tries them.
SCENE_SUFFIXES: tuple[str, ...] = (".yaml", ".yml", ".yaml.gz")
#: A scene file's required top-level key, at the start of a line (a ROS map has none).
_BOUNDS_KEY = re.compile(r"^bounds\s*:", re.MULTILINE)
#: A scene name: path parts of letters, digits, ``_ - .``, joined by ``/``; no ``..``.
_NAME = re.compile(r"^[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*(/[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*)*$")


def _stem(name: str) -> str:
    for suffix in SCENE_SUFFIXES:
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


def is_scene_file(path: str | Path) -> bool:
    """Whether ``path`` is a scene file (a top-level ``bounds:`` key), not e.g. a ROS map."""
    from slim_fg.io_utils import open_text

    try:
        with open_text(path) as handle:
            return _BOUNDS_KEY.search(handle.read()) is not None
    except (OSError, UnicodeDecodeError, EOFError, SlimError):
        return False


def scene_names(roots: Sequence[Path]) -> dict[str, Path]:
    """Name -> file of every scene file under ``roots`` (the first root holding a name wins)."""
    found: dict[str, Path] = {}
    for root in roots:
        base = Path(root).resolve()
        if not base.is_dir():
            continue
        for suffix in SCENE_SUFFIXES:
            for path in sorted(base.rglob(f"*{suffix}")):
                if suffix == ".yaml" and path.name.endswith(".yaml.gz"):
                    continue
                name = str(path.relative_to(base).as_posix())[: -len(suffix)]
                if name not in found and _NAME.match(name) and is_scene_file(path):
                    found[name] = path
    return dict(sorted(found.items()))


def bundled_scenes() -> dict[str, Path]:
    """Name -> path of the scenes under the bundled ``maps/`` (``apartment``,
    ``kitchen_living``, ``virtualhome/TestScene1``, ...)."""
    from slim_fg.paths import maps_dir

    return scene_names([maps_dir()])


def find_scene(name: str, roots: Sequence[Path]) -> Path | None:
    """The scene file called ``name`` inside one of ``roots`` (in order), or None.

    ``name`` may carry a scene suffix (``apartment.yaml``). Only a regular scene file whose
    resolved path (links followed) stays inside its root counts; a name with ``..`` or other
    characters than letters, digits, ``_ - .`` and ``/`` between parts finds nothing.
    """
    if not _NAME.match(name) or ".." in name:
        return None
    stem = _stem(name)
    for root in roots:
        base = Path(root).resolve()
        for suffix in SCENE_SUFFIXES:
            candidate = (base / f"{stem}{suffix}").resolve()
            if candidate.is_relative_to(base) and candidate.is_file() and is_scene_file(candidate):
                return candidate
    return None


def missing_scene_message(name: str, names: Sequence[str]) -> str:
    """The one wording of a scene that is neither a file nor a known name."""
    close = difflib.get_close_matches(_stem(name), list(names), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    known = ", ".join(names) or "none"
    return f"{name}: scene file not found, nor a scene name{hint} (scenes: {known}; slim-fg scene list)"


def resolve_scene(name_or_path: str | Path, roots: Sequence[Path] | None = None) -> Path:
    """The scene file of ``name_or_path``: an existing file, else a scene name under ``roots``.

    Parameters
    ----------
    name_or_path : a path to a scene file, or a name (``apartment``, ``virtualhome/TestScene1``).
    roots : maps folders to look names up in (default: the bundled ``maps/``).

    Raises
    ------
    SceneError
        If it is neither an existing file nor a scene's name (one line listing the names), or
        names a ROS map (import it first).
    """
    from slim_fg.paths import maps_dir

    path = Path(name_or_path)
    if path.is_file():
        return path
    folders = list(roots) if roots is not None else [maps_dir()]
    found = find_scene(str(name_or_path), folders)
    if found is not None:
        return found
    for root in folders:  # a ROS map under a maps folder: say what to do with it
        for suffix in SCENE_SUFFIXES[:2]:
            candidate = Path(root) / f"{_stem(str(name_or_path))}{suffix}"
            if _NAME.match(str(name_or_path)) and candidate.is_file():
                raise SceneError(
                    f"{name_or_path}: {candidate} is a ROS map, not a scene; make a scene of it "
                    f"with slim-fg scene import {candidate} --format occupancy --out SCENE.yaml"
                )
    raise SceneError(missing_scene_message(str(name_or_path), list(scene_names(folders))))

