"""Pictures a user can read: labels that do not overlap, leader lines that stop at the label's
box, labels on a white box or halo, a legend for every symbol, one colour and marker per particle
class with the target's particles on top, and belief frames that show the path, the view cone
and the target's GMM."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgba

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.legend import Legend
from PIL import Image

from slim_fg.paths import maps_dir
from slim_fg.scene.render import LEADER_MIN_PT, SceneLabels, draw_scene, label_box
from slim_fg.scene.scene_file import load_scene
from slim_fg.search.episode import (
    EpisodeConfig,
    EpisodeLog,
    instance_marginals,
    load_world,
    resolve_target,
    run_search,
)

SCENE = Path(__file__).parent / "data" / "search" / "two_rooms.yaml"


def _texts(ax) -> list:
    return [t for t in ax.texts if t.get_text()]


def _overlaps(ax) -> list[tuple[str, str]]:
    """Pairs of texts whose boxes (background boxes included) overlap."""
    ax.figure.canvas.draw()
    renderer = ax.figure.canvas.get_renderer()
    texts = _texts(ax)
    boxes = [label_box(t, renderer) for t in texts]

    def hit(a, b) -> bool:
        return bool(a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3])

    return [(texts[i].get_text(), texts[j].get_text())
            for i, j in itertools.combinations(range(len(texts)), 2) if hit(boxes[i], boxes[j])]


def _check_leaders(ax, labels: SceneLabels) -> None:
    """Every leader runs from what it names to its label's box edge and never into the box."""
    renderer = ax.figure.canvas.get_renderer()
    text_of = {lab.key: lab.text for lab in labels.labels}
    for key, line in labels.leaders.items():
        box = label_box(text_of[key], renderer)
        xy = ax.transData.transform(np.column_stack(line.get_data()))
        start, end = xy[0], xy[-1]
        gap = np.maximum(np.maximum(box[:2] - end, end - box[2:]), 0.0)
        assert np.hypot(*gap) < 2.5, f"{key}: the leader ends {gap} px off its label's box"
        for t in np.linspace(0.0, 0.97, 40):
            p = start + t * (end - start)
            inside = np.all(p > box[:2] + 0.5) and np.all(p < box[2:] - 0.5)
            assert not inside, f"{key}: the leader runs through its label"


def _readable(ax) -> None:
    """Every label sits on a light box or carries a halo (readable on walls and particles)."""
    for t in _texts(ax):
        if t.get_text() == "1 m":
            continue
        patch = t.get_bbox_patch()
        boxed = patch is not None and to_rgba(patch.get_facecolor())[3] >= 0.5 and min(
            to_rgba(patch.get_facecolor())[:3]) > 0.9
        circled = patch is not None and t.get_color() == "white"  # a view number on its disc
        assert boxed or circled or t.get_path_effects(), f"{t.get_text()!r} has no box or halo"


@pytest.mark.parametrize("name", ["apartment.yaml", "kitchen_living.yaml",
                                  "virtualhome/TestScene3.yaml"])
def test_scene_labels_do_not_overlap_and_the_layout_is_reusable(name):
    scene = load_scene(maps_dir() / name)
    fig, ax = plt.subplots(figsize=(10, 10))
    labels = SceneLabels()
    draw_scene(ax, scene, labels=labels)
    layout = labels.lay_out(ax)
    assert _overlaps(ax) == []
    _check_leaders(ax, labels)
    _readable(ax)
    assert {"start", *(f"room:{r.id}" for r in scene.rooms)} <= set(layout)
    fig2, ax2 = plt.subplots(figsize=(10, 10))
    assert draw_scene(ax2, scene, label_layout=layout) == layout
    plt.close(fig)
    plt.close(fig2)


def _crowded_log(target: str, position: list[float]) -> EpisodeLog:
    """A made-up episode: three views from one pose (and one beside it) in the kitchen."""
    start = [4.5, -2.0, 1.5708]
    views = [[5.0, 1.0, 1.5708], [5.0, 1.0, 0.0], [5.0, 1.0, 3.1416], [5.1, 1.05, 1.0],
             [2.0, -3.0, 3.1]]
    return EpisodeLog(
        scene="apartment", target=target, method="ihs-unknown", seed=0, placement=0,
        success=True, views=len(views), search_time_s=60.0, path_length_m=9.0,
        trajectory=[start, [4.5, 0.0, 1.5708], *views], view_poses=views, termination="found",
        target_position=position,
    )


