"""Pictures a user can read: scene labels that do not overlap, one colour and legend per class."""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from slim_fg.paths import maps_dir
from slim_fg.scene.render import draw_scene
from slim_fg.scene.scene_file import load_scene

SCENE = Path(__file__).parent / "data" / "search" / "two_rooms.yaml"


def _overlaps(ax) -> list[tuple[str, str]]:
    ax.figure.canvas.draw()
    renderer = ax.figure.canvas.get_renderer()
    texts = [t for t in ax.texts if t.get_text() and t.get_text() != "1 m"]
    boxes = [t.get_window_extent(renderer) for t in texts]
    return [(texts[i].get_text(), texts[j].get_text())
            for i, j in itertools.combinations(range(len(texts)), 2) if boxes[i].overlaps(boxes[j])]


@pytest.mark.parametrize("name", ["apartment.yaml", "kitchen_living.yaml"])
def test_scene_labels_do_not_overlap_and_the_layout_is_reusable(name):
    scene = load_scene(maps_dir() / name)
    fig, ax = plt.subplots(figsize=(10, 10))
    layout = draw_scene(ax, scene)
    assert _overlaps(ax) == []
    assert {"start", *(f"room:{r.id}" for r in scene.rooms)} <= set(layout)
    fig2, ax2 = plt.subplots(figsize=(10, 10))
    assert draw_scene(ax2, scene, label_layout=layout) == layout
    plt.close(fig)
    plt.close(fig2)


def test_class_colours_are_distinct_and_overflow_to_grey():
    from slim_fg.search.plots import OTHER_COLOUR, TARGET_COLOUR, class_colours

    classes = [f"class {k}" for k in range(25)]
    colours = class_colours("cup", ["table", "table", *classes])
    assert colours["cup"] == TARGET_COLOUR and list(colours)[:2] == ["cup", "table"]
    named = [c for c in colours.values() if c != OTHER_COLOUR]
    assert len(named) == len(set(map(str, named))) == 19  # target + tab20 without its 2 reds
    assert colours["class 24"] == OTHER_COLOUR


def test_belief_animation_keeps_one_legend_entry_per_class_in_every_frame(tmp_path, monkeypatch):
    from slim_fg.search import plots
    from slim_fg.search.episode import (
        EpisodeConfig,
        instance_marginals,
        load_world,
        resolve_target,
        run_search,
    )

    scene, world = load_world(str(SCENE))
    marginals = instance_marginals(scene, resolve_target(scene, "cup"))
    log = run_search(scene, world, "cup", "ids-unknown", marginals, seed=3,
                     config=EpisodeConfig(max_views=3, record_beliefs=True))
    legends: list[list[str]] = []
    real_close = plt.close

    def close(fig=None):
        if fig is not None and fig.axes and fig.axes[0].get_legend() is not None:
            legends.append([t.get_text() for t in fig.axes[0].get_legend().get_texts()])
        real_close(fig)

    monkeypatch.setattr(plt, "close", close)
    plots.animate_search(scene, log, tmp_path / "b.gif")
    assert len(legends) == len(log.snapshots) >= 2
    assert all(entries == legends[0] for entries in legends)
    assert legends[0][0] == "cup (target)" and {"sofa", "table", "counter"} <= set(legends[0])
