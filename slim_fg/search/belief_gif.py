"""The belief animation of a search (``slim-fg search --gif``): one frame per belief update.

Input: a :class:`~slim_fg.scene.model.Scene` and an :class:`~slim_fg.search.episode.EpisodeLog`
recorded with snapshots. Output: a GIF, written atomically.

Each frame is drawn as a person reads it, from the bottom up:

* the map (:func:`slim_fg.scene.render.draw_scene`); the targets not searched in grey, the
  searched one as a gold star where it truly is (a simulation knows);
* the landmarks' particles, faded by default (``landmarks="faded"``; ``"off"`` leaves them out,
  ``"full"`` draws them as strongly as the target's), one colour and marker per class;
* the target's particles on top, in red (no other mark is red): filled dots on furniture tops,
  rings on the floor. The floor rings are the resting lattice's floor points: the target's
  belief lives on where an object can rest (furniture tops and the free floor, 0.2 m apart),
  and floor spots that no view has covered yet (along walls, behind furniture) keep their share;
* the target's GMM fitted by the next planning step (2-sigma ellipses, clipped to the map);
* the path so far, the earlier view poses, the pose of this observation with its view cone (ray
  cast on the map's walls at the camera's height: the cone stops at walls), the planned next
  view pose with the path there;
* the labels on top (class, and the id where it differs: :func:`~slim_fg.scene.render.object_label`).

Two legends, the same in every frame: the particles and the search's symbols (every mark).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.io_utils import atomic_write
from slim_fg.scene.model import Scene
from slim_fg.scene.render import (
    LabelLayout,
    LegendEntry,
    SceneLabels,
    add_legend,
    scene_legend_entries,
)
from slim_fg.search.episode import BeliefSnapshot, EpisodeLog
from slim_fg.search.plots import (
    GMM_COLOUR,
    OTHER_COLOUR,
    PATH_COLOUR,
    SEARCHED_COLOUR,
    TARGET_COLOUR,
    VIEW_COLOUR,
    class_styles,
    figure_of,
    search_target_colours,
    trial_scene,
)

__all__ = ["LANDMARK_MODES", "animate_search", "view_fan"]

#: How the landmarks' particles are drawn: faded (default), off, or full strength.
LANDMARK_MODES: tuple[str, ...] = ("faded", "off", "full")
#: Rays of the view cone (over the horizontal field of view).
FAN_RAYS = 73
#: Layers: landmark particles, target particles, GMM, the search's marks (labels are at 16-18).
Z_LANDMARKS, Z_TARGET, Z_GMM, Z_SEARCH = 11.0, 13.0, 13.5, 14.0


# --- the view cone, stopped at walls -------------------------------------------------------
def view_fan(
    scene: Scene,
    pose: tuple[float, float, float],
    hfov_rad: float,
    near_m: float,
    far_m: float,
    height_m: float,
    n_rays: int = FAN_RAYS,
) -> NDArray[np.float64]:
    """The view cone's outline (2 * n_rays, 2) [m]: the far arc cut at the first wall each ray
    hits, then the near arc back.

    Rays leave ``pose`` (x, y, yaw) across ``hfov_rad``, horizontally at ``height_m``; a static
    box whose height range holds ``height_m`` (walls, tall furniture) stops them, as do the map's
    bounds. Vectorised: rays x box edges in one array.
    """
    x, y, yaw = (float(v) for v in pose)
    angles = yaw + np.linspace(-hfov_rad / 2.0, hfov_rad / 2.0, n_rays)
    d = np.column_stack([np.cos(angles), np.sin(angles)])  # (R, 2)
    origin = np.array([x, y])
    lo, hi = scene.bounds_min[:2], scene.bounds_max[:2]
    edges = [np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])]
    edges += [box.footprint_polygon() for box in scene.static_boxes()
              if box.z_min <= height_m <= box.z_max]
    a = np.concatenate([p for p in edges])  # (E, 2) edge starts
    b = np.concatenate([np.roll(p, -1, axis=0) for p in edges])  # (E, 2) edge ends
    e = b - a
    # origin + t d = a + u e  ->  t = cross(a - o, e) / cross(d, e), u = cross(a - o, d) / cross(d, e)
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (R, E)
    ao = a - origin
    t_num = ao[None, :, 0] * e[None, :, 1] - ao[None, :, 1] * e[None, :, 0]
    u_num = ao[None, :, 0] * d[:, None, 1] - ao[None, :, 1] * d[:, None, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num / denom
        u = u_num / denom
    hit = (np.abs(denom) > 1e-12) & (t > 1e-9) & (u >= 0.0) & (u <= 1.0)
    reach = np.min(np.where(hit, t, np.inf), axis=1)
    far = np.minimum(reach, far_m)
    near = np.minimum(reach, near_m)
    outer = origin + far[:, None] * d
    inner = origin + near[::-1, None] * d[::-1]
    return np.vstack([outer, inner])


def _view_cone(ax: Any, outline: NDArray[np.float64]) -> None:
    from matplotlib.patches import Polygon

    ax.add_patch(Polygon(outline, closed=True, facecolor=VIEW_COLOUR, alpha=0.22,
                         edgecolor="none", zorder=Z_LANDMARKS + 0.5, gid="view-cone"))
    ax.add_patch(Polygon(outline, closed=True, fill=False, edgecolor=VIEW_COLOUR,
                         linewidth=1.6, zorder=Z_SEARCH, gid="view-cone-edge"))


# --- the marks of one frame ----------------------------------------------------------------
def _map_clip(ax: Any, scene: Scene) -> Any:
    """A rectangle of the map's bounds in data coordinates, to clip beliefs to."""
    from matplotlib.patches import Rectangle

    lo, hi = scene.bounds_min[:2], scene.bounds_max[:2]
    return Rectangle((float(lo[0]), float(lo[1])), float(hi[0] - lo[0]), float(hi[1] - lo[1]),
                     transform=ax.transData, fill=False, visible=False)


