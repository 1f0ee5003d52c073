"""Pictures of a search: the path and view poses on the map, and an animation of the beliefs.

Input: a :class:`~slim_fg.scene.model.Scene` and an :class:`~slim_fg.search.episode.EpisodeLog`
(with snapshots for the animation). Output: a PNG (the paper's search-path figure) or a GIF
(the paper's belief-update figure). Files are written atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.io_utils import atomic_write
from slim_fg.scene.model import Scene
from slim_fg.search.episode import EpisodeLog

#: Colour of the target's particles.
TARGET_COLOUR = "tab:red"
#: Landmark classes get their own colours from this qualitative palette (tab20 without its reds,
#: which belong to the target); classes beyond it share :data:`OTHER_COLOUR`.
LANDMARK_PALETTE = "tab20"
OTHER_COLOUR = "#8c8c8c"


def _trial_scene(scene: Scene, log: EpisodeLog) -> Scene:
    """The scene with the episode's target at the episode's placement."""
    for obj in scene.targets():
        if obj.class_name == log.target:
            return scene.with_placements({obj.id: log.placement})
    return scene


def _figure(
    scene: Scene, title: str, label_layout: dict[str, tuple[float, float]] | None = None
) -> tuple[Any, Any, dict[str, tuple[float, float]]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from slim_fg.scene.render import draw_scene

    extent = scene.bounds_max[:2] - scene.bounds_min[:2]
    scale = 8.0 / float(max(extent))
    fig, ax = plt.subplots(figsize=(extent[0] * scale + 1.5, extent[1] * scale + 0.8))
    layout = draw_scene(ax, scene, show_labels=True, show_placements=False,
                        label_layout=label_layout)
    ax.set_title(title)
    return fig, ax, layout


def _save(fig: Any, out: str | Path, dpi: int) -> Path:
    import matplotlib.pyplot as plt

    path = Path(out)
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return path


def draw_path(
    ax: Any, log: EpisodeLog | dict[str, Any], colour: str = "tab:blue", label: str | None = None
) -> None:
    """Draw one episode's trajectory and numbered view poses on ``ax``."""
    data = log.to_json() if isinstance(log, EpisodeLog) else log
    traj = np.asarray(data.get("trajectory") or [], dtype=np.float64).reshape(-1, 3)
    views = np.asarray(data.get("view_poses") or [], dtype=np.float64).reshape(-1, 3)
    if traj.shape[0]:
        ax.plot(traj[:, 0], traj[:, 1], "-", color=colour, linewidth=1.6, zorder=11, label=label)
    for k, (x, y, yaw) in enumerate(views):
        ax.annotate(
            "",
            xy=(x + 0.45 * np.cos(yaw), y + 0.45 * np.sin(yaw)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.4},
            zorder=7,
        )
        ax.text(
            x,
            y,
            str(k + 1),
            fontsize=7,
            color="white",
            ha="center",
            va="center",
            zorder=8,
            bbox={"boxstyle": "circle,pad=0.15", "fc": colour, "ec": "none"},
        )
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


def plot_search(scene: Scene, log: EpisodeLog, out: str | Path, *, dpi: int = 120) -> Path:
    """Write the search path and view poses of one episode on the map (PNG)."""
    outcome = "found" if log.success else log.termination
    fig, ax, _layout = _figure(
        _trial_scene(scene, log),
        f"{log.method}: {log.target} ({outcome}) - {log.views} views, "
        f"{log.search_time_s:.0f} s, {log.path_length_m:.1f} m",
    )
    draw_path(ax, log)
    return _save(fig, out, dpi)


def class_colours(target_class: str, classes: list[str]) -> dict[str, Any]:
    """One colour per class: the target red, landmark classes from :data:`LANDMARK_PALETTE`.

    The order of ``classes`` decides who gets a colour when there are more classes than colours;
    the rest map to :data:`OTHER_COLOUR`.
    """
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap(LANDMARK_PALETTE)
    palette = [cmap(k) for k in range(cmap.N) if k not in (6, 7)]  # 6, 7: tab20's reds
    out: dict[str, Any] = {target_class: TARGET_COLOUR}
    for name in classes:
        if name not in out:
            n = len(out) - 1
            out[name] = palette[n] if n < len(palette) else OTHER_COLOUR
    return out


def animate_search(
    scene: Scene, log: EpisodeLog, out: str | Path, *, dpi: int = 80, frame_ms: int = 700
) -> Path:
    """Write a GIF with one frame per belief update: particles of target and landmarks.

    Every class has its own colour (:func:`class_colours`), the same in every frame, and every
    frame carries the same legend (one entry per class; the target first). Labels keep their
    places from frame to frame.
    """
    if not log.snapshots:
        raise ValueError("the episode has no belief snapshots; run it with record_beliefs=True")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from PIL import Image

    names = list(log.snapshots[0].positions)
    ids = {o.id: o.class_name for o in scene.objects}
    class_of = {name: ids.get(name, name.replace("_", " ")) for name in names}
    class_of[names[0]] = log.target
    colours = class_colours(log.target, [class_of[n] for n in names[1:]])
    legend = [
        Line2D([], [], marker="o", linestyle="none", markersize=6, color=colour,
               label=f"{name} (target)" if name == log.target else name)
        for name, colour in colours.items() if colour != OTHER_COLOUR
    ]
    if OTHER_COLOUR in colours.values():
        legend.append(Line2D([], [], marker="o", linestyle="none", markersize=6,
                             color=OTHER_COLOUR, label="other landmarks"))
    trial = _trial_scene(scene, log)
    layout: dict[str, tuple[float, float]] | None = None
    frames: list[Image.Image] = []
    for k, snap in enumerate(log.snapshots):
        fig, ax, layout = _figure(
            trial, f"{log.method}: belief after observation {k} (target {log.target})", layout
        )
        for n, name in enumerate(names):
            pos, w = snap.positions[name], snap.weights[name]
            is_target = n == 0
            size = 4.0 + 400.0 * w / max(float(w.max()), 1e-12) * (1.0 if is_target else 0.3)
            ax.scatter(
                pos[:, 0],
                pos[:, 1],
                s=size,
                color=colours[class_of[name]],
                alpha=0.6,
                linewidths=0,
                zorder=12 if is_target else 11,
            )
        x, y, yaw = snap.robot_pose
        ax.annotate(
            "",
            xy=(x + 0.6 * np.cos(yaw), y + 0.6 * np.sin(yaw)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 2},
            zorder=9,
        )
        ax.legend(handles=legend, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7,
                  title="particles", title_fontsize=7)
        fig.canvas.draw()
        frames.append(
            Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).convert(
                "P", palette=Image.Palette.ADAPTIVE
            )
        )
        plt.close(fig)
    path = Path(out)
    with atomic_write(path, "wb") as handle:
        frames[0].save(
            handle, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0
        )
    return path
