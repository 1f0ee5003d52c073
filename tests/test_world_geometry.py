"""Voxel occupancy, oriented boxes and batched ray casting (slim_fg.scene.voxel_map / ray_casting)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from world_helpers import doorway_scene, landmark, make_scene

from slim_fg.errors import SceneError
from slim_fg.scene.model import Box, Obstacle
from slim_fg.scene.ray_casting import BoxRaycaster, box_arrays, box_corners
from slim_fg.scene.voxel_map import WorldGeometry


def test_box_corners_match_model():
    boxes = [
        Box([1.0, 2.0, 0.5], [1.0, 0.4, 1.0], 0.7),
        Box([0.0, 0.0, 2.0], [0.2, 0.3, 0.4], -2.0),
    ]
    corners = box_corners(*box_arrays(boxes))
    for k, box in enumerate(boxes):
        assert_allclose(corners[k], box.corners(), atol=1e-12)


def test_voxel_count_of_an_aligned_box_and_open3d_agreement():
    crate = Obstacle("crate", Box([1.5, 1.5, 0.5], [1.0, 1.0, 1.0]), "furniture")
    geometry = WorldGeometry.from_scene(make_scene([crate], bounds_max=(4.0, 4.0, 2.0)))
    assert geometry.occupancy.shape == (80, 80, 40)
    assert geometry.n_occupied == 20 * 20 * 20
    points = np.random.default_rng(0).uniform([0, 0, 0], [4, 4, 2], size=(20000, 3))
    ours = geometry.is_occupied(points)
    # Voxel faces coincide with the box faces, so occupancy equals the box test.
    assert np.array_equal(ours, crate.box.contains(points))
    # Same answer from open3d's VoxelGrid.
    assert np.array_equal(ours, geometry.is_occupied_open3d(points))
    assert len(geometry.voxel_grid.get_voxels()) == 8000


def test_voxel_resolution_and_thin_walls():
    thin = Obstacle("sheet", Box([2.0, 2.0, 1.0], [0.01, 2.0, 2.0]), "wall")
    geometry = WorldGeometry.from_scene(make_scene([thin], bounds_max=(4.0, 4.0, 2.0)), 0.1)
    assert geometry.occupancy.shape == (40, 40, 20)
    # A 1 cm sheet still fills one voxel layer (widened to one voxel).
    assert geometry.is_occupied(np.array([[2.0, 2.0, 1.0]])).tolist() == [True]
    assert np.count_nonzero(geometry.occupancy.any(axis=(1, 2))) in (1, 2)
    with pytest.raises(SceneError, match="resolution_m must be > 0"):
        WorldGeometry.from_scene(make_scene(), 0.0)


def test_oriented_bounding_boxes_match_box_contains():
    sofa = landmark("sofa", "sofa", [3.0, 3.0, 0.425], [2.0, 0.9, 0.85], yaw=0.6)
    geometry = WorldGeometry.from_scene(make_scene(objects=[sofa]))
    obb = geometry.object_obbs["sofa"]
    assert_allclose(np.asarray(obb.center), sofa.box.center)
    assert_allclose(np.asarray(obb.extent), sofa.box.size)
    points = np.random.default_rng(1).uniform([1.5, 1.5, 0], [4.5, 4.5, 1], size=(5000, 3))
    assert np.array_equal(geometry.points_in_object("sofa", points), sofa.box.contains(points))


def test_ray_cast_distances_and_box_index():
    boxes = [Box([3.0, 0.0, 0.0], [1.0, 1.0, 1.0]), Box([0.0, 5.0, 0.0], [2.0, 2.0, 2.0], 0.3)]
    caster = BoxRaycaster(boxes, ["a", "b"])
    origins = np.zeros((4, 3))
    directions = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [1, 1, 0] / np.sqrt(2)])
    hits = caster.cast(origins, directions)
    assert hits.box_index.tolist() == [0, 1, -1, -1]
    # Box b is rotated: along +y its near face is where the rotated square meets the y axis.
    half = 1.0
    t_b = 5.0 - half / np.cos(0.3)
    assert_allclose(hits.t_hit_m[:2], [2.5, t_b], rtol=1e-6)
    assert np.isinf(hits.t_hit_m[2:]).all()


def test_visibility_margin_and_own_box():
    caster = BoxRaycaster([Box([3.0, 0.0, 0.0], [1.0, 1.0, 1.0])])
    points = np.array([[2.46, 0.0, 0.0], [2.6, 0.0, 0.0], [3.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    assert caster.visible(np.zeros(3), points, margin_m=0.05).tolist() == [True, False, False, True]
    own = np.array([-1, 0, 0, -1])
    assert caster.visible(np.zeros(3), points, own_box=own).tolist() == [True, True, True, True]


def test_empty_caster_and_class_exclusion():
    assert np.isinf(BoxRaycaster([]).cast(np.zeros(3), np.array([[1.0, 0, 0]])).t_hit_m).all()
    geometry = WorldGeometry.from_scene(doorway_scene())
    assert geometry.static_ids == ("wall_south", "wall_north", "lintel", "cup_hidden")
    assert geometry.static_classes == (None, None, None, "cup")
    without_cups = geometry.raycaster_without("cup")
    assert without_cups.ids == ("wall_south", "wall_north", "lintel")
    assert geometry.raycaster_without("sofa") is geometry.raycaster
    assert geometry.raycaster_without("cup") is without_cups  # cached


def test_any_hit_and_nearest_hit_visibility_agree():
    """visible() without own_box uses open3d's any-hit test; with own_box = -1 everywhere it
    casts for the nearest hit. Both must give the same answer."""
    geometry = WorldGeometry.from_scene(doorway_scene())
    rng = np.random.default_rng(4)
    origin = np.array([3.0, 4.0, 1.0])
    points = rng.uniform([0, 0, 0], [10, 10, 2.5], size=(5000, 3))
    fast = geometry.raycaster.visible(origin, points, margin_m=0.05)
    slow = geometry.raycaster.visible(
        origin, points, margin_m=0.05, own_box=np.full(5000, -1, dtype=np.int64)
    )
    assert np.array_equal(fast, slow)
    assert 0.3 < fast.mean() < 0.9  # both sides of the wall are sampled