def _gmm_ellipses(ax: Any, gmm: Any, clip: Any) -> None:
    """2-sigma ellipses of the xy marginals of a GMM's components (line width by weight),
    clipped to the map."""
    from matplotlib.patches import Ellipse

    for mean, cov, w in zip(gmm.means, gmm.covariances, gmm.weights, strict=True):
        vals, vecs = np.linalg.eigh(np.asarray(cov, dtype=np.float64)[:2, :2])
        vals = np.maximum(vals, 1e-9)
        angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
        ellipse = Ellipse(
            (float(mean[0]), float(mean[1])), 4.0 * np.sqrt(vals[1]), 4.0 * np.sqrt(vals[0]),
            angle=angle, fill=False, edgecolor=GMM_COLOUR, linewidth=1.0 + 2.0 * float(w),
            zorder=Z_GMM, gid="gmm",
        )
        ax.add_patch(ellipse)
        ellipse.set_clip_path(clip)


def _pose_marker(ax: Any, pose: Any, *, zorder: float, gid: str, **style: Any) -> None:
    """A triangle at (x, y) pointing along yaw."""
    x, y, yaw = (float(v) for v in pose[:3])
    ax.plot(x, y, marker=(3, 0, np.degrees(yaw) - 90.0), linestyle="none", zorder=zorder,
            gid=gid, **style)


def _draw_search_state(ax: Any, scene: Scene, log: EpisodeLog, k: int, clip: Any,
                       cone: tuple[float, float, float]) -> None:
    """Path so far, earlier views, the observing pose and its cone, the next view, the GMM."""
    from matplotlib.patches import FancyArrow

    snap = log.snapshots[k]
    traj = np.asarray(log.trajectory, dtype=np.float64).reshape(-1, 3)
    done = traj[: snap.trajectory_len]
    if done.shape[0] > 1:
        ax.plot(done[:, 0], done[:, 1], "-", color=PATH_COLOUR, linewidth=1.8, zorder=Z_SEARCH,
                gid="path")
    for pose in log.view_poses[: max(k - 1, 0)]:
        _pose_marker(ax, pose, zorder=Z_SEARCH + 0.5, gid="earlier-view", markersize=8,
                     color=PATH_COLOUR, markeredgecolor="white", markeredgewidth=0.6)
    near, far, height = cone
    _view_cone(ax, view_fan(scene, snap.robot_pose, float(scene.sensor.hfov_rad), near, far, height))
    x, y, yaw = snap.robot_pose
    ax.add_patch(FancyArrow(x, y, 0.6 * np.cos(yaw), 0.6 * np.sin(yaw), width=0.09,
                            head_width=0.3, head_length=0.24, facecolor="black",
                            edgecolor="white", linewidth=0.8, zorder=Z_SEARCH + 1, gid="robot"))
    if k < len(log.view_poses) and k + 1 < len(log.snapshots):
        ahead = traj[snap.trajectory_len - 1 : log.snapshots[k + 1].trajectory_len]
        ax.plot(ahead[:, 0], ahead[:, 1], "--", color=VIEW_COLOUR, linewidth=1.6,
                zorder=Z_SEARCH, gid="next-path")
        _pose_marker(ax, log.view_poses[k], zorder=Z_SEARCH + 0.6, gid="next-view", markersize=9,
                     markerfacecolor="white", markeredgecolor=VIEW_COLOUR, markeredgewidth=1.8)
    target_name = next(iter(snap.positions))
    if target_name in snap.gmms:
        _gmm_ellipses(ax, snap.gmms[target_name], clip)
    if log.target_position:
        tx, ty = log.target_position[:2]
        ax.plot(tx, ty, marker="*", markersize=15, linestyle="none", markerfacecolor=SEARCHED_COLOUR,
                markeredgecolor="black", zorder=Z_SEARCH + 0.8, gid="truth")
        if k == len(log.snapshots) - 1 and log.success:
            ax.plot(tx, ty, "o", markersize=18, markerfacecolor="none",
                    markeredgecolor=VIEW_COLOUR, markeredgewidth=2.5, zorder=Z_SEARCH + 1,
                    gid="found")


