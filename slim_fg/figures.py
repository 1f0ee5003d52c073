"""Picture files: the format a figure is written in follows its file's suffix.

``--plot x.jpg`` writes a real JPEG, ``x.pdf`` a PDF; a suffix no writer here handles is refused
before any work (:func:`figure_format` raises :class:`~slim_fg.errors.OutputPathError`, exit 2).
A path without a suffix (``/dev/stdout``) gets PNG. Files are written atomically.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from slim_fg.errors import OutputPathError

__all__ = ["FIGURE_FORMATS", "check_gif_path", "figure_format", "save_figure"]

#: File suffix -> matplotlib format of the figures slim-fg writes.
FIGURE_FORMATS: dict[str, str] = {
    ".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".pdf": "pdf", ".svg": "svg",
}


def figure_format(path: str | os.PathLike[str], option: str = "--out") -> str:
    """The format a figure at ``path`` is written in; OutputPathError for another suffix."""
    suffix = Path(os.fspath(path)).suffix.lower()
    if not suffix:
        return "png"
    try:
        return FIGURE_FORMATS[suffix]
    except KeyError:
        raise OutputPathError(
            f"{option} {os.fspath(path)}: cannot write a {suffix} picture; name the file "
            f"{', '.join(FIGURE_FORMATS)}"
        ) from None


def check_gif_path(path: str | os.PathLike[str], option: str = "--gif") -> None:
    """OutputPathError unless ``path`` ends in ``.gif`` (or has no suffix): an animation is a
    GIF."""
    suffix = Path(os.fspath(path)).suffix.lower()
    if suffix not in ("", ".gif"):
        raise OutputPathError(f"{option} {os.fspath(path)}: an animation is written as GIF; name "
                              "the file .gif")


def save_figure(
    fig: Any, path: str | os.PathLike[str], *, dpi: int, option: str = "--out", **savefig: Any
) -> Path:
    """Write ``fig`` to ``path`` (atomically) in the format of its suffix; return the path."""
    from slim_fg.io_utils import atomic_write

    fmt = figure_format(path, option)
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format=fmt, dpi=dpi, **savefig)
    return Path(os.fspath(path))
