"""Detectability of target placements (slim_fg.sim.sanity): the one test behind the oracle,
the importer's drops, ``slim-fg scene check`` and the benchmark's unsearchable episodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slim_fg.scene.model import Box, SceneObject
from slim_fg.scene.scene_file import load_scene
from slim_fg.sim.sanity import placement_detectability, placement_reasons

DATA = Path(__file__).parent / "data" / "scenes"


@pytest.fixture(scope="module")
def closet_scene():
    """small.yaml with the cup's second placement in a shut closet (walls on all four sides)."""
    return load_scene(DATA / "bad_unseeable_target.yaml", validate=False)


def test_placement_on_the_table_is_detectable_the_one_in_the_closet_is_not(closet_scene):
    on_table, in_closet = placement_detectability(closet_scene)
    assert on_table.ok and on_table.reason == ""
    # start (0.8, 0.8); the cup on the table at (2.1, 1.6) is within 2.5 m of the start: the
    # start cell (path 0) already sees it
    assert on_table.best_path_m == pytest.approx(0.0, abs=0.06)
    assert not in_closet.ok and np.isinf(in_closet.best_path_m)
    assert in_closet.n_reachable > 0  # poses in range exist, the closet walls hide the cup
    assert in_closet.reason == "occluded from every reachable pose"
    assert in_closet.describe() == (
        "placement 1 of cup (at 3.60,0.45,0.06): no reachable pose can detect it "
        "(occluded from every reachable pose)"
    )


def test_a_cup_inside_a_cabinet_is_reported_inside_it(closet_scene):
    cabinet = SceneObject("cabinet_1", "cabinet", Box([1.0, 2.5, 0.45], [0.8, 0.5, 0.9]))
    cup = closet_scene.target("cup")
    inside = SceneObject(
        "cup",
        "cup",
        cup.box,
        is_target=True,
        placements=(cup.placements[0], type(cup.placements[0])([1.0, 2.5, 0.3])),
    )
    scene = closet_scene.with_objects(
        (*[o for o in closet_scene.objects if o.id != "cup"], cabinet)
    )
    assert placement_reasons(scene, inside) == ["", "inside cabinet_1"]


def test_oracle_path_length_is_the_detectability_path():
    from slim_fg.search.episode import oracle_path_length
    from slim_fg.search.world import SearchWorld
    from slim_fg.sim.detector import Detector

    scene = load_scene(DATA / "small.yaml")
    world = SearchWorld(scene)
    report = placement_detectability(scene, world.geometry, world.navigation)
    for entry in report:
        trial = scene.with_placements({"cup": entry.placement_index})
        detector = Detector(trial, world.geometry)
        oracle = oracle_path_length(trial, world, detector, trial.object("cup"))
        assert oracle == entry.best_path_m
    assert all(np.isfinite(e.best_path_m) for e in report)
