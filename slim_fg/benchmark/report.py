"""Report of a sweep: Table I as Markdown and CSV, the figures, and the home-set report.

Input: episode records (``episodes.jsonl``) and the trajectory side files of trial 0.
Output, in the sweep folder:

- ``table.md``, ``table.csv``: Table I per scene (:mod:`slim_fg.benchmark.tables`);
- ``paths.png``, ``metrics.png``: the first scene's figures (:mod:`slim_fg.benchmark.figures`);
  with several scenes (up to :data:`MAX_SCENE_FIGURES`) each scene also gets
  ``paths_<scene>.png`` and ``metrics_<scene>.png``;
- ``homesets.md``, ``homesets.csv``, ``homes.csv``, ``homes.png``: when a home set holds two
  homes or more, the means over homes with bootstrap intervals, the per-home table and the
  per-home picture (:mod:`slim_fg.benchmark.homesets`).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from slim_fg.benchmark.figures import draw_scene, plot_homes, plot_metrics, plot_paths
from slim_fg.benchmark.homesets import (
    has_home_sets,
    home_set_of,
    home_values,
    summarize_home_sets,
    write_home_set_tables,
)
from slim_fg.benchmark.metrics import summarize
from slim_fg.benchmark.tables import (
    csv_rows,
    format_interval,
    markdown_table,
    method_label,
    target_label,
    write_tables,
)
from slim_fg.io_utils import atomic_write

__all__ = [
    "MAX_SCENE_FIGURES",
    "csv_rows",
    "draw_scene",
    "format_interval",
    "markdown_table",
    "method_label",
    "plot_metrics",
    "plot_paths",
    "target_label",
    "write_report",
    "write_tables",
]

logger = logging.getLogger(__name__)

#: Per-scene figures are drawn for sweeps of at most this many scenes (a figure takes about a
#: second; a sweep over a home set has its own picture, ``homes.png``).
MAX_SCENE_FIGURES = 8


def write_report(
    records: Sequence[Mapping[str, Any]],
    out_dir: str | os.PathLike[str],
    scene_paths: Mapping[str, str] | None = None,
    figures: bool = True,
    skipped: Sequence[tuple[str, str]] = (),
    home_sets: Mapping[str, str] | None = None,
) -> list[Path]:
    """Write tables and figures for ``records`` into ``out_dir``; return the paths written.

    Parameters
    ----------
    records : episode records (any number of scenes).
    out_dir : the sweep folder (figures read ``trajectories/`` there).
    scene_paths : ``{scene label: scene file}`` for the map under the paths (default: each
        record's ``scene_path``).
    figures : also draw the figures.
    skipped : the (scene label, target) pairs the plan skipped (counted in the tables).
    home_sets : ``{scene label: home set}`` (default: the folder holding each record's scene
        file, :func:`slim_fg.benchmark.homesets.home_set_of`).
    """
    out = Path(out_dir)
    summaries = summarize(records)
    written = write_tables(summaries, out, skipped)
    sets = dict(home_sets or {})
    for record in records:
        scene = str(record["scene"])
        if scene not in sets:
            sets[scene] = home_set_of(str(record.get("scene_path") or scene))
    values = home_values(records, sets)
    if has_home_sets(values):
        by_set = summarize_home_sets(values)
        written += write_home_set_tables(by_set, out, skipped)
        if figures:
            written.append(plot_homes(by_set, out / "homes.png"))
    if not figures:
        return written
    scenes = list(dict.fromkeys(str(r["scene"]) for r in records))
    paths = dict(scene_paths or {})
    for record in records:
        paths.setdefault(str(record["scene"]), str(record.get("scene_path", "")) or "")
    many = len(scenes) > 1
    for index, scene in enumerate(scenes[: 1 if len(scenes) > MAX_SCENE_FIGURES else None]):
        scene_records = [r for r in records if str(r["scene"]) == scene]
        scene_cells = [c for c in summaries if c.scene == scene]
        suffix = f"_{scene}" if many and len(scenes) <= MAX_SCENE_FIGURES else ""
        trial = min(int(r["trial"]) for r in scene_records)
        drawn = [
            plot_paths(
                scene_records, out, out / f"paths{suffix}.png", paths.get(scene) or None, trial
            ),
            plot_metrics(scene_cells, out / f"metrics{suffix}.png"),
        ]
        written += drawn
        if index == 0 and suffix:  # paths.png / metrics.png always show the first scene
            for figure_path, name in zip(drawn, ("paths.png", "metrics.png")):
                with atomic_write(out / name, "wb") as handle:
                    handle.write(figure_path.read_bytes())
                written.append(out / name)
    return written
