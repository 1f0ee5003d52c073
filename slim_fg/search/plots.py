"""Pictures of a search: the path and view poses on the map, and an animation of the beliefs.

Input: a :class:`~slim_fg.scene.model.Scene` and an :class:`~slim_fg.search.episode.EpisodeLog`
(with snapshots for the animation). Output: a PNG (the paper's search-path figure) or a GIF
(the paper's belief-update figure). Files are written atomically.

The path figure: the map (:func:`slim_fg.scene.render.draw_scene`), the robot's path, every view
pose as a numbered circle with an arrow along the camera's heading, the searched target's true
position as a gold star, and a legend for every marker and line. Labels (the scene's and the
view numbers) never overlap each other (:class:`~slim_fg.scene.render.SceneLabels`).

The belief animation, one frame per belief update, draws what the service's live page draws:
the particles of every landmark class (one colour and marker per class) and, on top, the
target's; the target's GMM that the next planning step fitted (2-sigma ellipses); the path so
far, the pose the observation was made from with its view cone, and the planned next view
pose with the path there. Two legends, the same in every frame: the particle classes and the
search's symbols.
"""

from __future__ import annotations

import io
import itertools
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.figures import save_figure
from slim_fg.io_utils import atomic_write
from slim_fg.scene.model import Scene
from slim_fg.scene.render import (
    MARKER_COST,
    PATH_COST,
    LabelLayout,
    LegendEntry,
    SceneLabels,
    add_legend,
    draw_scene,
    scene_legend_entries,
)
from slim_fg.search.episode import BeliefSnapshot, EpisodeLog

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


def _trial_scene(scene: Scene, log: EpisodeLog) -> Scene:
    """The scene with the episode's target at the episode's placement."""
    for obj in scene.targets():
        if obj.class_name == log.target:
            return scene.with_placements({obj.id: log.placement})
    return scene


def _figure(
    scene: Scene,
    title: str,
    label_layout: LabelLayout | None = None,
    labels: SceneLabels | None = None,
) -> tuple[Any, Any, LabelLayout]:
    """A figure with the map drawn; with ``labels`` the caller lays the labels out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    extent = scene.bounds_max[:2] - scene.bounds_min[:2]
    scale = 8.0 / float(max(extent))
    fig, ax = plt.subplots(figsize=(extent[0] * scale + 1.5, extent[1] * scale + 0.8))
    layout = draw_scene(ax, scene, show_labels=True, show_placements=False,
                        label_layout=label_layout, labels=labels)
    ax.set_title(title)
    return fig, ax, layout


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
            color="gold",
            markeredgecolor="black",
            zorder=9,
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
    trial = _trial_scene(scene, log)
    labels = SceneLabels()
    fig, ax, _layout = _figure(
        trial,
        f"{log.method}: {log.target} ({outcome}) - {log.views} views, "
        f"{log.search_time_s:.0f} s, {log.path_length_m:.1f} m",
        labels=labels,
    )
    draw_path(ax, log, labels=labels)
    labels.lay_out(ax)
    entries = path_legend_entries(log.target)
    entries += scene_legend_entries(trial, show_placements=False, leaders=bool(labels.leaders),
                                    exclude_targets={log.target})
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


def _gmm_ellipses(ax: Any, gmm: Any, zorder: float) -> None:
    """2-sigma ellipses of the xy marginals of a GMM's components (line width by weight)."""
    from matplotlib.patches import Ellipse

    for mean, cov, w in zip(gmm.means, gmm.covariances, gmm.weights, strict=True):
        vals, vecs = np.linalg.eigh(np.asarray(cov, dtype=np.float64)[:2, :2])
        vals = np.maximum(vals, 1e-9)
        angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
        ax.add_patch(Ellipse(
            (float(mean[0]), float(mean[1])), 4.0 * np.sqrt(vals[1]), 4.0 * np.sqrt(vals[0]),
            angle=angle, fill=False, edgecolor=GMM_COLOUR, linewidth=1.0 + 2.0 * float(w),
            zorder=zorder, gid="gmm",
        ))


def _view_cone(
    ax: Any, pose: tuple[float, float, float], hfov: float, near: float, far: float
) -> None:
    """The horizontal view cone from ``pose`` (x, y, yaw): hfov wide, from near to far [m]."""
    from matplotlib.patches import Wedge

    x, y, yaw = pose
    half = np.degrees(hfov) / 2.0
    arc = ((x, y), far, np.degrees(yaw) - half, np.degrees(yaw) + half)
    ax.add_patch(Wedge(*arc, width=far - near, facecolor=VIEW_COLOUR, alpha=0.22,
                       edgecolor="none", zorder=10.5, gid="view-cone"))  # under the particles
    ax.add_patch(Wedge(*arc, width=far - near, fill=False, edgecolor=VIEW_COLOUR, linewidth=1.6,
                       zorder=14, gid="view-cone-edge"))  # its outline over them


