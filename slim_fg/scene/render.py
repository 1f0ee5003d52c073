"""Top-down pictures of a scene (matplotlib, Agg backend: no display needed).

Walls dark grey, other obstacles grey, rooms tinted and labelled, furniture as outlined boxes with
their ids, targets as filled stars at their current placement (with ``show_placements`` the
other placements hollow, joined to it by dotted lines), the robot start as a circle (its
footprint) and an arrow (its heading), a 1 m scale bar, and a legend for every marker and line.

Labels never overlap each other: :class:`SceneLabels` places them one by one, in order of
importance, at the first free spot near what they name (deterministic, a few tens of
milliseconds), preferring spots off walls, markers and paths. A label that had to move gets a thin
leader line from what it names to the edge of its box (never through the text). Object and
target labels carry a white halo or box, so they read on any background. The layout can be
computed once and reused (:data:`LabelLayout`), so an animation's frames keep their labels in
place and do not pay for the layout again.
"""


from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.figures import save_figure
from slim_fg.scene.model import Box, Scene, points_in_polygon

#: Final label positions by label key (``room:ID``, ``object:ID``, ``target:ID:K``, ``start``,
#: ``scale``, a caller's own such as ``view:K``): where each text is anchored [m].
LabelLayout = dict[str, tuple[float, float]]

