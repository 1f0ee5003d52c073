"""Pictures of a search: the path and view poses on the map, and (in
:mod:`slim_fg.search.belief_gif`) an animation of the beliefs.

Input: a :class:`~slim_fg.scene.model.Scene` and an :class:`~slim_fg.search.episode.EpisodeLog`
(with snapshots for the animation). Output: a picture in the format of its suffix (PNG, JPEG,
PDF, SVG: :func:`slim_fg.figures.save_figure`; the paper's search-path figure) or a GIF (the
paper's belief-update figure). Files are written atomically.

The path figure: the map (:func:`slim_fg.scene.render.draw_scene`), the robot's path, every view
pose as a numbered circle with an arrow along the camera's heading, the searched target's true
position as a gold star (the other targets in grey), and a legend for every marker and line.
Labels (the scene's and the view numbers) never overlap each other
(:class:`~slim_fg.scene.render.SceneLabels`) and lie on top of everything.

Colours, one meaning each in both pictures: red is the target's belief only, gold the searched
target's truth, grey the targets not searched, green the view (cone, next pose), orange the GMM,
blue the path figure's path; landmark classes take :data:`LANDMARK_COLOURS` (none red or orange).
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.figures import save_figure
from slim_fg.scene.model import Scene
from slim_fg.scene.render import (
    MARKER_COST,
    PATH_COST,
    LegendEntry,
    SceneLabels,
    add_legend,
    draw_scene,
    scene_legend_entries,
)
from slim_fg.search.episode import EpisodeLog

#: Colour of the target's particles.
TARGET_COLOUR = "#d62728"
#: Landmark classes take these colours in turn (well apart from each other on the pale room
#: tints; none red, the target's, or orange, the GMM's), first as circles, then squares,
#: triangles and diamonds; classes beyond those share :data:`OTHER_COLOUR`.
LANDMARK_COLOURS = (
    "#4363d8",  # blue
    "#3cb44b",  # green
    "#911eb4",  # purple
    "#42d4f4",  # cyan
    "#f032e6",  # magenta
    "#9a6324",  # brown
    "#469990",  # teal
    "#808000",  # olive
    "#000075",  # navy
    "#bfef45",  # lime
    "#a9a9a9",  # grey
    "#000000",  # black
)
LANDMARK_MARKERS = ("o", "s", "^", "D")
OTHER_COLOUR = "#d9d9d9"
#: The search's symbols (as on the live page: path dark, views green, GMM orange).
PATH_COLOUR = "#222222"
VIEW_COLOUR = "#2ca02c"
GMM_COLOUR = "#ff7f0e"
#: The path figure's path and view poses.
PLOT_PATH_COLOUR = "tab:blue"
#: The searched target's truth (a gold star) and its label; the targets not searched.
SEARCHED_COLOUR = "gold"
SEARCHED_LABEL_COLOUR = "#8a6d00"
OTHER_TARGET_COLOUR = "#6b6b6b"


def search_target_colours(scene: Scene, target: str) -> dict[str, str]:
    """Target class -> colour of its star and label in a search picture: the searched target
    dark gold (its gold star is drawn on top), the others grey (no red: red is the belief)."""
    return {t.class_name: SEARCHED_LABEL_COLOUR if t.class_name == target else OTHER_TARGET_COLOUR
            for t in scene.targets()}


def trial_scene(scene: Scene, log: EpisodeLog) -> Scene:
    """The scene with the episode's target at the episode's placement."""
    for obj in scene.targets():
        if obj.class_name == log.target:
            return scene.with_placements({obj.id: log.placement})
    return scene


def figure_of(
    scene: Scene,
    title: str,
    labels: SceneLabels,
    target_colours: dict[str, str] | None = None,
) -> tuple[Any, Any]:
    """A figure with the map drawn; the caller lays ``labels`` out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    extent = scene.bounds_max[:2] - scene.bounds_min[:2]
    scale = 8.0 / float(max(extent))
    fig, ax = plt.subplots(figsize=(extent[0] * scale + 1.5, extent[1] * scale + 0.8))
    draw_scene(ax, scene, show_labels=True, show_placements=False, labels=labels,
               target_colours=target_colours)
    ax.set_title(title)
    return fig, ax


def _save(fig: Any, out: str | Path, dpi: int) -> Path:
    """Write ``fig`` in the format of ``out``'s suffix (:func:`slim_fg.figures.save_figure`)."""
    import matplotlib.pyplot as plt

    try:
        return save_figure(fig, out, dpi=dpi, option="--plot", bbox_inches="tight")
    finally:
        plt.close(fig)


