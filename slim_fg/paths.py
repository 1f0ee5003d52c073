"""Where the bundled data (``knowledge/`` and ``maps/``) lives.

The repository keeps data at the top level, next to ``slim_fg/``. An editable or in-tree install
finds it there; a wheel install ships it under ``<prefix>/share/slim-fg/``. ``SLIM_FG_DATA`` (a
folder holding ``knowledge/`` and ``maps/``) overrides both.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path


def data_root() -> Path:
    """Return the folder that holds ``knowledge/`` and ``maps/``."""
    override = os.environ.get("SLIM_FG_DATA")
    candidates = [Path(override)] if override else []
    candidates += [
        Path(__file__).resolve().parent.parent,
        Path(sys.prefix) / "share" / "slim-fg",
    ]
    for candidate in candidates:
        if (candidate / "knowledge").is_dir():
            return candidate
    raise FileNotFoundError(
        "bundled data not found: looked for knowledge/ in "
        + ", ".join(str(c) for c in candidates)
        + "; set SLIM_FG_DATA to the folder that holds knowledge/ and maps/"
    )


def knowledge_dir() -> Path:
    """The bundled ``knowledge/`` folder (vocabulary, corpus, default knowledge base)."""
    return data_root() / "knowledge"


def maps_dir() -> Path:
    """The bundled ``maps/`` folder (scene files)."""
    return data_root() / "maps"


def default_vocabulary_path() -> Path:
    """Path of the bundled vocabulary file."""
    return knowledge_dir() / "vocabulary.yaml"


def default_kb_path() -> Path:
    """Path of the bundled default knowledge base."""
    return knowledge_dir() / "kb" / "default.json"


def default_scene_path() -> Path:
    """Path of the bundled apartment scene (the paper's simulation setting)."""
    return maps_dir() / "apartment.yaml"
