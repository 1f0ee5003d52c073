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


def listed_scene(folder: Path, name: str, targets: str) -> str:
    """A placeholder scene whose ``# targets: a, b`` line lists the classes it holds (read by
    :func:`listed_placements` and :func:`listed_targets`, never by a scene loader)."""
    path = folder / f"{name}.yaml"
    path.write_text(f"# targets: {targets}\n")
    return str(path)


def listed_targets(scene_path: str) -> list[str]:
    """Targets function for tests: the classes of a :func:`listed_scene` file."""
    line = Path(scene_path).read_text().splitlines()[0]
    return [t.strip() for t in line.split(":", 1)[1].split(",") if t.strip()]


def listed_placements(scene_path: str, target: str) -> int:
    """Placements function for tests: 2 placements of each listed class, none of the others."""
    from slim_fg.benchmark.config import MissingTargetError

    listed = listed_targets(scene_path)
    if target not in listed:
        raise MissingTargetError(
            f"{scene_path}: no target of class {target!r}; its targets are {listed}"
        )
    return 2
