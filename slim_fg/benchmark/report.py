"""Report of a sweep: Table I as Markdown and CSV, the search-path figure and a metrics chart.

Input: episode records (``episodes.jsonl``) and the trajectory side files of trial 0.
Output, in the sweep folder:

- ``table.md``: per scene, the layout of the paper's Table I: one row per (target, metric), one
  column per method, each entry ``mean [low, high]`` (95 % intervals, see
  :mod:`slim_fg.benchmark.metrics`), the best mean of a row in bold. Episodes on added
  placements (``--placements all``) have rows of their own, ``Cup (added)`` (``cup (added)`` in
  ``table.csv``).
- ``table.csv``: one row per (scene, target, method) with ``n``, ``n_success`` and
  ``<metric>_mean``, ``<metric>_low``, ``<metric>_high`` for every metric (empty where
  undefined), full float precision, then ``n_unsearchable`` and ``planning_ms_median`` (empty
  without step times).
- ``paths.png``: the paths of every method (columns) for every target (rows) in trial 0, on the
  map when the scene loader is available. ``metrics.png``: bars of each metric with their
  intervals. With several scenes these describe the first; ``paths_<scene>.png`` and
  ``metrics_<scene>.png`` are written for each scene.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from slim_fg.benchmark.config import METHOD_LABELS, METHODS
from slim_fg.benchmark.metrics import (
    HIGHER_IS_BETTER,
    METRIC_LABELS,
    METRICS,
    CellSummary,
    Interval,
    record_row,
    summarize,
)
from slim_fg.benchmark.plan import load_scene_cached
from slim_fg.benchmark.store import read_trajectory
from slim_fg.io_utils import atomic_write

if TYPE_CHECKING:
    from matplotlib.axes import Axes

logger = logging.getLogger(__name__)

#: Decimals per metric in ``table.md`` (the paper's: views 2, time 0, path 2, success 2).
DECIMALS: Mapping[str, int] = {
    "views": 2,
    "search_time_s": 1,
    "path_length_m": 2,
    "success_rate": 2,
    "oracle_ratio": 2,
    "spl": 2,
    "planning_ms_median": 1,
}

CSV_METRICS: tuple[str, ...] = (
    "views",
    "search_time_s",
    "path_length_m",
    "success_rate",
    "oracle_path_length_m",
    "oracle_ratio",
    "spl",
)

#: Single-value columns of ``table.csv`` after the interval columns.
CSV_EXTRA: tuple[str, ...] = ("n_unsearchable", "planning_ms_median")


def target_label(target: str) -> str:
    """``"coffee machine"`` -> ``"Coffee Machine"`` (the paper's row labels)."""
    return " ".join(word.capitalize() for word in target.replace("_", " ").split())


def method_label(method: str) -> str:
    """Display name of a method (the method itself if unknown)."""
    return METHOD_LABELS.get(method, method)


def _fmt(value: float, decimals: int) -> str:
    return "–" if math.isnan(value) else f"{value:.{decimals}f}"


def format_interval(interval: Interval | None, decimals: int, bold: bool = False) -> str:
    """``"mean [low, high]"`` (``"–"`` for a missing value or bound)."""
    if interval is None:
        return "–"
    mean = _fmt(interval.mean, decimals)
    if bold:
        mean = f"**{mean}**"
    if math.isnan(interval.low):
        return mean
    return f"{mean} [{_fmt(interval.low, decimals)}, {_fmt(interval.high, decimals)}]"


def _group(
    summaries: Iterable[CellSummary],
) -> dict[str, dict[str, dict[str, CellSummary]]]:
    """``{scene: {target: {method: summary}}}``, keeping the order of ``summaries``."""
    grouped: dict[str, dict[str, dict[str, CellSummary]]] = {}
    for cell in summaries:
        grouped.setdefault(cell.scene, {}).setdefault(cell.target, {})[cell.method] = cell
    return grouped


def _best(cells: Sequence[CellSummary], metric: str) -> float | None:
    values = [
        iv.mean for c in cells if (iv := c.metric(metric)) is not None and not math.isnan(iv.mean)
    ]
    if len(values) < 2:
        return None
    return max(values) if HIGHER_IS_BETTER[metric] else min(values)


def markdown_table(summaries: Sequence[CellSummary]) -> str:
    """Table I as Markdown, one section per scene (see the module docstring)."""
    out = io.StringIO()
    grouped = _group(summaries)
    for scene, by_target in grouped.items():
        methods = list(dict.fromkeys(m for by_method in by_target.values() for m in by_method))
        counts = sorted({c.n for by_method in by_target.values() for c in by_method.values()})
        trials = ", ".join(map(str, counts))
        out.write(f"## Scene `{scene}`\n\n")
        out.write(
            f"Trials per cell: {trials}. Entries: mean [95 % interval]; views, time and path "
            "are means over all trials (failed ones included), t-intervals; success rate with "
            "its Wilson interval; SPL over the trials with a finite oracle path; planning: the "
            "median step time, no interval. Bold: best mean of the row.\n\n"
        )
        out.write("| Target | Metric | " + " | ".join(method_label(m) for m in methods) + " |\n")
        out.write("|---|---|" + "---:|" * len(methods) + "\n")
        for target, by_method in by_target.items():
            cells = [by_method[m] for m in methods if m in by_method]
            shown = [
                m for m in METRICS if any(c.metric(m) is not None for c in cells)
            ]  # oracle rows only with oracle data
            for row, metric in enumerate(shown):
                best = _best(cells, metric)
                entries = []
                for method in methods:
                    cell = by_method.get(method)
                    interval = cell.metric(metric) if cell is not None else None
                    bold = interval is not None and best is not None and interval.mean == best
                    entries.append(format_interval(interval, DECIMALS[metric], bold))
                label = target_label(target) if row == 0 else ""
                out.write(f"| {label} | {METRIC_LABELS[metric]} | " + " | ".join(entries) + " |\n")
        out.write("\n")
    return out.getvalue()


def _csv_number(value: float) -> str:
    return "" if math.isnan(value) else repr(float(value))


def csv_rows(summaries: Sequence[CellSummary]) -> list[dict[str, Any]]:
    """The rows of ``table.csv`` (see the module docstring)."""
    rows = []
    for cell in summaries:
        row: dict[str, Any] = {
            "scene": cell.scene,
            "target": cell.target,
            "method": cell.method,
            "n": cell.n,
            "n_success": cell.n_success,
        }
        for metric in CSV_METRICS:
            interval: Interval | None = getattr(cell, metric)
            for part in ("mean", "low", "high"):
                value = getattr(interval, part) if interval is not None else math.nan
                row[f"{metric}_{part}"] = _csv_number(value)
        row["n_unsearchable"] = cell.n_unsearchable
        planning = cell.planning_ms_median
        row["planning_ms_median"] = _csv_number(planning.mean) if planning is not None else ""
        rows.append(row)
    return rows


def write_tables(summaries: Sequence[CellSummary], out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write ``table.md`` and ``table.csv`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    md_path, csv_path = out / "table.md", out / "table.csv"
    with atomic_write(md_path) as handle:
        handle.write("# Benchmark results (layout of the paper's Table I)\n\n")
        handle.write(markdown_table(summaries))
    rows = csv_rows(summaries)
    fieldnames = ["scene", "target", "method", "n", "n_success"] + [
        f"{m}_{p}" for m in CSV_METRICS for p in ("mean", "low", "high")
    ] + list(CSV_EXTRA)
    with atomic_write(csv_path) as handle:
        writer = csv.DictWriter(handle, fieldnames=fieldnames, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return [md_path, csv_path]


# --- figures -----------------------------------------------------------------------------------


def _method_rank(method: str) -> tuple[int, str]:
    return (METHODS.index(method) if method in METHODS else len(METHODS), method)


def _method_colors(methods: Sequence[str]) -> dict[str, Any]:
    """One colour per method, the same in every figure (by the method's place in METHODS)."""
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    ranked = sorted(set(methods) - set(METHODS))
    return {
        m: cmap((METHODS.index(m) if m in METHODS else len(METHODS) + ranked.index(m)) % 10)
        for m in methods
    }


def _load_scene(scene_path: str | None) -> Any:
    """The scene (``slim_fg.scene.scene_file.load_scene``) or None if it cannot be loaded."""
    if scene_path is None:
        return None
    try:
        return load_scene_cached(scene_path)
    except ImportError:
        return None
    except Exception as exc:  # a figure without a map beats no figure
        logger.warning("cannot load %s for the path figure: %s", scene_path, exc)
        return None


def draw_scene(
    ax: Axes,
    scene: Any,
    target: str | None = None,
    placement: int = 0,
    start_pose: Sequence[float] | None = None,
) -> None:
    """Draw a top-down map of ``scene`` (a :class:`slim_fg.scene.model.Scene`) on ``ax``.

    Rooms as light polygons, obstacles and landmarks as box footprints, the start pose (the
    scene's, or ``start_pose`` (x, y, yaw), an episode's random start) as a triangle and, if
    ``target`` is given, the target at ``placement`` as a star.
    """
    from matplotlib.patches import Polygon

    for room in scene.rooms:
        ax.add_patch(Polygon(room.polygon, closed=True, facecolor="0.95", edgecolor="0.8", lw=0.5))
    for obstacle in scene.obstacles:
        ax.add_patch(Polygon(obstacle.box.footprint_polygon(), closed=True, facecolor="0.35", lw=0))
    for obj in scene.landmarks():
        ax.add_patch(
            Polygon(
                obj.box.footprint_polygon(), closed=True, facecolor="0.75", edgecolor="0.5", lw=0.5
            )
        )
    x, y = (start_pose if start_pose is not None and len(start_pose) >= 2 else scene.start_pose)[:2]
    ax.plot([x], [y], marker="^", color="black", markersize=6, zorder=5)
    if target is not None:
        try:
            place = scene.target(target).placements[placement]
            ax.plot(
                [place.center[0]],
                [place.center[1]],
                marker="*",
                color="gold",
                markeredgecolor="black",
                markersize=11,
                zorder=6,
            )
        except (KeyError, IndexError):
            pass
    ax.set_xlim(scene.bounds_min[0], scene.bounds_max[0])
    ax.set_ylim(scene.bounds_min[1], scene.bounds_max[1])


def plot_paths(
    records: Sequence[Mapping[str, Any]],
    out_dir: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    scene_path: str | None = None,
    trial: int = 0,
) -> Path:
    """Draw the search paths of one scene's ``trial``: targets as rows, methods as columns.

    Parameters
    ----------
    records : records of one scene.
    out_dir : the sweep folder (holds ``trajectories/``).
    out_path : the PNG to write.
    scene_path : the scene file, for the map (drawn when the scene loader is available).
    trial : which trial to draw.
    """
    from matplotlib.figure import Figure

    chosen = [r for r in records if int(r["trial"]) == trial]
    targets = list(dict.fromkeys(record_row(r) for r in chosen))
    methods = sorted({str(r["method"]) for r in chosen}, key=_method_rank)
    scene = _load_scene(scene_path)
    colors = _method_colors(methods)
    rows, cols = max(1, len(targets)), max(1, len(methods))
    # fixed margins: constrained layout would cost seconds on a 3 x 5 grid
    figure = Figure(figsize=(3.0 * cols, 3.3 * rows))
    axes = figure.subplots(rows, cols, squeeze=False)
    figure.subplots_adjust(
        left=0.04, right=0.99, bottom=0.03, top=1.0 - 0.75 / (3.3 * rows), wspace=0.25, hspace=0.35
    )
    by_cell = {(record_row(r), str(r["method"])): r for r in chosen}
    for i, target in enumerate(targets):
        for j, method in enumerate(methods):
            ax = axes[i][j]
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
            record = by_cell.get((target, method))
            if record is None:
                ax.set_axis_off()
                continue
            if scene is not None:
                draw_scene(
                    ax, scene, str(record["target"]), int(record["placement"]), record.get("start_pose")
                )
            side = read_trajectory(out_dir, str(record["key"])) or {}
            path = [p for p in side.get("trajectory", []) if len(p) >= 2]
            if path:
                xs, ys = zip(*[(p[0], p[1]) for p in path])
                ax.plot(xs, ys, color=colors[method], lw=1.5)
                ax.plot([xs[0]], [ys[0]], "o", color=colors[method], markersize=4)
            views = [p for p in side.get("view_poses", []) if len(p) >= 3]
            if views:
                vx, vy, vyaw = zip(*[(p[0], p[1], p[2]) for p in views])
                ax.quiver(
                    vx,
                    vy,
                    [math.cos(a) for a in vyaw],
                    [math.sin(a) for a in vyaw],
                    color=colors[method],
                    angles="xy",
                    scale_units="xy",
                    scale=2.0,
                    width=0.012,
                    zorder=7,
                )
            found = "found" if record["success"] else "not found"
            ax.set_title(
                f"{method_label(method)}\n{target_label(target)}: {record['views']} views, "
                f"{float(record['path_length_m']):.1f} m, {found}",
                fontsize=7,
            )
    figure.suptitle(f"Search paths, trial {trial}", fontsize=9)
    out = Path(out_path)
    with atomic_write(out, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
    return out


def plot_metrics(summaries: Sequence[CellSummary], out_path: str | os.PathLike[str]) -> Path:
    """Grouped bars of one scene's metrics (rows) per target (columns), bars = methods.

    Error bars are the 95 % intervals (none where undefined).
    """
    from matplotlib.figure import Figure

    grouped = _group(summaries)
    by_target = next(iter(grouped.values())) if grouped else {}
    targets = list(by_target)
    methods = list(dict.fromkeys(c.method for c in summaries))
    metrics = [m for m in METRICS if any(c.metric(m) is not None for c in summaries)]
    colors = _method_colors(methods)
    rows, cols = max(1, len(metrics)), max(1, len(targets))
    figure = Figure(figsize=(2.6 * cols + 1.0, 1.9 * rows + 1.0))
    axes = figure.subplots(rows, cols, squeeze=False)
    figure.subplots_adjust(
        left=0.12, right=0.98, bottom=1.0 / (1.9 * rows + 1.0), top=0.96, wspace=0.3, hspace=0.25
    )
    for j, target in enumerate(targets):
        for i, metric in enumerate(metrics):
            ax = axes[i][j]
            for k, method in enumerate(methods):
                cell = by_target[target].get(method)
                interval = cell.metric(metric) if cell is not None else None
                if interval is None:
                    continue
                err = None
                if not math.isnan(interval.low):
                    err = [[interval.mean - interval.low], [interval.high - interval.mean]]
                ax.bar(k, interval.mean, color=colors[method], yerr=err, capsize=2, width=0.8)
            ax.set_xticks(range(len(methods)))
            if i == rows - 1:
                ax.set_xticklabels([method_label(m) for m in methods], rotation=45, ha="right")
            else:
                ax.set_xticklabels([])
            ax.tick_params(labelsize=6)
            if i == 0:
                ax.set_title(target_label(target), fontsize=8)
            if j == 0:
                ax.set_ylabel(METRIC_LABELS[metric], fontsize=7)
            if metric in ("success_rate", "spl"):
                ax.set_ylim(0.0, 1.05)
    out = Path(out_path)
    with atomic_write(out, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
    return out


def write_report(
    records: Sequence[Mapping[str, Any]],
    out_dir: str | os.PathLike[str],
    scene_paths: Mapping[str, str] | None = None,
    figures: bool = True,
) -> list[Path]:
    """Write tables and figures for ``records`` into ``out_dir``; return the paths written.

    Parameters
    ----------
    records : episode records (any number of scenes).
    out_dir : the sweep folder (figures read ``trajectories/`` there).
    scene_paths : ``{scene label: scene file}`` for the map under the paths (default: each
        record's ``scene_path``).
    figures : also draw ``paths*.png`` and ``metrics*.png``.
    """
    out = Path(out_dir)
    summaries = summarize(records)
    written = write_tables(summaries, out)
    if not figures:
        return written
    scenes = list(dict.fromkeys(str(r["scene"]) for r in records))
    paths = dict(scene_paths or {})
    for record in records:
        paths.setdefault(str(record["scene"]), str(record.get("scene_path", "")) or "")
    for index, scene in enumerate(scenes):
        scene_records = [r for r in records if str(r["scene"]) == scene]
        scene_cells = [c for c in summaries if c.scene == scene]
        suffix = f"_{scene}" if len(scenes) > 1 else ""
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