def test_path_plot_has_a_full_legend_separate_view_numbers_and_clean_leaders():
    from slim_fg.search.plots import search_figure

    scene = load_scene(maps_dir() / "apartment.yaml")
    cup = next(o for o in scene.targets() if o.class_name == "cup")
    fig, ax, labels = search_figure(scene, _crowded_log("cup", list(cup.box.center)))
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    for expected in ("robot path", "view pose k, in the order visited",
                     "camera heading at a view pose", "cup: the searched target\n(where it truly is)",
                     "wall", "furniture (landmark)", "coffee machine", "laptop",
                     "robot start (circle: footprint,\narrow: heading)"):
        assert expected in entries
    assert "cup" not in entries  # the gold star stands for the searched target
    assert _overlaps(ax) == []
    numbers = [lab for lab in labels.labels if lab.key.startswith("view:")]
    assert [lab.text.get_text() for lab in numbers] == ["1", "2", "3", "4", "5"]
    renderer = fig.canvas.get_renderer()
    pt = fig.dpi / 72.0
    for lab in numbers:  # each number touches its pose, or a leader joins them
        box = label_box(lab.text, renderer)
        pose = ax.transData.transform(lab.anchor)
        gap = np.hypot(*np.maximum(np.maximum(box[:2] - pose, pose - box[2:]), 0.0))
        assert gap <= LEADER_MIN_PT * pt or lab.key in labels.leaders, lab.key
    assert "leader: label to what it names" in entries
    _check_leaders(ax, labels)
    _readable(ax)
    plt.close(fig)


def test_render_scene_legend_explains_hollow_stars_and_dotted_lines(tmp_path, monkeypatch):
    from slim_fg.scene import render

    seen = {}
    real_close = plt.close

    def close(fig=None):
        if fig is not None and fig.axes and fig.axes[0].get_legend() is not None:
            seen["entries"] = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
            seen["overlaps"] = _overlaps(fig.axes[0])
        real_close(fig)

    monkeypatch.setattr(plt, "close", close)
    render.render_scene(load_scene(maps_dir() / "apartment.yaml"), tmp_path / "a.png", dpi=40)
    assert "other placement of that target\n(dotted line: to its current one)" in seen["entries"]
    assert "cup (current placement)" in seen["entries"]
    assert seen["overlaps"] == []


def test_class_styles_are_distinct_and_overflow_to_grey():
    from slim_fg.search.plots import (
        LANDMARK_COLOURS,
        LANDMARK_MARKERS,
        OTHER_COLOUR,
        TARGET_COLOUR,
        class_styles,
    )

    n = len(LANDMARK_COLOURS) * len(LANDMARK_MARKERS)
    classes = [f"class {k}" for k in range(n + 5)]
    styles = class_styles("cup", ["table", "table", *classes])
    assert styles["cup"] == (TARGET_COLOUR, "o") and list(styles)[:2] == ["cup", "table"]
    named = [s for s in styles.values() if s[0] != OTHER_COLOUR]
    assert len(named) == len(set(named)) == n + 1
    assert styles[f"class {n + 4}"][0] == OTHER_COLOUR
    # the first classes differ in colour, not only in marker; no landmark is red like the target
    assert len({styles[c][0] for c in ["table", *classes[: len(LANDMARK_COLOURS) - 1]]}) == len(
        LANDMARK_COLOURS)
    assert TARGET_COLOUR not in LANDMARK_COLOURS


@pytest.fixture(scope="module")
def recorded():
    scene, world = load_world(str(SCENE))
    marginals = instance_marginals(scene, resolve_target(scene, "cup"))
    config = EpisodeConfig(max_views=3, record_beliefs=True)
    log = run_search(scene, world, "cup", "ids-unknown", marginals, seed=3, config=config)
    plain = run_search(scene, world, "cup", "ids-unknown", marginals, seed=3,
                       config=replace(config, record_beliefs=False))
    return scene, log, plain


def test_recording_beliefs_changes_nothing_and_keeps_path_and_gmms(recorded):
    _scene, log, plain = recorded
    timing = ("wall_time_s", "planning_time_s", "planning_times_s")
    assert {k: v for k, v in log.to_json().items() if k not in timing} == {
        k: v for k, v in plain.to_json().items() if k not in timing}
    assert len(log.snapshots) == log.views + 1 >= 2
    target = next(iter(log.snapshots[0].positions))
    for k, snap in enumerate(log.snapshots):
        assert log.trajectory[snap.trajectory_len - 1][:2] == pytest.approx(snap.robot_pose[:2])
        if k < log.views:  # a planning step followed: it fitted the target's GMM
            assert target in snap.gmms


