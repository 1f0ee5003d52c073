"""Observable resting points (slim_fg.search.world.SearchWorld.observable_mask and friends).

A resting point is observable for a class when some reachable robot position, with the camera
facing the point and the head tilted toward it, has it in E (EffectiveRegion.contains).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from scipy.spatial import cKDTree
from world_helpers import make_scene

from slim_fg.scene.model import Box, Obstacle
from slim_fg.scene.scene_file import load_scene
from slim_fg.search.world import PARTICLE_TO_LATTICE_M, TOP_SHARE, SearchWorld
from slim_fg.sim.detector import camera_pose
from slim_fg.view_planning.geometry import look_at_pitch

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def small_world() -> SearchWorld:
    return SearchWorld(load_scene(ROOT / "tests/data/scenes/small.yaml"))


@pytest.fixture(scope="module")
def apartment_world() -> SearchWorld:
    return SearchWorld(load_scene(ROOT / "maps/apartment.yaml"))


def furniture(obstacle_id: str, lo: tuple[float, ...], hi: tuple[float, ...]) -> Obstacle:
    """An axis-aligned box over [lo, hi] (x, y, z) [m]."""
    lo_a, hi_a = np.asarray(lo), np.asarray(hi)
    return Obstacle(obstacle_id, Box((lo_a + hi_a) / 2, hi_a - lo_a), "furniture")


@pytest.fixture(scope="module")
def cabinet_world() -> SearchWorld:
    """A 6 m x 6 m room with a closed cabinet: a shelf (top at 0.4 m) inside a shell of four
    2 cm walls and a lid (0.9-0.92 m). The shelf's resting points are enclosed; the lid's are
    in the open."""
    shelf = furniture("shelf", (3.7, 3.8, 0.0), (4.3, 4.2, 0.4))
    shell = [
        furniture("shell_west", (3.66, 3.76, 0.0), (3.68, 4.24, 0.9)),
        furniture("shell_east", (4.32, 3.76, 0.0), (4.34, 4.24, 0.9)),
        furniture("shell_south", (3.68, 3.76, 0.0), (4.32, 3.78, 0.9)),
        furniture("shell_north", (3.68, 4.22, 0.0), (4.32, 4.24, 0.9)),
        furniture("lid", (3.66, 3.76, 0.9), (4.34, 4.24, 0.92)),
    ]
    return SearchWorld(make_scene([shelf, *shell], bounds_max=(6.0, 6.0, 2.5)))


@pytest.fixture(scope="module")
def fence_world() -> SearchWorld:
    """A 14 m x 4 m hall cut by a 0.3 m fence at x = 4: the robot (start x = 1) cannot cross it,
    the camera (1 m high) sees over it; the far end is more than 5 m from every position."""
    fence = furniture("fence", (3.95, 0.0, 0.0), (4.05, 4.0, 0.3))
    return SearchWorld(make_scene([fence], bounds_max=(14.0, 4.0, 2.5), start_pose=(1.0, 2.0, 0.0)))


def nearest_index(world: SearchWorld, point: tuple[float, float, float]) -> int:
    return int(np.argmin(np.linalg.norm(world.free_points - np.asarray(point), axis=1)))


def brute_force_observable(world: SearchWorld, point: np.ndarray, class_name: str) -> bool:
    """Loop over every observer position: camera facing the point, head tilted toward it."""
    height = world.scene.sensor.camera_height_m
    for xy in world.observer_positions:
        yaw = float(np.arctan2(point[1] - xy[1], point[0] - xy[0]))
        pitch = float(look_at_pitch(xy, height, point))
        T = camera_pose(float(xy[0]), float(xy[1]), yaw, height, pitch)
        if world.region.contains(T, point[None, :], class_name)[0]:
            return True
    return False


# --- observable_mask -------------------------------------------------------------------------
def test_open_table_tops_are_observable(small_world, apartment_world):
    small = small_world.observable_mask("cup")
    assert small.shape == (small_world.free_points.shape[0],) and small.dtype == bool
    assert small[nearest_index(small_world, (2.0, 1.5, 0.8))]  # the middle of the table top
    coffee_table = next(o for o in apartment_world.scene.landmarks() if o.id == "livingroom_table")
    top = (*coffee_table.box.center[:2], coffee_table.box.z_max + 0.05)
    index = nearest_index(apartment_world, top)
    assert np.linalg.norm(apartment_world.free_points[index] - top) < 0.2
    assert apartment_world.observable_mask("cup")[index]
    assert apartment_world.observable_mask("laptop")[index]


def test_point_in_a_closed_cabinet_is_not_observable(cabinet_world):
    world = cabinet_world
    shelf = np.flatnonzero(
        np.all(np.abs(world.free_points - [4.0, 4.0, 0.45]) < [0.31, 0.21, 1e-9], axis=1)
    )
    lid = np.flatnonzero(
        np.all(np.abs(world.free_points - [4.0, 4.0, 0.97]) < [0.35, 0.25, 1e-9], axis=1)
    )
    assert shelf.size == 6 and lid.size >= 6
    for class_name in ("cup", "laptop", "large"):
        mask = world.observable_mask(class_name)
        assert not mask[shelf].any()
        assert mask[lid].all()
        for k in shelf[:2]:  # the reference agrees
            assert not brute_force_observable(world, world.free_points[k], class_name)


def test_point_beyond_range_of_every_reachable_position(fence_world):
    world = fence_world
    assert world.observer_positions[:, 0].max() < 4.0  # nothing reachable beyond the fence
    near, far = nearest_index(world, (5.5, 2.1, 0.05)), nearest_index(world, (11.1, 2.1, 0.05))
    for class_name in ("cup", "sofa", "large"):
        mask = world.observable_mask(class_name)
        assert mask[near], class_name
        assert not mask[far], class_name
    # Beyond 5 m of every position: the whole far end of the hall.
    beyond = world.free_points[:, 0] > 4.0 + 5.0
    assert beyond.sum() > 50 and not world.observable_mask("large")[beyond].any()


@pytest.mark.parametrize("class_name", ["cup", "sofa"])
@pytest.mark.parametrize("world_name", ["small_world", "apartment_world"])
def test_observable_mask_agrees_with_brute_force(request, world_name, class_name):
    world = request.getfixturevalue(world_name)
    mask = world.observable_mask(class_name)
    rng = np.random.default_rng(7)
    hidden = np.flatnonzero(~mask)
    picks = np.concatenate(
        [
            rng.choice(world.free_points.shape[0], 8, replace=False),
            rng.choice(hidden, min(4, hidden.size), replace=False),
        ]
    )
    expected = [brute_force_observable(world, world.free_points[k], class_name) for k in picks]
    assert mask[picks].tolist() == expected


def test_observable_mask_is_cached_per_class_and_read_only(small_world):
    first = small_world.observable_mask("cup")
    assert small_world.observable_mask("mug") is first  # same canonical class
    assert small_world.observable_mask("small") is not first  # size class: every box occludes
    with pytest.raises(ValueError):
        first[0] = not first[0]
    assert_array_equal(small_world.observable_points("cup"), small_world.resting_points("cup")[first])


# --- sampling and snapping -------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sample_observable_only_observable_points_with_the_top_share(apartment_world, seed):
    world = apartment_world
    n = 4000
    samples = world.sample_observable("cup", n, np.random.default_rng(seed))
    assert samples.shape == (n, 3)
    observable = world.observable_points("cup")
    distance, _ = cKDTree(observable).query(samples)
    assert np.all(distance == 0.0)
    on_top = samples[:, 2] > world.resting_points("cup")[0, 2] + 1e-9  # the floor points share one height
    sigma = np.sqrt(TOP_SHARE * (1 - TOP_SHARE) / n)
    assert abs(on_top.mean() - TOP_SHARE) < 4 * sigma


def test_sample_observable_falls_back_to_sample_free(small_world):
    world = SearchWorld(small_world.scene)
    key = world.region.resolve("cup")
    world._observable[key] = np.zeros(world.free_points.shape[0], dtype=bool)
    assert_array_equal(
        world.sample_observable("cup", 50, np.random.default_rng(3)),
        world.sample_free(50, np.random.default_rng(3)),
    )


def test_snap_to_observable_on_hand_points(cabinet_world):
    world = cabinet_world
    observable = world.observable_points("cup")
    q = world.resting_points("cup")[nearest_index(world, (1.5, 1.5, 0.05))]  # the cup centre, 5.5 cm up
    shelf_point = np.array([4.1, 4.0, 0.45])  # enclosed: snaps to the nearest lid or floor point
    points = np.array(
        [
            q + np.array([0.05, -0.03, 0.0]),
            q + np.array([0.0, 0.0, 0.55]),
            [3.0, 3.0, 2.4],
            shelf_point,
        ]
    )
    snapped, ok = world.snap_to_observable("cup", points, max_distance_m=0.6)
    nearest_lid = observable[np.argmin(np.linalg.norm(observable - shelf_point, axis=1))]
    assert ok.tolist() == [True, True, False, True]
    assert_array_equal(snapped[0], q)
    assert_array_equal(snapped[1], q)
    assert_array_equal(snapped[2], points[2])  # 2.35 m above the floor: left unchanged
    assert_array_equal(snapped[3], nearest_lid)
    assert not np.any(np.all(np.abs(observable - shelf_point) < 1e-9, axis=1))
    # A tighter radius: the second point (0.55 m away) is then left unchanged.
    snapped, ok = world.snap_to_observable("cup", points[:2], max_distance_m=0.5)
    assert ok.tolist() == [True, False]
    assert_array_equal(snapped[1], points[1])
    empty, ok = world.snap_to_observable("cup", np.zeros((0, 3)))
    assert empty.shape == (0, 3) and ok.shape == (0,)
    with pytest.raises(ValueError, match="points must have shape"):
        world.snap_to_observable("cup", np.zeros((3, 2)))
    with pytest.raises(ValueError, match="max_distance_m"):
        world.snap_to_observable("cup", points, max_distance_m=-1.0)


# --- unobservable mass -----------------------------------------------------------------------
def test_unobservable_mass_on_hand_particles(cabinet_world):
    world = cabinet_world
    floor = world.free_points[nearest_index(world, (1.5, 1.5, 0.05))]
    particles = np.array(
        [
            floor,  # on an observable point
            floor + np.array([0.0, 0.0, 0.25]),  # 0.25 m above it: still stands for it
            floor
            + np.array([0.0, 0.0, PARTICLE_TO_LATTICE_M + 0.05]),  # too far from any resting point
            [4.0, 4.0, 0.45],  # on the enclosed shelf
            [4.1, 3.9, 0.5],  # next to it, nearest resting point on the shelf
        ]
    )
    weights = np.array([0.1, 0.15, 0.2, 0.25, 0.3])
    assert world.unobservable_mass("cup", particles, weights) == pytest.approx(0.2 + 0.25 + 0.3)
    assert world.unobservable_mass("cup", particles[:2], weights[:2]) == 0.0
    assert world.unobservable_mass("cup", np.zeros((0, 3)), np.zeros(0)) == 0.0
    with pytest.raises(ValueError, match="weights must have shape"):
        world.unobservable_mass("cup", particles, weights[:3])
    with pytest.raises(ValueError, match="weights must be finite and >= 0"):
        world.unobservable_mass("cup", particles, -weights)
    with pytest.raises(ValueError, match="positions must have shape"):
        world.unobservable_mass("cup", particles[:, :2], weights)