def _densify(xy: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    """Points every ``step`` [m] along a polyline (n, 2)."""
    if xy.shape[0] < 2:
        return xy.copy()
    out = [xy[:1]]
    for a, b in itertools.pairwise(xy):
        n = max(int(np.ceil(np.hypot(*(b - a)) / step)), 1)
        out.append(a + (b - a) * np.linspace(0.0, 1.0, n + 1)[1:, None])
    return np.vstack(out)


def draw_path(
    ax: Any,
    log: EpisodeLog | dict[str, Any],
    colour: str = PLOT_PATH_COLOUR,
    label: str | None = None,
    labels: SceneLabels | None = None,
) -> None:
    """Draw one episode's trajectory and numbered view poses on ``ax``.

    With ``labels``, the view numbers join that layout (they sit on their pose unless another
    label or number is there; then beside it, with a leader line) and the other labels keep off
    the path; without, each number sits on its pose.
    """
    data = log.to_json() if isinstance(log, EpisodeLog) else log
    traj = np.asarray(data.get("trajectory") or [], dtype=np.float64).reshape(-1, 3)
    views = np.asarray(data.get("view_poses") or [], dtype=np.float64).reshape(-1, 3)
    if traj.shape[0]:
        ax.plot(traj[:, 0], traj[:, 1], "-", color=colour, linewidth=1.6, zorder=11, label=label)
        if labels is not None:
            labels.avoid(_densify(traj[:, :2], 0.1), PATH_COST, views_too=False)
    for k, (x, y, yaw) in enumerate(views):
        tip = (x + 0.45 * np.cos(yaw), y + 0.45 * np.sin(yaw))
        ax.annotate(
            "",
            xy=tip,
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.4, "shrinkA": 0,
                        "shrinkB": 0},
            zorder=11.5,
        )
        ax.plot(x, y, "o", markersize=3.5, color=colour, zorder=11.6)
        text = ax.text(
            x,
            y,
            str(k + 1),
            fontsize=7,
            color="white",
            ha="center",
            va="center",
            zorder=12,
            bbox={"boxstyle": "circle,pad=0.15", "fc": colour, "ec": "white", "lw": 0.5},
        )
        if labels is not None:
            labels.add(f"view:{k + 1}", text, (float(x), float(y)), "view", leader_zorder=11.55)
            labels.avoid(np.array([[x, y], tip]), MARKER_COST, 3.0)
    target = data.get("target_position")
    if target:
        ax.plot(
            target[0],
            target[1],
            marker="*",
            markersize=16,
            color=SEARCHED_COLOUR,
            markeredgecolor="black",
            zorder=12.5,
            gid="truth",
        )
        if labels is not None:
            labels.avoid(np.array([target[:2]], dtype=np.float64), MARKER_COST, 8.0)


def path_legend_entries(target: str, colour: str = PLOT_PATH_COLOUR) -> list[LegendEntry]:
    """Legend entries for what :func:`draw_path` draws."""
    from matplotlib.lines import Line2D

    return [
        (Line2D([], [], color=colour, linewidth=1.6), "robot path"),
        ((Line2D([], [], marker="o", markersize=11, linestyle="none", color=colour),
          Line2D([], [], marker="$k$", markersize=6, linestyle="none", color="white")),
         "view pose k, in the order visited"),
        (Line2D([], [], marker=r"$\rightarrow$", markersize=10, linestyle="none", color=colour),
         "camera heading at a view pose"),
        (Line2D([], [], marker="*", markersize=14, linestyle="none", markerfacecolor="gold",
                markeredgecolor="black"),
         f"{target}: the searched target\n(where it truly is)"),
    ]


def plot_search(scene: Scene, log: EpisodeLog, out: str | Path, *, dpi: int = 120) -> Path:
    """Write the search path and view poses of one episode on the map (PNG), with a legend."""
    fig, _ax, _labels = search_figure(scene, log)
    return _save(fig, out, dpi)


def search_figure(scene: Scene, log: EpisodeLog) -> tuple[Any, Any, SceneLabels]:
    """The figure :func:`plot_search` writes: (figure, axes, its laid-out labels)."""
    outcome = "found" if log.success else log.termination
    trial = trial_scene(scene, log)
    labels = SceneLabels()
    colours = search_target_colours(trial, log.target)
    fig, ax = figure_of(
        trial,
        f"{log.method}: {log.target} ({outcome}) - {log.views} views, "
        f"{log.search_time_s:.0f} s, {log.path_length_m:.1f} m",
        labels, colours,
    )
    draw_path(ax, log, labels=labels)
    labels.lay_out(ax)
    entries = path_legend_entries(log.target)
    entries += scene_legend_entries(trial, show_placements=False, leaders=bool(labels.leaders),
                                    exclude_targets={log.target}, target_colours=colours)
    add_legend(ax, entries)
    return fig, ax, labels


def class_styles(target_class: str, classes: list[str]) -> dict[str, tuple[str, str]]:
    """One (colour, marker) per class: the target red circles, landmark classes in turn.

    Landmark classes take :data:`LANDMARK_COLOURS` as circles, then the same colours as the other
    :data:`LANDMARK_MARKERS`; the order of ``classes`` decides who gets a style when there are
    more classes than styles, the rest map to (:data:`OTHER_COLOUR`, ``'o'``).
    """
    styles = [(c, m) for m in LANDMARK_MARKERS for c in LANDMARK_COLOURS]
    out: dict[str, tuple[str, str]] = {target_class: (TARGET_COLOUR, "o")}
    for name in classes:
        if name not in out:
            n = len(out) - 1
            out[name] = styles[n] if n < len(styles) else (OTHER_COLOUR, "o")
    return out


def class_colours(target_class: str, classes: list[str]) -> dict[str, str]:
    """The colours of :func:`class_styles`."""
    return {name: colour for name, (colour, _marker) in class_styles(target_class, classes).items()}


def animate_search(
    scene: Scene, log: EpisodeLog, out: str | Path, *, dpi: int = 100, frame_ms: int = 700,
    landmarks: str = "faded",
) -> Path:
    """Write the belief animation (GIF): :func:`slim_fg.search.belief_gif.animate_search`."""
    from slim_fg.search.belief_gif import animate_search as animate

    return animate(scene, log, out, dpi=dpi, frame_ms=frame_ms, landmarks=landmarks)
