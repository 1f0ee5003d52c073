"""Figures of a sweep: the paper's search-path figure (``paths.png``) and the metrics chart
(``metrics.png``), each on one scene.

- ``paths.png``: the paths of every method (columns) for every target (rows) in trial 0, on the
  map when the scene loader is available.
- ``metrics.png``: bars of each metric (rows) per target (columns), one bar per method, with the
  95 % intervals (cut to the metric's range, so never below 0) as error bars; a title, axis
  labels and a legend of the methods.
- ``homes.png``: per home set, each home's search time and success rate under every method
  against UDS, with the diagonal (:func:`plot_homes`).
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from slim_fg.benchmark.config import METHODS
from slim_fg.benchmark.homesets import REFERENCE_METHOD, HomeSetSummary
from slim_fg.benchmark.metrics import METRIC_LABELS, METRICS, CellSummary, record_row
from slim_fg.benchmark.plan import load_scene_cached
from slim_fg.benchmark.store import read_trajectory
from slim_fg.benchmark.tables import group_cells, method_label, target_label
from slim_fg.io_utils import atomic_write

if TYPE_CHECKING:
    from matplotlib.axes import Axes

logger = logging.getLogger(__name__)



def method_rank(method: str) -> tuple[int, str]:
    return (METHODS.index(method) if method in METHODS else len(METHODS), method)


def method_colors(methods: Sequence[str]) -> dict[str, Any]:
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
    methods = sorted({str(r["method"]) for r in chosen}, key=method_rank)
    scene = _load_scene(scene_path)
    colors = method_colors(methods)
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


def plot_metrics(
    summaries: Sequence[CellSummary], out_path: str | os.PathLike[str], title: str | None = None
) -> Path:
    """Grouped bars of one scene's metrics (rows) per target (columns), bars = methods.

    Error bars are the 95 % intervals (none where undefined; cut to the metric's range, so they
    never go below 0). The figure has a title (``title``, default naming the scene), the
    metric on each row's y axis, "method" on the x axis and a legend of the methods' colours.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    grouped = group_cells(summaries)
    scene = next(iter(grouped), "")
    by_target = grouped.get(scene, {})
    targets = list(by_target)
    methods = list(dict.fromkeys(c.method for c in summaries))
    metrics = [
        m
        for m in METRICS
        if any((iv := c.metric(m)) is not None and not math.isnan(iv.mean) for c in summaries)
    ]
    colors = method_colors(methods)
    rows, cols = max(1, len(metrics)), max(1, len(targets))
    height = 1.9 * rows + 1.9
    figure = Figure(figsize=(2.6 * cols + 1.0, height))
    axes = figure.subplots(rows, cols, squeeze=False)
    figure.subplots_adjust(
        left=0.14, right=0.98, bottom=1.1 / height, top=1.0 - 0.95 / height, wspace=0.3,
        hspace=0.25,
    )
    for j, target in enumerate(targets):
        for i, metric in enumerate(metrics):
            ax = axes[i][j]
            for k, method in enumerate(methods):
                cell = by_target[target].get(method)
                interval = cell.metric(metric) if cell is not None else None
                if interval is None or math.isnan(interval.mean):
                    continue
                err = None
                if not math.isnan(interval.low):
                    below = max(0.0, interval.mean - interval.low)
                    err = [[below], [max(0.0, interval.high - interval.mean)]]
                ax.bar(k, interval.mean, color=colors[method], yerr=err, capsize=2, width=0.8)
            ax.set_xticks(range(len(methods)))
            if i == rows - 1:
                ax.set_xticklabels([method_label(m) for m in methods], rotation=45, ha="right")
                ax.set_xlabel("method", fontsize=7)
            else:
                ax.set_xticklabels([])
            ax.tick_params(labelsize=6)
            if i == 0:
                ax.set_title(target_label(target), fontsize=8)
            if j == 0:
                ax.set_ylabel(METRIC_LABELS[metric], fontsize=7)
            ax.set_ylim(bottom=0.0)
            if metric in ("success_rate", "spl", "time_efficiency"):
                ax.set_ylim(0.0, 1.05)
    figure.suptitle(
        title or f"Scene {scene}: mean per method and target, 95 % intervals",
        fontsize=9,
        y=1.0 - 0.08 / height,
        va="top",
    )
    figure.legend(
        handles=[Patch(color=colors[m], label=method_label(m)) for m in methods],
        loc="upper center",
        ncol=min(len(methods), 3),
        fontsize=6,
        frameon=False,
        bbox_to_anchor=(0.5, 1.0 - 0.32 / height),
    )
    out = Path(out_path)
    with atomic_write(out, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
    return out


def plot_homes(summaries: Sequence[HomeSetSummary], out_path: str | os.PathLike[str]) -> Path:
    """``homes.png``: per home set (rows), each home's mean search time (left) and success rate
    (right) under every informed method (y) against UDS (x), one dot per home and method, with
    the diagonal (below it: the method beats UDS in that home). Success dots are shifted
    sideways by a few hundredths per method so that equal rates stay visible. Without UDS the
    first method of the set is the reference.
    """
    from matplotlib.figure import Figure

    by_set: dict[str, dict[str, HomeSetSummary]] = {}
    for summary in summaries:
        by_set.setdefault(summary.home_set, {})[summary.method] = summary
    methods = list(dict.fromkeys(s.method for s in summaries))
    colors = method_colors(methods)
    rows = max(1, len(by_set))
    figure = Figure(figsize=(8.0, 3.6 * rows + 0.6))
    axes = figure.subplots(rows, 2, squeeze=False)
    figure.subplots_adjust(left=0.09, right=0.78, bottom=0.5 / (3.6 * rows + 0.6), top=1.0 - 0.6 /
                           (3.6 * rows + 0.6), wspace=0.3, hspace=0.45)
    for i, (home_set, by_method) in enumerate(by_set.items()):
        reference = REFERENCE_METHOD if REFERENCE_METHOD in by_method else next(iter(by_method))
        base = {h.home: h.values for h in by_method[reference].homes}
        others = [m for m in by_method if m != reference]
        for j, (metric, label) in enumerate(
            (("search_time_s", "search time (s)"), ("success_rate", "success rate"))
        ):
            ax = axes[i][j]
            top = 0.0
            for k, method in enumerate(others):
                pairs = [(base[h.home][metric], h.values[metric])
                         for h in by_method[method].homes if h.home in base]
                if not pairs:
                    continue
                xs, ys = (list(side) for side in zip(*pairs))
                if metric == "success_rate":
                    shift = 0.02 * (k - (len(others) - 1) / 2)
                    xs = [x + shift for x in xs]
                top = max(top, *xs, *ys)
                ax.scatter(xs, ys, s=14, color=colors[method], label=method_label(method),
                           alpha=0.8, edgecolors="none")
            limit = 1.05 if metric == "success_rate" else max(1.0, top) * 1.05
            low = -0.05 if metric == "success_rate" else 0.0
            ax.plot([low, limit], [low, limit], color="0.5", lw=0.8, ls="--", label="equal")
            ax.set_xlim(low, limit)
            ax.set_ylim(low, limit)
            ax.set_aspect("equal")
            ax.set_xlabel(f"{method_label(reference)} {label}, per home", fontsize=7)
            ax.set_ylabel(f"method's {label}, per home", fontsize=7)
            n_homes = len(base)
            ax.set_title(f"{home_set} ({n_homes} homes): {label}", fontsize=8)
            ax.tick_params(labelsize=6)
        handles, labels = axes[i][1].get_legend_handles_labels()
        if handles:
            axes[i][1].legend(handles, labels, fontsize=6, loc="upper left",
                              bbox_to_anchor=(1.02, 1.0), frameon=False)
    figure.suptitle(
        "Per home: each method against UDS (one dot per home; below the diagonal the method "
        "is faster / less successful)",
        fontsize=8,
    )
    out = Path(out_path)
    with atomic_write(out, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
    return out