_ROOM_COLOURS = ("#fde9c9", "#d8ecf7", "#dff2d8", "#f3dcef", "#f7f3c6", "#e3e0f7", "#d9f2ee")
#: Target stars and labels (no blue: the search path is blue).
_TARGET_COLOURS = ("#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
WALL_COLOUR = "#3a3a3a"
OBSTACLE_COLOUR = "#9a9a9a"
FURNITURE_FACE = "#c9b79c"
FURNITURE_EDGE = "#5b4a32"
LEADER_COLOUR = "#555555"
#: Markers of the scene (target stars, robot start) [points].
STAR_SIZE = 12
#: Labels lie above everything drawn on the map (beliefs and paths at 11-15): room names, object
#: names, target names; their leader lines just below them.
LABEL_ZORDER = {"room": 16.0, "object": 17.0, "target": 18.0, "leader": 15.9}


def target_colour(k: int) -> str:
    """The colour of the scene's ``k``-th target (its stars and labels)."""
    return _TARGET_COLOURS[k % len(_TARGET_COLOURS)]


def object_label(obj_id: str, class_name: str, sep: str = " ") -> str:
    """The one naming of an object or room on every picture and page: its class, then its id
    in brackets where the id is not just the class (``sofa``; ``tv stand (tv_bench)``,
    ``sink (sink1)``, ``bedroom (bedroom_office)``)."""
    if obj_id == class_name or obj_id == class_name.replace(" ", "_"):
        return class_name
    return f"{class_name}{sep}({obj_id})"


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
    dpi : resolution [dots per inch]; the map is about 10 inches on its long side, the legend
        to its right.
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
    fig.subplots_adjust(left=0.8 / fig.get_figwidth(), right=1.0 - 0.2 / fig.get_figwidth(),
                        bottom=0.5 / fig.get_figheight(), top=1.0 - 0.4 / fig.get_figheight())
    labels = SceneLabels()
    draw_scene(
        ax,
        scene,
        show_labels=show_labels,
        show_placements=show_placements,
        background_map=background_map,
        labels=labels,
    )
    labels.lay_out(ax)
    ax.set_title(title if title is not None else f"{scene.name}  ({scene.source})", fontsize=9)
    add_legend(ax, scene_legend_entries(scene, show_placements=show_placements,
                                        leaders=bool(labels.leaders)))
    try:
        return save_figure(fig, out, dpi=dpi, bbox_inches="tight", pad_inches=0.1)
    finally:
        plt.close(fig)


def draw_scene(
    ax: Any,
    scene: Scene,
    *,
    show_labels: bool = True,
    show_placements: bool = True,
    background_map: str | Path | None = None,
    label_layout: LabelLayout | None = None,
    labels: SceneLabels | None = None,
    target_colours: dict[str, str] | None = None,
) -> LabelLayout:
    """Draw ``scene`` from above onto matplotlib axes ``ax`` (for figures of other stages).

    Sets equal aspect, limits (bounds plus a margin; room below for the scale bar) and axis
    labels. Layers (zorder): background map 0, rooms 1, walls/obstacles 3, furniture 4, targets
    6-7, start pose 9, scale bar 10; draw beliefs or paths at zorder 11-15; the labels lie on top
    (:data:`LABEL_ZORDER`, 16-18). Objects and rooms are named by :func:`object_label`.
    The legend is the caller's: :func:`scene_legend_entries` gives its entries.

    Parameters
    ----------
    ax : a matplotlib ``Axes``, at its final size (labels are laid out in display space).
    scene : the scene.
    show_labels : write object ids, room names and target names.
    show_placements : draw every placement of each target (else only the current one).
    background_map : optional ROS map_server ``.yaml`` drawn underneath.
    label_layout : label positions from an earlier call on an equal figure (skips the layout).
    labels : collect the labels here and leave their layout to the caller (who may add labels
        and points to avoid of its own, then calls :meth:`SceneLabels.lay_out`).
    target_colours : colour of the stars and labels per target class (default: one of
        :func:`target_colour` each); a search picture mutes the targets not searched.

    Returns
    -------
    The label positions (empty without labels, or when ``labels`` is given), for
    ``label_layout`` of the next frame.
    """
    import matplotlib.patheffects as pe
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrow, Polygon

    deferred = labels is not None
    if labels is None:
        labels = SceneLabels()
    lo, hi = scene.bounds_min, scene.bounds_max
    extent = hi[:2] - lo[:2]
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - 0.3, hi[0] + 0.3)
    ax.set_ylim(lo[1] - 0.6, hi[1] + 0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    halo = [pe.withStroke(linewidth=2.2, foreground="white", alpha=0.85)]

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
            labels.add(f"room:{room.id}", ax.text(
                cx,
                cy,
                object_label(room.id, room.class_name, "\n"),
                ha="center",
                va="center",
                fontsize=11,
                color="#6a5a45",
                style="italic",
                zorder=LABEL_ZORDER["room"],
                bbox={"facecolor": "white", "alpha": 0.55, "edgecolor": "none", "pad": 1.5},
            ), (float(cx), float(cy)), "room", region=np.asarray(room.polygon, dtype=np.float64))

    for obstacle in scene.obstacles:
        colour = WALL_COLOUR if obstacle.kind in ("wall", "door_frame") else OBSTACLE_COLOUR
        _polygon(ax, obstacle.box, facecolor=colour, edgecolor=colour, linewidth=0.5, zorder=3)
        labels.avoid(_sample_box(obstacle.box, 0.08), WALL_COST)

    for obj in scene.landmarks():
        _polygon(
            ax,
            obj.box,
            facecolor=FURNITURE_FACE,
            edgecolor=FURNITURE_EDGE,
            linewidth=0.8,
            alpha=0.85,
            zorder=4,
        )
        if show_labels:
            centre = (float(obj.box.center[0]), float(obj.box.center[1]))
            labels.add(f"object:{obj.id}", ax.text(
                *centre,
                object_label(obj.id, obj.class_name, "\n"),
                ha="center",
                va="center",
                fontsize=6.5,
                color="#2b2012",
                zorder=LABEL_ZORDER["object"],
                path_effects=halo,
            ), centre, "object")

    for k, obj in enumerate(scene.targets()):
        colour = (target_colours or {}).get(obj.class_name, target_colour(k))
        centers = np.array([p.center[:2] for p in obj.placements])
        first = centers[obj.placement_index]
        for j, c in enumerate(centers):
            if not show_placements and j != obj.placement_index:
                continue
            if j != obj.placement_index:
                ax.plot(
                    [first[0], c[0]],
                    [first[1], c[1]],
                    color=colour,
                    linewidth=0.8,
                    linestyle=":",
                    zorder=6,
                )
            ax.plot(
                c[0],
                c[1],
                marker="*",
                markersize=STAR_SIZE,
                markerfacecolor=colour if j == obj.placement_index else "white",
                markeredgecolor=colour,
                zorder=7,
                linestyle="none",
            )
            labels.avoid(np.array([c], dtype=np.float64), MARKER_COST, STAR_SIZE / 2)
            if show_labels:
                labels.add(f"target:{obj.id}:{j}", ax.text(
                    c[0],
                    c[1],
                    f"{obj.class_name} {j}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color=colour,
                    zorder=LABEL_ZORDER["target"],
                    fontweight="bold",
                    bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.9,
                          "edgecolor": colour, "linewidth": 0.6},
                ), (float(c[0]), float(c[1])), "target", gap_pt=STAR_SIZE / 2,
                    leader_zorder=LABEL_ZORDER["leader"])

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
    r = scene.robot.radius_m
    ax.add_patch(plt.Circle((x, y), r, fill=False, color="#111111", linewidth=1.0, zorder=9))
    labels.avoid(np.array([[x, y], [x + length * np.cos(yaw), y + length * np.sin(yaw)],
                           [x + 0.5 * length * np.cos(yaw), y + 0.5 * length * np.sin(yaw)]]),
                 MARKER_COST)
    if show_labels:
        labels.add("start", ax.text(x, y, "start", ha="center", va="center", fontsize=7,
                                    zorder=LABEL_ZORDER["object"], path_effects=halo),
                   (float(x), float(y)), "marker", gap_m=r)

    # scale bar: 1 m (or 5 m for big scenes) at the lower left, below the bounds
    bar = 1.0 if max(extent) < 25 else 5.0
    bx, by = lo[0], lo[1] - 0.35
    ax.plot([bx, bx + bar], [by, by], color="black", linewidth=3, solid_capstyle="butt", zorder=10)
    scale_text = ax.text(bx + bar / 2, by + 0.07, f"{bar:g} m", ha="center", va="bottom",
                         fontsize=8, zorder=10)
    labels.add("scale", scale_text, (bx + bar / 2, by + 0.07), "fixed")
    labels.avoid(np.column_stack([np.linspace(bx, bx + bar, 12), np.full(12, by)]), MARKER_COST)
    if deferred:
        return {}
    return labels.lay_out(ax, label_layout)