def _draw_particles(
    ax: Any,
    snap: BeliefSnapshot,
    names: list[str],
    class_of: dict[str, str],
    styles: dict[str, tuple[str, str]],
    landmarks: str,
    floor_z: float,
    clip: Any,
) -> None:
    """Landmark particles (faded, off or full), then the target's on top: dots on furniture
    tops, rings on the floor (``z <= floor_z``)."""
    for n, name in enumerate(names):
        pos, w = snap.positions[name], snap.weights[name]
        scale = w / max(float(w.max()), 1e-12)
        colour, marker = styles[class_of[name]]
        if n == 0:
            size = 6.0 + 250.0 * scale
            floor = pos[:, 2] <= floor_z
            for part, gid, face in ((~floor, "particles:target", colour),
                                    (floor, "particles:target-floor", "none")):
                if part.any():
                    dots = ax.scatter(pos[part, 0], pos[part, 1], s=size[part], marker="o",
                                      facecolors=face, edgecolors=colour, alpha=0.8,
                                      linewidths=0 if face != "none" else 1.2,
                                      zorder=Z_TARGET, gid=gid)
                    dots.set_clip_path(clip)
        elif landmarks != "off":
            faded = landmarks == "faded"
            dots = ax.scatter(pos[:, 0], pos[:, 1],
                              s=(1.5 + 10.0 * scale) if faded else (3.0 + 45.0 * scale),
                              color=colour, marker=marker, alpha=0.22 if faded else 0.55,
                              linewidths=0, zorder=Z_LANDMARKS, gid=f"particles:{name}")
            dots.set_clip_path(clip)


# --- legends -------------------------------------------------------------------------------
def _particle_entries(target: str, styles: dict[str, tuple[str, str]], landmarks: str) -> list[LegendEntry]:
    from matplotlib.lines import Line2D

    entries: list[LegendEntry] = [
        (Line2D([], [], marker="o", linestyle="none", markersize=6, color=TARGET_COLOUR),
         f"{target} (target), on furniture tops"),
        (Line2D([], [], marker="o", linestyle="none", markersize=6, markerfacecolor="none",
                markeredgecolor=TARGET_COLOUR, markeredgewidth=1.2),
         f"{target} on the floor: the resting\nlattice's floor points (free floor no\n"
         "view has covered keeps its share)"),
    ]
    if landmarks == "off":
        return entries
    alpha = 0.45 if landmarks == "faded" else 1.0
    entries += [
        (Line2D([], [], marker=marker, linestyle="none", markersize=5, color=colour, alpha=alpha),
         name)
        for name, (colour, marker) in list(styles.items())[1:] if colour != OTHER_COLOUR
    ]
    if any(colour == OTHER_COLOUR for colour, _m in styles.values()):
        entries.append((Line2D([], [], marker="o", linestyle="none", markersize=5,
                               color=OTHER_COLOUR), "other landmarks"))
    return entries