def _pose_marker(ax: Any, pose: Any, *, zorder: float, gid: str, **style: Any) -> None:
    """A triangle at (x, y) pointing along yaw."""
    x, y, yaw = (float(v) for v in pose[:3])
    ax.plot(x, y, marker=(3, 0, np.degrees(yaw) - 90.0), linestyle="none", zorder=zorder,
            gid=gid, **style)


def _draw_search_state(
    ax: Any, scene: Scene, log: EpisodeLog, k: int, cone_range: tuple[float, float]
) -> None:
    """Path so far, earlier views, the observing pose and its cone, the next view, the GMM."""
    from matplotlib.patches import FancyArrow

    snap = log.snapshots[k]
    traj = np.asarray(log.trajectory, dtype=np.float64).reshape(-1, 3)
    done = traj[: snap.trajectory_len]
    if done.shape[0] > 1:
        ax.plot(done[:, 0], done[:, 1], "-", color=PATH_COLOUR, linewidth=1.8, zorder=14,
                gid="path")
    for pose in log.view_poses[: max(k - 1, 0)]:
        _pose_marker(ax, pose, zorder=14.5, gid="earlier-view", markersize=8, color=PATH_COLOUR,
                     markeredgecolor="white", markeredgewidth=0.6)
    _view_cone(ax, snap.robot_pose, float(scene.sensor.hfov_rad), *cone_range)
    x, y, yaw = snap.robot_pose
    ax.add_patch(FancyArrow(x, y, 0.6 * np.cos(yaw), 0.6 * np.sin(yaw), width=0.09,
                            head_width=0.3, head_length=0.24, facecolor="black",
                            edgecolor="white", linewidth=0.8, zorder=15, gid="robot"))
    if k < len(log.view_poses) and k + 1 < len(log.snapshots):
        ahead = traj[snap.trajectory_len - 1 : log.snapshots[k + 1].trajectory_len]
        ax.plot(ahead[:, 0], ahead[:, 1], "--", color=VIEW_COLOUR, linewidth=1.6, zorder=14,
                gid="next-path")
        _pose_marker(ax, log.view_poses[k], zorder=14.6, gid="next-view", markersize=9,
                     markerfacecolor="white", markeredgecolor=VIEW_COLOUR, markeredgewidth=1.8)
    target_name = next(iter(snap.positions))
    if target_name in snap.gmms:
        _gmm_ellipses(ax, snap.gmms[target_name], zorder=13.5)
    if k == len(log.snapshots) - 1 and log.success and log.target_position:
        tx, ty = log.target_position[:2]
        ax.plot(tx, ty, "o", markersize=16, markerfacecolor="none", markeredgecolor=VIEW_COLOUR,
                markeredgewidth=2.5, zorder=15, gid="found")


def _search_legend_entries(log: EpisodeLog) -> list[LegendEntry]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    entries: list[LegendEntry] = [
        (Line2D([], [], color=PATH_COLOUR, linewidth=1.8), "robot path so far"),
        (Line2D([], [], marker=r"$\rightarrow$", markersize=11, linestyle="none", color="black"),
         "robot now (arrow: heading)"),
        (Patch(facecolor=(0.17, 0.63, 0.17, 0.22), edgecolor=VIEW_COLOUR, linewidth=1.6),
         f"its view cone (range for a {log.target})"),
        (Line2D([], [], marker=(3, 0, -90), markersize=8, linestyle="none", color=PATH_COLOUR),
         "earlier view poses"),
        (Line2D([], [], marker=(3, 0, -90), markersize=9, linestyle="--", color=VIEW_COLOUR,
                markerfacecolor="white", markeredgecolor=VIEW_COLOUR, markeredgewidth=1.8),
         "next view pose (planned)\nand the path there"),
        (Line2D([], [], color=GMM_COLOUR, linewidth=2.0),
         "target GMM fitted to this belief\n(2-sigma ellipses; width: weight)"),
    ]
    if log.success:
        entries.append((Line2D([], [], marker="o", markersize=11, linestyle="none",
                               markerfacecolor="none", markeredgecolor=VIEW_COLOUR,
                               markeredgewidth=2.5), "found here (last frame)"))
    return entries