def _sample_box(box: Box, step: float) -> NDArray[np.float64]:
    """Points on a grid of about ``step`` [m] over a box's footprint (its corners included)."""
    corners = box.footprint_polygon()
    u, v = corners[1] - corners[0], corners[3] - corners[0]
    nu = max(int(np.ceil(np.hypot(*u) / step)), 1)
    nv = max(int(np.ceil(np.hypot(*v) / step)), 1)
    a, b = np.meshgrid(np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1))
    return corners[0] + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v


# --- legend --------------------------------------------------------------------------------
#: One legend entry: a handle (an artist, or a tuple of artists drawn on top of each other) and
#: its text.
LegendEntry = tuple[Any, str]


def add_legend(ax: Any, entries: list[LegendEntry], **kwargs: Any) -> Any:
    """``ax.legend`` of ``entries``, by default outside the axes at the upper right."""
    from matplotlib.legend_handler import HandlerTuple

    options: dict[str, Any] = {
        "loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 7, "title_fontsize": 7,
        "borderaxespad": 0.0, "framealpha": 0.95,
    }
    options.update(kwargs)
    return ax.legend([h for h, _ in entries], [t for _, t in entries],
                     handler_map={tuple: HandlerTuple(ndivide=None)}, **options)


def scene_legend_entries(
    scene: Scene,
    *,
    show_placements: bool = True,
    leaders: bool = True,
    exclude_targets: Collection[str] = (),
    target_colours: dict[str, str] | None = None,
) -> list[LegendEntry]:
    """Legend entries for what :func:`draw_scene` draws (walls, furniture, stars, start, ...).

    ``show_placements`` as given to :func:`draw_scene`: with it, the hollow stars and dotted lines
    of the other placements get an entry (when a target has more than one); ``leaders``: whether
    a leader line was drawn (:attr:`SceneLabels.leaders`); ``exclude_targets``: target classes
    whose star the caller explains itself; ``target_colours`` as given to :func:`draw_scene`.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    entries: list[LegendEntry] = []
    kinds = {o.kind in ("wall", "door_frame") for o in scene.obstacles}
    if True in kinds:
        entries.append((Patch(facecolor=WALL_COLOUR, edgecolor=WALL_COLOUR), "wall"))
    if False in kinds:
        entries.append((Patch(facecolor=OBSTACLE_COLOUR, edgecolor=OBSTACLE_COLOUR),
                        "other obstacle"))
    if scene.landmarks():
        entries.append((Patch(facecolor=FURNITURE_FACE, edgecolor=FURNITURE_EDGE, alpha=0.85),
                        "furniture (landmark)"))
    several = show_placements and any(len(t.placements) > 1 for t in scene.targets())
    for k, obj in enumerate(scene.targets()):
        if obj.class_name in exclude_targets:
            continue
        colour = (target_colours or {}).get(obj.class_name, target_colour(k))
        entries.append((
            Line2D([], [], marker="*", markersize=STAR_SIZE, linestyle="none",
                   markerfacecolor=colour, markeredgecolor=colour),
            f"{obj.class_name} (current placement)" if several else obj.class_name,
        ))
    if several:
        entries.append((
            Line2D([], [], marker="*", markersize=STAR_SIZE, linestyle=":", color="#444444",
                   markerfacecolor="white", markeredgecolor="#444444"),
            "other placement of that target\n(dotted line: to its current one)",
        ))
    entries.append((
        (Line2D([], [], marker="o", markersize=10, linestyle="none", markerfacecolor="none",
                markeredgecolor="#111111"),
         Line2D([], [], marker=r"$\rightarrow$", markersize=9, linestyle="none",
                color="#111111")),
        "robot start (circle: footprint,\narrow: heading)",
    ))
    if leaders:
        entries.append((Line2D([], [], color=LEADER_COLOUR, linewidth=0.6),
                        "leader: label to what it names"))
    return entries


# --- labels --------------------------------------------------------------------------------
#: Costs of a label's spot; the layout takes the cheapest spot where the label overlaps no other
#: label and stays inside the axes. Per point covered of a wall or obstacle (sampled every 8 cm),
#: of a marker (stars, robot start, view poses) and of a path (a caller's, every 10 cm); per
#: typographic point [1/72 in] between the label's box and what it names.
WALL_COST = 0.4
MARKER_COST = 40.0
PATH_COST = 2.0
DISTANCE_COST = 0.05
#: Layout order: the most important labels take the best spots first.
_PRIORITY = {"fixed": -1, "view": 0, "target": 1, "marker": 2, "object": 3, "room": 4}
#: Distances [pt] of the candidate spots from what a label names, and their directions (right,
#: left, above, below first, then the diagonals and between).
_RADII_PT = (0.0, 2.0, 5.0, 9.0, 14.0, 20.0, 28.0, 38.0, 50.0, 65.0, 85.0, 110.0, 140.0, 180.0)
_ANGLES = np.deg2rad([0, 180, 90, 270, 45, 135, 315, 225, 22.5, 157.5, 202.5, 337.5,
                      67.5, 112.5, 247.5, 292.5])
#: Labels keep this far apart [pt]; a leader is drawn when the box is farther than
#: ``LEADER_MIN_PT`` from what it names (beyond the marker's radius, ``gap_pt`` and ``gap_m``).
_LABEL_PAD_PT = 0.75
LEADER_MIN_PT = 2.5


@dataclass
class _Label:
    key: str
    text: Any
    anchor: tuple[float, float]
    kind: str
    region: NDArray[np.float64] | None
    gap_pt: float
    gap_m: float
    leader_zorder: float | None


def label_box(text: Any, renderer: Any) -> NDArray[np.float64]:
    """A text's box in display pixels (x0, y0, x1, y1), its background box included."""
    box = text.get_window_extent(renderer)
    extents = np.array(box.extents, dtype=np.float64)
    patch = text.get_bbox_patch()
    if patch is not None:
        text.update_bbox_position_size(renderer)
        outer = np.array(patch.get_window_extent(renderer).extents, dtype=np.float64)
        extents = np.array([min(extents[0], outer[0]), min(extents[1], outer[1]),
                            max(extents[2], outer[2]), max(extents[3], outer[3])])
    return extents


