"""Top-down pictures of a scene (matplotlib, Agg backend: no display needed).

Walls dark grey, other obstacles grey, rooms tinted and labelled, furniture as outlined boxes with
their ids, targets as filled markers at every alternative placement (placement 0 filled, the
others hollow, joined to it by thin lines), the robot start as an arrow, and a 1 m scale bar.

Labels do not overlap: adjustText moves them apart (with a thin leader line to what they name
when one had to move). The layout can be computed once and reused (:class:`LabelLayout`), so an
animation's frames keep their labels in place and do not pay for the layout again.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.io_utils import atomic_write
from slim_fg.scene.model import Box, Scene

#: Final label positions by label key (``room:ID``, ``object:ID``, ``target:ID:K``, ``start``).
LabelLayout = dict[str, tuple[float, float]]

_ROOM_COLOURS = ("#fde9c9", "#d8ecf7", "#dff2d8", "#f3dcef", "#f7f3c6", "#e3e0f7", "#d9f2ee")
_TARGET_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")


def _polygon(ax: Any, box: Box, **kwargs: Any) -> None:
    from matplotlib.patches import Polygon

    ax.add_patch(Polygon(box.footprint_polygon(), closed=True, **kwargs))


def render_scene(
    scene: Scene,
    out: str | Path,
    *,
    dpi: int = 120,
    show_labels: bool = True,
    show_placements: bool = True,
    background_map: str | Path | None = None,
    title: str | None = None,
) -> Path:
    """Draw ``scene`` from above and write a PNG atomically.

    Parameters
    ----------
    scene : the scene.
    out : output ``.png`` path.
    dpi : resolution [dots per inch]; the figure is about 10 inches on its long side.
    show_labels : write object ids and room names.
    show_placements : draw every placement of each target (else only the current one).
    background_map : optional ROS map_server ``.yaml``; its image is drawn underneath (to check a
        scene against the map it was made from).
    title : figure title (default: the scene name and source).

    Returns
    -------
    The path written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    extent = scene.bounds_max[:2] - scene.bounds_min[:2]
    scale = 10.0 / max(extent)
    fig, ax = plt.subplots(
        figsize=(max(extent[0] * scale, 4.0) + 1.0, max(extent[1] * scale, 4.0) + 0.6)
    )
    draw_scene(
        ax,
        scene,
        show_labels=show_labels,
        show_placements=show_placements,
        background_map=background_map,
    )
    ax.set_title(title if title is not None else f"{scene.name}  ({scene.source})", fontsize=9)
    fig.tight_layout()
    target = Path(out)
    try:
        with atomic_write(target, "wb") as handle:
            fig.savefig(handle, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return target


def draw_scene(
    ax: Any,
    scene: Scene,
    *,
    show_labels: bool = True,
    show_placements: bool = True,
    background_map: str | Path | None = None,
    label_layout: LabelLayout | None = None,
) -> LabelLayout:
    """Draw ``scene`` from above onto matplotlib axes ``ax`` (for figures of other stages).

    Sets equal aspect, limits (bounds plus a margin; room below for the scale bar) and axis
    labels. Layers (zorder): background map 0, rooms 1, walls/obstacles 3, furniture 4-5, room
    labels 6, targets 6-8, start pose 9, scale bar 10; draw beliefs or paths at zorder >= 11.

    Parameters
    ----------
    ax : a matplotlib ``Axes``.
    scene : the scene.
    show_labels : write object ids, room names and target names.
    show_placements : draw every placement of each target (else only the current one).
    background_map : optional ROS map_server ``.yaml`` drawn underneath.
    label_layout : label positions from an earlier call on an equal figure (skips the layout).

    Returns
    -------
    The label positions (empty without labels), for ``label_layout`` of the next frame.
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrow, Polygon

    lo, hi = scene.bounds_min, scene.bounds_max
    extent = hi[:2] - lo[:2]
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - 0.3, hi[0] + 0.3)
    ax.set_ylim(lo[1] - 0.6, hi[1] + 0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    labels: list[tuple[str, Any]] = []  # (key, Text) to lay out at the end
    anchors: list[tuple[float, float]] = []  # points labels must not cover

    if background_map is not None:
        from slim_fg.scene.occupancy import read_occupancy_map

        grid = read_occupancy_map(background_map)
        ax.imshow(
            grid.image,
            cmap="gray",
            vmin=0,
            vmax=255,
            origin="upper",
            alpha=0.6,
            zorder=0,
            extent=(
                grid.origin[0],
                grid.origin[0] + grid.image.shape[1] * grid.resolution,
                grid.origin[1],
                grid.origin[1] + grid.image.shape[0] * grid.resolution,
            ),
        )

    for k, room in enumerate(scene.rooms):
        ax.add_patch(
            Polygon(
                room.polygon,
                closed=True,
                facecolor=_ROOM_COLOURS[k % len(_ROOM_COLOURS)],
                edgecolor="none",
                alpha=0.55 if background_map else 1.0,
                zorder=1,
            )
        )
        if show_labels:
            cx, cy = room.centroid
            labels.append((f"room:{room.id}", ax.text(
                cx,
                cy,
                f"{room.class_name}\n({room.id})"
                if room.id != room.class_name.replace(" ", "_")
                else room.class_name,
                ha="center",
                va="center",
                fontsize=11,
                color="#6a5a45",
                style="italic",
                zorder=6,
                bbox={"facecolor": "white", "alpha": 0.55, "edgecolor": "none", "pad": 1.5},
            )))

    for obstacle in scene.obstacles:
        colour = "#3a3a3a" if obstacle.kind in ("wall", "door_frame") else "#9a9a9a"
        _polygon(ax, obstacle.box, facecolor=colour, edgecolor=colour, linewidth=0.5, zorder=3)

    for obj in scene.landmarks():
        _polygon(
            ax,
            obj.box,
            facecolor="#c9b79c",
            edgecolor="#5b4a32",
            linewidth=0.8,
            alpha=0.85,
            zorder=4,
        )
        anchors.append((float(obj.box.center[0]), float(obj.box.center[1])))
        if show_labels:
            labels.append((f"object:{obj.id}", ax.text(
                obj.box.center[0],
                obj.box.center[1],
                obj.id.replace("_", " "),
                ha="center",
                va="center",
                fontsize=6.5,
                color="#2b2012",
                zorder=5,
                clip_on=True,
            )))

    for k, obj in enumerate(scene.targets()):
        colour = _TARGET_COLOURS[k % len(_TARGET_COLOURS)]
        centers = np.array([p.center[:2] for p in obj.placements])
        first = centers[obj.placement_index]
        for j, c in enumerate(centers):
            if not show_placements and j != obj.placement_index:
                continue
            ax.plot(
                [first[0], c[0]],
                [first[1], c[1]],
                color=colour,
                linewidth=0.6,
                linestyle=":",
                zorder=6,
            )
            ax.plot(
                c[0],
                c[1],
                marker="*",
                markersize=12,
                markerfacecolor=colour if j == obj.placement_index else "white",
                markeredgecolor=colour,
                zorder=7,
                linestyle="none",
            )
            anchors.append((float(c[0]), float(c[1])))
            if show_labels:
                labels.append((f"target:{obj.id}:{j}", ax.text(
                    c[0],
                    c[1],
                    f"{obj.class_name} {j}",
                    ha="left",
                    va="bottom",
                    fontsize=7,
                    color=colour,
                    zorder=8,
                    fontweight="bold",
                )))

    x, y, yaw = scene.start_pose
    length = 0.6
    ax.add_patch(
        FancyArrow(
            x,
            y,
            length * np.cos(yaw),
            length * np.sin(yaw),
            width=0.08,
            head_width=0.25,
            head_length=0.2,
            color="#111111",
            zorder=9,
        )
    )
    ax.add_patch(
        plt.Circle(
            (x, y), scene.robot.radius_m, fill=False, color="#111111", linewidth=1.0, zorder=9
        )
    )
    anchors.append((float(x), float(y)))
    if show_labels:
        r = scene.robot.radius_m
        labels.append(("start", ax.text(x - r, y - r, "start", ha="right", va="top", fontsize=7,
                                        zorder=9)))

    # scale bar: 1 m (or 5 m for big scenes) at the lower left, below the bounds
    bar = 1.0 if max(extent) < 25 else 5.0
    bx, by = lo[0], lo[1] - 0.35
    ax.plot([bx, bx + bar], [by, by], color="black", linewidth=3, solid_capstyle="butt", zorder=10)
    ax.text(bx + bar / 2, by + 0.07, f"{bar:g} m", ha="center", va="bottom", fontsize=8, zorder=10)
    return _lay_out(ax, labels, anchors, label_layout)


#: Time limit of one adjustText layout [s] (the VirtualHome homes take ~1 s).
LAYOUT_TIME_S = 3.0


def _lay_out(
    ax: Any,
    labels: list[tuple[str, Any]],
    anchors: list[tuple[float, float]],
    layout: LabelLayout | None,
) -> LabelLayout:
    """Move ``labels`` apart (adjustText) or to ``layout``; draw leader lines; return positions."""
    if not labels:
        return {}
    def where(text: Any) -> tuple[float, float]:
        x, y = text.get_position()
        return float(x), float(y)

    origins = {key: where(text) for key, text in labels}
    if layout is None:
        from adjustText import adjust_text

        pts = np.array(anchors, dtype=np.float64).reshape(-1, 2)
        adjust_text(
            [text for _key, text in labels],
            x=pts[:, 0],
            y=pts[:, 1],
            ax=ax,
            time_lim=LAYOUT_TIME_S,
            expand=(1.1, 1.25),
            force_text=(0.2, 0.4),
            only_move={"text": "xy", "static": "xy", "explode": "xy", "pull": "xy"},
        )
        layout = {key: where(text) for key, text in labels}
    for key, text in labels:
        if key not in layout:
            continue
        new = layout[key]
        text.set_position(new)
        old = origins[key]
        if np.hypot(new[0] - old[0], new[1] - old[1]) > 0.15 and not key.startswith("room:"):
            ax.plot([old[0], new[0]], [old[1], new[1]], color="#777777", linewidth=0.5,
                    zorder=text.get_zorder() - 0.5)
    return layout
