"""Voxel occupancy, oriented boxes and batched ray casting (slim_fg.scene.voxel_map / ray_casting)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from world_helpers import doorway_scene, landmark, make_scene

from slim_fg.errors import SceneError
from slim_fg.scene.model import Box, Obstacle
from slim_fg.scene.ray_casting import BoxRaycaster, box_arrays, box_corners
from slim_fg.scene.scene_file import load_scene
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import EffectiveRegion, camera_poses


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


# --- batched E: EffectiveRegion.contains_many / contains_pairs -------------------------------
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", params=["maps/apartment.yaml", "tests/data/scenes/small.yaml"])
def region_of_scene(request: pytest.FixtureRequest) -> EffectiveRegion:
    scene = load_scene(ROOT / request.param)
    return EffectiveRegion(WorldGeometry.from_scene(scene), scene.sensor)


def random_poses_and_points(
    region: EffectiveRegion, n: int, m: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random camera poses (pitch in [-0.8, 0.8] rad) and ``m`` points [m]: half near the
    cameras (many in range and view), half uniform over (and a little beyond) the bounds."""
    rng = np.random.default_rng(seed)
    scene = region.geometry.scene
    lo, hi = np.asarray(scene.bounds_min), np.asarray(scene.bounds_max)
    xy_yaw = np.column_stack(
        [rng.uniform(lo[:2], hi[:2], size=(n, 2)), rng.uniform(-np.pi, np.pi, n)]
    )
    T = camera_poses(xy_yaw, scene.sensor.camera_height_m, rng.uniform(-0.8, 0.8, n))
    near = xy_yaw[rng.integers(0, n, m // 2), :2] + rng.uniform(-3.0, 3.0, size=(m // 2, 2))
    near = np.column_stack([near, rng.uniform(0.0, 2.0, m // 2)])
    far = rng.uniform(lo - 0.3, hi + 0.3, size=(m - m // 2, 3))
    return T, np.vstack([near, far])


@pytest.mark.parametrize("class_name", ["cup", "table", "large"])
def test_contains_many_equals_the_per_pose_loop(region_of_scene, class_name):
    region = region_of_scene
    for seed in (0, 1):
        T, points = random_poses_and_points(region, 40, 600, seed)
        many = region.contains_many(T, points, class_name)
        loop = np.stack([region.contains(T[k], points, class_name) for k in range(len(T))])
        assert many.shape == (40, 600) and many.dtype == bool
        assert np.array_equal(many, loop)
        assert 20 <= many.sum() <= 0.5 * many.size  # both answers occur


def test_contains_many_chunking_and_contains_pairs(region_of_scene):
    region = region_of_scene
    T, points = random_poses_and_points(region, 13, 301, 2)
    full = region.contains_many(T, points, "mid")
    chunked = EffectiveRegion(region.geometry, region.sensor)
    chunked.max_pairs_per_chunk = 97  # several pose chunks and point chunks
    assert np.array_equal(chunked.contains_many(T, points, "mid"), full)
    chunked.max_pairs_per_chunk = 5
    assert np.array_equal(chunked.contains_many(T, points, "mid"), full)
    # Pairs: pose k with point j, for every (k, j) of the grid.
    k, j = np.meshgrid(np.arange(13), np.arange(301), indexing="ij")
    pairs = chunked.contains_pairs(T[k.ravel()], points[j.ravel()], "mid")
    assert np.array_equal(pairs.reshape(13, 301), full)


def test_contains_many_edge_cases_and_bad_shapes(region_of_scene):
    region = region_of_scene
    T, points = random_poses_and_points(region, 3, 10, 3)
    assert region.contains_many(T[:0], points, "cup").shape == (0, 10)
    assert region.contains_many(T, points[:0], "cup").shape == (3, 0)
    assert region.contains_many(np.zeros((0, 4, 4)), np.zeros((0, 3)), "cup").shape == (0, 0)
    assert region.contains_pairs(T[:0], points[:0], "cup").shape == (0,)
    with pytest.raises(ValueError, match="T_world_camera must have shape"):
        region.contains_many(T[0], points, "cup")
    with pytest.raises(ValueError, match="T_world_camera must have shape"):
        region.contains_many(T[:, :3, :], points, "cup")
    bad = T.copy()
    bad[0, 0, 3] = np.nan
    with pytest.raises(ValueError, match="T_world_camera must be finite"):
        region.contains_many(bad, points, "cup")
    with pytest.raises(ValueError, match="points must have shape"):
        region.contains_many(T, points[:, :2], "cup")
    with pytest.raises(ValueError, match="points must have one row per pose"):
        region.contains_pairs(T, points, "cup")


def test_any_hit_with_one_origin_per_segment():
    geometry = WorldGeometry.from_scene(doorway_scene())
    rng = np.random.default_rng(5)
    origins = rng.uniform([0, 0, 0], [10, 10, 2.5], size=(400, 3))
    segments = rng.uniform(-4.0, 4.0, size=(400, 3))
    caster = geometry.raycaster
    batched = caster.any_hit(origins, segments)
    one_by_one = np.array([caster.any_hit(o, s[None, :])[0] for o, s in zip(origins, segments)])
    assert np.array_equal(batched, one_by_one)
    assert 0.1 < batched.mean() < 0.9
    with pytest.raises(ValueError, match="origins must have shape"):
        caster.any_hit(origins[:3], segments)