class SceneLabels:
    """Labels of one picture, laid out together so that none overlaps another.

    Add the labels (:meth:`add`) and the points they should rather not cover (:meth:`avoid`), then
    call :meth:`lay_out` once the axes have their final size and limits. Each label goes, in order
    of its kind (view numbers, targets, markers, furniture, rooms), to the cheapest free spot among
    rings of candidates around what it names (see the ``*_COST`` constants); room labels search
    their room. A moved label gets a leader line, from what it names to the edge of its box.
    """

    def __init__(self) -> None:
        self.labels: list[_Label] = []
        self._avoid: list[tuple[NDArray[np.float64], float, float, bool]] = []
        #: label key -> the leader line drawn for it (after :meth:`lay_out`).
        self.leaders: dict[str, Any] = {}

    def add(
        self,
        key: str,
        text: Any,
        anchor: tuple[float, float],
        kind: str,
        *,
        region: NDArray[np.float64] | None = None,
        gap_pt: float = 0.0,
        gap_m: float = 0.0,
        leader_zorder: float | None = None,
    ) -> None:
        """Add a label.

        Parameters
        ----------
        key : unique key (the layout's key).
        text : the matplotlib ``Text``, centred (``ha``, ``va``) on ``anchor``.
        anchor : what it names, (x, y) in data coordinates [m].
        kind : ``'view'``, ``'target'``, ``'marker'`` (placed beside ``anchor``, never on it unless
            nothing else is free), ``'object'`` (on its anchor if free), ``'room'`` (anywhere
            in ``region``, nearest ``anchor`` first) or ``'fixed'`` (stays where it is; the
            others keep off it).
        region : (k, 2) polygon a room label stays inside [m].
        gap_pt, gap_m : space to keep around ``anchor`` (a marker's radius) [pt] and [m].
        leader_zorder : the leader line's zorder (default just below the text).
        """
        if kind not in _PRIORITY:
            raise ValueError(f"label kind must be one of {sorted(_PRIORITY)}, got {kind!r}")
        self.labels.append(_Label(key, text, (float(anchor[0]), float(anchor[1])), kind,
                                  region, gap_pt, gap_m, leader_zorder))

    def avoid(
        self, points: NDArray[np.float64], cost: float, radius_pt: float = 0.0, *,
        views_too: bool = True,
    ) -> None:
        """Points (n, 2) [m] a label pays ``cost`` for each of to cover (or come within
        ``radius_pt`` of: a marker's size); ``views_too=False``: view numbers need not (a path's
        points: the numbers sit on it by design)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if pts.shape[0]:
            self._avoid.append((pts, float(cost), float(radius_pt), bool(views_too)))

    def lay_out(self, ax: Any, layout: LabelLayout | None = None) -> LabelLayout:
        """Place the labels (or move them to ``layout``), draw the leader lines, return the layout."""
        if not self.labels:
            return {}
        ax.apply_aspect()
        renderer = ax.figure.canvas.get_renderer()
        if layout is None:
            layout = self._place(ax, renderer)
        for lab in self.labels:
            if lab.key in layout:
                lab.text.set_position(layout[lab.key])
        self._draw_leaders(ax, renderer)
        return {lab.key: _position(lab.text) for lab in self.labels}

    # --- internals ---------------------------------------------------------------------------
    def _place(self, ax: Any, renderer: Any) -> LabelLayout:
        to_px = ax.transData.transform
        to_data = ax.transData.inverted().transform
        pt = float(ax.figure.dpi) / 72.0  # pixels per point
        px_per_m = float(abs(to_px((1.0, 0.0))[0] - to_px((0.0, 0.0))[0]))
        pad = _LABEL_PAD_PT * pt
        frame = np.array(ax.bbox.extents, dtype=np.float64) + np.array([1.0, 1.0, -1.0, -1.0])
        if self._avoid:
            points = np.vstack([to_px(a[0]) for a in self._avoid])
            costs = np.concatenate([np.full(a[0].shape[0], a[1]) for a in self._avoid])
            radii = np.concatenate([np.full(a[0].shape[0], a[2] * pt) for a in self._avoid])
            for_views = np.concatenate([np.full(a[0].shape[0], a[3]) for a in self._avoid])
        else:
            points, costs, radii = np.zeros((0, 2)), np.zeros(0), np.zeros(0)
            for_views = np.zeros(0, dtype=bool)
        placed = np.zeros((0, 4))
        layout: LabelLayout = {}
        order = sorted(range(len(self.labels)), key=lambda i: (_PRIORITY[self.labels[i].kind], i))
        for i in order:
            lab = self.labels[i]
            lab.text.set_position(lab.anchor)
            box = label_box(lab.text, renderer)
            anchor = np.asarray(to_px(lab.anchor), dtype=np.float64)
            offset = 0.5 * (box[:2] + box[2:]) - anchor  # box centre relative to the text position
            half = 0.5 * (box[2:] - box[:2]) + pad
            centres = self._candidates(lab, anchor, offset, half, pt, px_per_m, to_px)
            boxes = np.hstack([centres - half, centres + half])
            ok = np.all(boxes[:, :2] >= frame[:2], axis=1) & np.all(boxes[:, 2:] <= frame[2:], axis=1)
            if lab.region is not None:
                region = np.asarray(to_px(lab.region), dtype=np.float64)
                corners = [boxes[:, [0, 1]], boxes[:, [2, 1]], boxes[:, [2, 3]], boxes[:, [0, 3]]]
                for corner in corners:
                    ok &= points_in_polygon(region, corner)
            clash = _overlap_area(boxes, placed)
            free = ok & (clash <= 0.0)
            if lab.region is not None and np.count_nonzero(free) > 400:  # the nearest 400 spots
                near = np.flatnonzero(free)
                keep = near[np.argsort(np.hypot(*(centres[near] - anchor).T), kind="stable")[:400]]
                free = np.zeros_like(free)
                free[keep] = True
            pick = free if free.any() else np.ones_like(free)
            if lab.kind == "view":
                cost = self._cost(lab, boxes, centres, anchor, pick, points[for_views],
                                  costs[for_views], radii[for_views], pt)
            else:
                cost = self._cost(lab, boxes, centres, anchor, pick, points, costs, radii, pt)
            if not free.any():  # nowhere free: least overlap
                cost = cost + 1e4 * (clash + 1e3 * ~ok)
            cost[~pick] = np.inf
            best = int(np.argmin(cost))
            placed = np.vstack([placed, boxes[best]])
            position = to_data(centres[best] - offset)
            layout[lab.key] = (float(position[0]), float(position[1]))
            lab.text.set_position(layout[lab.key])
        return layout

    @staticmethod
    def _candidates(
        lab: _Label,
        anchor: NDArray[np.float64],
        offset: NDArray[np.float64],
        half: NDArray[np.float64],
        pt: float,
        px_per_m: float,
        to_px: Any,
    ) -> NDArray[np.float64]:
        """Box centres to try [px], in order of preference."""
        if lab.kind == "fixed":
            return anchor[None] + offset[None]
        if lab.region is not None:
            region = np.asarray(to_px(lab.region), dtype=np.float64)
            step = 4.0 * pt
            xs = np.arange(region[:, 0].min(), region[:, 0].max() + step, step)
            ys = np.arange(region[:, 1].min(), region[:, 1].max() + step, step)
            gx, gy = np.meshgrid(xs, ys)
            grid = np.column_stack([gx.ravel(), gy.ravel()])
            return np.vstack([anchor[None], grid])
        gap = lab.gap_pt * pt + lab.gap_m * px_per_m
        rings = [
            anchor + np.column_stack([(half[0] + gap + r * pt) * np.cos(_ANGLES),
                                      (half[1] + gap + r * pt) * np.sin(_ANGLES)])
            for r in _RADII_PT
        ]
        first = [anchor[None]] if lab.kind in ("object", "view") else []
        return np.vstack(first + rings)

    @staticmethod
    def _cost(
        lab: _Label,
        boxes: NDArray[np.float64],
        centres: NDArray[np.float64],
        anchor: NDArray[np.float64],
        pick: NDArray[np.bool_],
        points: NDArray[np.float64],
        costs: NDArray[np.float64],
        radii: NDArray[np.float64],
        pt: float,
    ) -> NDArray[np.float64]:
        cost = np.full(boxes.shape[0], np.inf)
        rows = np.flatnonzero(pick)
        if rows.size == 0:
            return cost
        b = boxes[rows]
        outside = np.maximum(np.maximum(b[:, :2] - anchor, anchor - b[:, 2:]), 0.0)
        distance = np.hypot(outside[:, 0], outside[:, 1]) / pt
        total = DISTANCE_COST * distance + 0.002 * np.hypot(*(centres[rows] - anchor).T) / pt
        if points.shape[0]:
            lo, hi = b[:, :2].min(axis=0), b[:, 2:].max(axis=0)
            near = (np.all(points + radii[:, None] >= lo, axis=1)
                    & np.all(points - radii[:, None] <= hi, axis=1))
            if lab.kind == "view":  # its own pose is under it by design
                near &= np.hypot(*(points - anchor).T) > 1.0
            p, c, r = points[near], costs[near], radii[near]
            if p.shape[0]:
                inside = ((p[None, :, 0] + r >= b[:, None, 0]) & (p[None, :, 0] - r <= b[:, None, 2])
                          & (p[None, :, 1] + r >= b[:, None, 1])
                          & (p[None, :, 1] - r <= b[:, None, 3]))
                total = total + inside @ c
        cost[rows] = total
        return cost

    def _draw_leaders(self, ax: Any, renderer: Any) -> None:
        to_px = ax.transData.transform
        to_data = ax.transData.inverted().transform
        pt = float(ax.figure.dpi) / 72.0
        px_per_m = float(abs(to_px((1.0, 0.0))[0] - to_px((0.0, 0.0))[0]))
        for line in self.leaders.values():
            line.remove()
        self.leaders = {}
        for lab in self.labels:
            if lab.kind in ("room", "fixed"):
                continue
            box = label_box(lab.text, renderer)
            anchor = np.asarray(to_px(lab.anchor), dtype=np.float64)
            outside = np.maximum(np.maximum(box[:2] - anchor, anchor - box[2:]), 0.0)
            gap = lab.gap_pt * pt + lab.gap_m * px_per_m  # beside its marker: no leader
            if float(np.hypot(*outside)) <= gap + LEADER_MIN_PT * pt:
                continue
            edge = _towards_box_edge(box, anchor)
            a, e = to_data(anchor), to_data(edge)
            zorder = lab.leader_zorder if lab.leader_zorder is not None else lab.text.get_zorder() - 0.05
            (line,) = ax.plot([a[0], e[0]], [a[1], e[1]], color=LEADER_COLOUR, linewidth=0.6,
                              zorder=zorder, solid_capstyle="butt")
            line.set_gid(f"leader:{lab.key}")
            self.leaders[lab.key] = line


def _position(text: Any) -> tuple[float, float]:
    x, y = text.get_position()
    return float(x), float(y)


def _overlap_area(boxes: NDArray[np.float64], placed: NDArray[np.float64]) -> NDArray[np.float64]:
    """Summed overlap area [px^2] of each of ``boxes`` (m, 4) with the ``placed`` ones (p, 4)."""
    if placed.shape[0] == 0:
        return np.zeros(boxes.shape[0])
    w = np.minimum(boxes[:, None, 2], placed[None, :, 2]) - np.maximum(boxes[:, None, 0], placed[None, :, 0])
    h = np.minimum(boxes[:, None, 3], placed[None, :, 3]) - np.maximum(boxes[:, None, 1], placed[None, :, 1])
    return np.sum(np.maximum(w, 0.0) * np.maximum(h, 0.0), axis=1)


def _towards_box_edge(box: NDArray[np.float64], point: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where the segment from ``point`` (outside ``box``) to the box's centre meets its edge."""
    centre = 0.5 * (box[:2] + box[2:])
    half = 0.5 * (box[2:] - box[:2])
    d = point - centre
    with np.errstate(divide="ignore"):
        t = np.min(np.where(np.abs(d) > 0, half / np.abs(d), np.inf))
    return np.asarray(centre + d * min(float(t), 1.0), dtype=np.float64)