def _capture_frames(monkeypatch) -> list[dict]:
    """What each frame of an animation draws, read off its figure before it is closed."""
    frames: list[dict] = []
    real_close = plt.close

    def close(fig=None):
        if fig is not None and fig.axes:
            ax = fig.axes[0]
            legends = [a for a in ax.get_children() if isinstance(a, Legend)]
            artists = [a for a in ax.get_children() if a.get_gid()]
            frames.append({
                "legends": [[t.get_text() for t in leg.get_texts()] for leg in legends],
                "titles": [leg.get_title().get_text() for leg in legends],
                "gids": {a.get_gid() for a in artists},
                "zorder": {c.get_gid(): c.get_zorder() for c in ax.collections if c.get_gid()},
                "artists": artists, "texts": _texts(ax), "ax": ax,
            })
        real_close(fig)

    monkeypatch.setattr(plt, "close", close)
    return frames


def test_belief_frames_show_path_cone_gmm_and_target_on_top(recorded, tmp_path, monkeypatch):
    from slim_fg.search import plots

    scene, log, _plain = recorded
    frames = _capture_frames(monkeypatch)
    out = plots.animate_search(scene, log, tmp_path / "b.gif", landmarks="full")
    assert len(frames) == len(log.snapshots)
    assert all(f["legends"] == frames[0]["legends"] for f in frames)
    particles, search = (frames[0]["legends"][frames[0]["titles"].index(t)]
                         for t in ("particles (size: weight)", "search"))
    assert particles[0] == "cup (target), on furniture tops"
    assert {"sofa", "table", "counter"} <= set(particles)
    assert {"robot path so far", "next view pose (planned)\nand the path there"} <= set(search)
    for k, frame in enumerate(frames):
        z = frame["zorder"]
        target = [v for g, v in z.items() if g.startswith("particles:target")]
        assert min(target) > max(v for g, v in z.items() if not g.startswith("particles:target"))
        assert {"view-cone", "robot"} <= frame["gids"]
        if k > 0:
            assert "path" in frame["gids"]
        if k < log.views:
            assert {"gmm", "next-view", "next-path"} <= frame["gids"]
    with Image.open(out) as gif:
        sizes = set()
        for k in range(gif.n_frames):
            gif.seek(k)
            sizes.add(gif.size)
        assert gif.n_frames == len(log.snapshots) and len(sizes) == 1


#: Each mark of a belief frame (its gid) and the legend text that explains it.
LEGEND_OF = {
    "particles:target": "cup (target), on furniture tops",
    "particles:target-floor": "cup on the floor: the resting\nlattice's floor points",
    "path": "robot path so far", "robot": "robot now (arrow: heading)",
    "view-cone": "its view cone", "view-cone-edge": "its view cone",
    "earlier-view": "earlier view poses", "next-view": "next view pose (planned)",
    "next-path": "next view pose (planned)\nand the path there",
    "gmm": "target GMM fitted to this belief", "truth": "cup: where it truly is",
    "found": "found here (last frame)",
}


def test_every_mark_of_a_belief_frame_has_a_legend_entry(recorded, tmp_path, monkeypatch):
    from slim_fg.search import plots

    scene, log, _plain = recorded
    frames = _capture_frames(monkeypatch)
    plots.animate_search(scene, log, tmp_path / "b.gif")
    entries = [text for legend in frames[0]["legends"] for text in legend]
    drawn = set().union(*(f["gids"] for f in frames))
    assert {"particles:target", "particles:target-floor", "gmm", "truth"} <= drawn
    for gid in drawn:
        if gid.startswith("particles:") and not gid.startswith("particles:target"):
            continue  # a landmark's particles: its class's entry (checked below)
        assert any(text.startswith(LEGEND_OF[gid]) for text in entries), gid
    ids = {o.id: o.class_name for o in scene.objects}
    for gid in drawn:
        if gid.startswith("particles:") and gid[10:] in ids:
            assert ids[gid[10:]] in entries, gid


def _colours(artist) -> set[str]:
    """Every colour an artist is drawn in (hex, 'none' left out)."""
    from matplotlib.colors import to_hex

    out: set[str] = set()
    for getter in ("get_color", "get_edgecolor", "get_facecolor", "get_markerfacecolor",
                   "get_markeredgecolor"):
        if not hasattr(artist, getter):
            continue
        value = getattr(artist, getter)()
        if isinstance(value, str):
            if value != "none":
                out.add(to_hex(value))
            continue
        rows = np.asarray(value, dtype=np.float64)
        if rows.size and rows.shape[-1] in (3, 4):
            out |= {to_hex(r) for r in rows.reshape(-1, rows.shape[-1])}
    return out