def _cone_range(scene: Scene, target: str) -> tuple[float, float]:
    """The detector's range [m] for the target's size class: (near, far)."""
    from slim_fg.vocabulary import load_vocabulary

    try:
        size_class = load_vocabulary().get(target).size_class
        far = scene.sensor.range_for(size_class)
    except (KeyError, ValueError):
        far = max(scene.sensor.range_by_size_m.values())
    return float(scene.sensor.min_range_m), float(far)


def _frame_title(log: EpisodeLog, k: int) -> str:
    where = "start" if k == 0 else f"view pose {k}"
    return (f"{log.method}: belief after observation {k} of {len(log.snapshots) - 1} "
            f"({where}; target {log.target})")


def animate_search(
    scene: Scene, log: EpisodeLog, out: str | Path, *, dpi: int = 100, frame_ms: int = 700
) -> Path:
    """Write a GIF with one frame per belief update (see the module's docstring).

    Every class has its own colour and marker (:func:`class_styles`), the same in every frame;
    the target's particles lie on top of the landmarks'. Every frame carries the same two
    legends: the particle classes (the target first) and the search's symbols. Labels keep their
    places from frame to frame, and every frame has the same size.
    """
    if not log.snapshots:
        raise ValueError("the episode has no belief snapshots; run it with record_beliefs=True")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.transforms import Bbox
    from PIL import Image

    names = list(log.snapshots[0].positions)
    ids = {o.id: o.class_name for o in scene.objects}
    class_of = {name: ids.get(name, name.replace("_", " ")) for name in names}
    class_of[names[0]] = log.target
    styles = class_styles(log.target, [class_of[n] for n in names[1:]])
    particle_entries: list[LegendEntry] = [
        (Line2D([], [], marker=marker, linestyle="none", markersize=6, color=colour),
         f"{name} (target)" if name == log.target else name)
        for name, (colour, marker) in styles.items() if colour != OTHER_COLOUR
    ]
    if any(colour == OTHER_COLOUR for colour, _m in styles.values()):
        particle_entries.append((Line2D([], [], marker="o", linestyle="none", markersize=6,
                                        color=OTHER_COLOUR), "other landmarks"))
    trial = _trial_scene(scene, log)
    cone_range = _cone_range(trial, log.target)
    layout: LabelLayout | None = None
    bbox: Any = None
    frames: list[Image.Image] = []
    for k, snap in enumerate(log.snapshots):
        labels = SceneLabels()
        fig, ax, _ = _figure(trial, _frame_title(log, k), labels=labels)
        layout = labels.lay_out(ax, layout)
        _draw_particles(ax, snap, names, class_of, styles)
        _draw_search_state(ax, trial, log, k, cone_range)
        first = add_legend(ax, particle_entries, title="particles (size: weight)")
        ax.add_artist(first)
        renderer = fig.canvas.get_renderer()
        below = ax.transAxes.inverted().transform(first.get_window_extent(renderer))[0, 1]
        search = _search_legend_entries(log) + scene_legend_entries(
            trial, show_placements=False, leaders=bool(labels.leaders)
        )
        add_legend(ax, search, title="search", bbox_to_anchor=(1.01, float(below) - 0.02))
        if bbox is None:  # every frame cut to frame 0's box: equal sizes, nothing jumps
            fig.canvas.draw()
            tight = fig.get_tightbbox(fig.canvas.get_renderer())
            bbox = Bbox.from_extents(tight.x0 - 0.15, tight.y0 - 0.15, tight.x1 + 0.3,
                                     tight.y1 + 0.15)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=dpi, bbox_inches=bbox,
                    pil_kwargs={"compress_level": 1})
        plt.close(fig)
        buffer.seek(0)
        with Image.open(buffer) as image:
            frames.append(image.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE))
    path = Path(out)
    with atomic_write(path, "wb") as handle:
        frames[0].save(
            handle, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0
        )
    return path


def _draw_particles(
    ax: Any,
    snap: BeliefSnapshot,
    names: list[str],
    class_of: dict[str, str],
    styles: dict[str, tuple[str, str]],
) -> None:
    """Landmark particles (zorder 11), then the target's on top (zorder 13)."""
    for n, name in enumerate(names):
        pos, w = snap.positions[name], snap.weights[name]
        is_target = n == 0
        colour, marker = styles[class_of[name]]
        size = (6.0 + 250.0 * w / max(float(w.max()), 1e-12) if is_target
                else 3.0 + 45.0 * w / max(float(w.max()), 1e-12))
        ax.scatter(
            pos[:, 0],
            pos[:, 1],
            s=size,
            color=colour,
            marker=marker,
            alpha=0.75 if is_target else 0.55,
            linewidths=0,
            zorder=13 if is_target else 11,
            gid="particles:target" if is_target else f"particles:{name}",
        )
