"""Sensing and distance sanity on the bundled apartment (maps/apartment.yaml)."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.paths import default_scene_path
from slim_fg.scene.navigation import NavigationGrid
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import Detector, camera_pose
from slim_fg.sim.sanity import world_sanity


@pytest.fixture(scope="module")
def apartment():
    from slim_fg.scene.scene_file import load_scene

    scene = load_scene(default_scene_path())
    return scene, WorldGeometry.from_scene(scene), NavigationGrid.from_scene(scene)


def test_apartment_start_free_and_every_placement_seen(apartment):
    scene, geometry, grid = apartment
    report = world_sanity(scene, geometry, grid)
    assert report.problems() == []
    assert report.start_free and report.start_clearance_m > 0.0
    # 3 targets: coffee machine x2, laptop x2, cup x3 placements (paper, three worlds).
    assert len(report.placements) == 7
    assert all(np.isfinite(p.best_path_m) and p.best_path_m < 15.0 for p in report.placements)
    # The reachable floor is most of the 10 m x 11 m apartment's free space.
    assert 40.0 < report.free_area_m2 < 110.0


def test_apartment_all_goals_pass_matches_paths(apartment):
    scene, _, grid = apartment
    field = grid.distances_from(scene.start_pose[:2])
    goals = grid.snap_to_free(np.array([o.box.center[:2] for o in scene.landmarks()]))
    lengths = field.at(goals)
    assert np.isfinite(lengths).all()
    for goal, length in zip(goals, lengths):  # a few landmarks: path vs one-pass value
        path = field.path_to(goal)
        polyline = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        assert polyline <= length + 1e-9  # the shortened path is never longer
        assert polyline >= 0.95 * length - 0.1


def test_apartment_view_of_the_sofa_is_blocked_by_a_wall_from_the_bedroom(apartment):
    scene, geometry, _ = apartment
    detector = Detector(scene, geometry)
    sofa = detector.object_ids.index("sofa")
    center = scene.object("sofa").box.center
    # 2.5 m in front of the sofa (living room side), facing it: seen.
    T_front = camera_pose(center[0], center[1] + 2.5, -np.pi / 2, scene.sensor.camera_height_m)
    assert detector.detectable(T_front)[sofa]
    # Same distance inside the bedroom (x ~ 1.5) through the wall: region test says hidden.
    region = detector.effective_region
    T_bed = camera_pose(1.5, center[1], 0.0, scene.sensor.camera_height_m)
    in_range = np.linalg.norm(center - T_bed[:3, 3]) <= 5.0
    assert in_range
    assert not region(T_bed, center[None, :], "sofa")[0]


@pytest.mark.parametrize("name", ["kitchen_living"])
def test_other_bundled_scene_sanity(name):
    from slim_fg.paths import maps_dir
    from slim_fg.scene.scene_file import load_scene

    path = maps_dir() / f"{name}.yaml"
    if not path.exists():
        pytest.skip(f"{path} not in this checkout")
    report = world_sanity(load_scene(path))
    assert report.problems() == []