def _search_entries(log: EpisodeLog) -> list[LegendEntry]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    entries: list[LegendEntry] = [
        (Line2D([], [], color=PATH_COLOUR, linewidth=1.8), "robot path so far"),
        (Line2D([], [], marker=r"$\rightarrow$", markersize=11, linestyle="none", color="black"),
         "robot now (arrow: heading)"),
        (Patch(facecolor=(0.17, 0.63, 0.17, 0.22), edgecolor=VIEW_COLOUR, linewidth=1.6),
         f"its view cone (range for a {log.target};\nstopped at walls)"),
        (Line2D([], [], marker=(3, 0, -90), markersize=8, linestyle="none", color=PATH_COLOUR),
         "earlier view poses"),
        (Line2D([], [], marker=(3, 0, -90), markersize=9, linestyle="--", color=VIEW_COLOUR,
                markerfacecolor="white", markeredgecolor=VIEW_COLOUR, markeredgewidth=1.8),
         "next view pose (planned)\nand the path there"),
        (Line2D([], [], color=GMM_COLOUR, linewidth=2.0),
         "target GMM fitted to this belief\n(2-sigma ellipses; width: weight)"),
    ]
    if log.target_position:
        entries.append((Line2D([], [], marker="*", markersize=13, linestyle="none",
                               markerfacecolor=SEARCHED_COLOUR, markeredgecolor="black"),
                        f"{log.target}: where it truly is"))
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


def _floor_z(scene: Scene, target: str) -> float:
    """Highest z of a target particle on the floor [m]: the floor, half the class's height and
    a margin (furniture tops are higher: the lowest is tens of centimetres up)."""
    from slim_fg.vocabulary import load_vocabulary

    try:
        half = 0.5 * float(load_vocabulary().get(target).size_m[2])
    except (KeyError, ValueError):
        half = 0.1
    return float(scene.bounds_min[2]) + half + 0.06


def _frame_title(log: EpisodeLog, k: int) -> str:
    where = "start" if k == 0 else f"view pose {k}"
    return (f"{log.method}: belief after observation {k} of {len(log.snapshots) - 1} "
            f"({where}; target {log.target})")


def animate_search(
    scene: Scene,
    log: EpisodeLog,
    out: str | Path,
    *,
    dpi: int = 100,
    frame_ms: int = 700,
    landmarks: str = "faded",
) -> Path:
    """Write a GIF with one frame per belief update (see the module's docstring).

    ``landmarks``: the landmarks' particles ``"faded"`` (default), ``"off"`` or ``"full"``.
    Every class has its own colour and marker (:func:`~slim_fg.search.plots.class_styles`), the
    same in every frame. Labels keep their places from frame to frame, and every frame has the
    same size.
    """
    if not log.snapshots:
        raise ValueError("the episode has no belief snapshots; run it with record_beliefs=True")
    if landmarks not in LANDMARK_MODES:
        raise ValueError(f"landmarks must be one of {', '.join(LANDMARK_MODES)}, got {landmarks!r}")
    import matplotlib.pyplot as plt
    from matplotlib.transforms import Bbox
    from PIL import Image

    names = list(log.snapshots[0].positions)
    ids = {o.id: o.class_name for o in scene.objects}
    class_of = {name: ids.get(name, name.replace("_", " ")) for name in names}
    class_of[names[0]] = log.target
    styles = class_styles(log.target, [class_of[n] for n in names[1:]])
    particle_entries = _particle_entries(log.target, styles, landmarks)
    trial = trial_scene(scene, log)
    colours = search_target_colours(trial, log.target)
    near, far = _cone_range(trial, log.target)
    cone = (near, far, float(trial.sensor.camera_height_m))
    floor_z = _floor_z(trial, log.target)
    layout: LabelLayout | None = None
    bbox: Any = None
    frames: list[Image.Image] = []
    for k, snap in enumerate(log.snapshots):
        labels = SceneLabels()
        fig, ax = figure_of(trial, _frame_title(log, k), labels, colours)
        layout = labels.lay_out(ax, layout)
        clip = _map_clip(ax, trial)
        _draw_particles(ax, snap, names, class_of, styles, landmarks, floor_z, clip)
        _draw_search_state(ax, trial, log, k, clip, cone)
        first = add_legend(ax, particle_entries, title="particles (size: weight)")
        ax.add_artist(first)
        renderer = fig.canvas.get_renderer()
        below = ax.transAxes.inverted().transform(first.get_window_extent(renderer))[0, 1]
        search = _search_entries(log) + scene_legend_entries(
            trial, show_placements=False, leaders=bool(labels.leaders),
            exclude_targets={log.target}, target_colours=colours,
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
