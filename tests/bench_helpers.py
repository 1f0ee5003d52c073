"""Shared pieces of the benchmark tests: the synthetic episode's CLI options, a placeholder scene."""

from __future__ import annotations

from pathlib import Path

#: ``slim-fg bench`` options that swap in the synthetic episode and two placements per target.
FAKE = [
    "--episode-fn",
    "slim_fg.benchmark.synthetic:synthetic_episode",
    "--placements-fn",
    "slim_fg.benchmark.synthetic:two_placements",
]


def placeholder_scene(folder: Path) -> str:
    """A scene file the synthetic episode never reads (its name, ``tiny``, keys the episodes)."""
    path = folder / "tiny.yaml"
    path.write_text("# placeholder scene: the synthetic episode never reads it\n")
    return str(path)