def test_belief_frames_read_as_a_person_reads_them(recorded, tmp_path, monkeypatch):
    """Red is the target's belief only; landmark particles faded; ellipses and particles
    clipped to the map; every label above every mark; one naming for objects."""
    from matplotlib.colors import to_hex

    from slim_fg.scene.render import object_label
    from slim_fg.search import plots

    scene, log, _plain = recorded
    frames = _capture_frames(monkeypatch)
    plots.animate_search(scene, log, tmp_path / "b.gif")
    lo, hi = scene.bounds_min[:2], scene.bounds_max[:2]
    for frame in frames:
        ax = frame["ax"]
        red = to_hex(plots.TARGET_COLOUR)
        for artist in frame["artists"]:
            if not artist.get_gid().startswith("particles:target"):
                assert red not in _colours(artist), artist.get_gid()
        for text in frame["texts"]:
            assert to_hex(text.get_color()) != red, text.get_text()
        landmark = [a for a in frame["artists"] if a.get_gid().startswith("particles:")
                    and not a.get_gid().startswith("particles:target")]
        assert landmark and all(a.get_alpha() <= 0.25 for a in landmark)  # faded
        for artist in frame["artists"]:
            if artist.get_gid() in ("gmm", "particles:target", "particles:target-floor"):
                clip = artist.get_clip_box()  # a rectangle clip path becomes a clip box
                assert clip is not None and artist.get_clip_on(), artist.get_gid()
                box = ax.transData.inverted().transform(clip.get_points())
                assert box[0] == pytest.approx(lo) and box[1] == pytest.approx(hi)
        top_mark = max(a.get_zorder() for a in frame["artists"])
        labels = [t for t in frame["texts"] if t.get_text() not in ("1 m",)]
        assert min(t.get_zorder() for t in labels) > top_mark
        names = {t.get_text() for t in frame["texts"]}
        for obj in scene.landmarks():
            assert object_label(obj.id, obj.class_name, "\n") in names


def test_landmark_particles_can_be_left_out(recorded, tmp_path, monkeypatch):
    from slim_fg.search import plots

    scene, log, _plain = recorded
    frames = _capture_frames(monkeypatch)
    plots.animate_search(scene, log, tmp_path / "b.gif", landmarks="off")
    gids = set().union(*(f["gids"] for f in frames))
    assert {g for g in gids if g.startswith("particles:")} <= {
        "particles:target", "particles:target-floor"}
    assert frames[0]["legends"][0][2:] == []  # no landmark classes in the particles' legend
    with pytest.raises(ValueError, match="landmarks must be one of"):
        plots.animate_search(scene, log, tmp_path / "c.gif", landmarks="dim")


def test_the_view_cone_stops_at_walls():
    from slim_fg.search.belief_gif import view_fan

    scene = load_scene(SCENE)
    height = float(scene.sensor.camera_height_m)
    walls = [o.box for o in scene.obstacles if o.box.z_min <= height <= o.box.z_max]
    start = scene.start_pose
    for yaw in np.linspace(-np.pi, np.pi, 12, endpoint=False):
        outline = view_fan(scene, (start[0], start[1], yaw), 1.2, 0.3, 40.0, height)
        reach = np.hypot(*(outline[: len(outline) // 2] - start[:2]).T)
        assert reach.max() < 40.0  # a wall or the bounds stopped every ray
        inside = outline + 1e-3 * (start[:2] - outline)  # just before the hit, toward the robot
        pts = np.column_stack([inside, np.full(len(inside), height)])
        for box in walls:
            assert not box.contains(pts).any()
    # a free ray ends at the range: a 0.5 m cone from the start touches no wall
    short = view_fan(scene, (start[0], start[1], 0.0), 0.5, 0.1, 0.5, height)
    assert np.hypot(*(short[:73] - start[:2]).T) == pytest.approx(np.full(73, 0.5))


def test_benchmark_map_marks_an_episodes_random_start() -> None:
    """The benchmark's path figure puts the start triangle where the episode started."""
    from slim_fg.benchmark.report import draw_scene as draw_map

    scene = load_scene(SCENE)
    fig, ax = plt.subplots()
    draw_map(ax, scene, start_pose=[1.25, 0.75, 0.3])
    draw_map(ax, scene)
    starts = [line.get_xydata()[0].tolist() for line in ax.lines if line.get_marker() == "^"]
    assert starts == [[1.25, 0.75], list(scene.start_pose[:2])]
    plt.close(fig)
