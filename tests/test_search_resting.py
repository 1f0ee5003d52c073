"""The target's observable resting points and the views' evidence map (slim_fg.search.resting)."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.location_belief import MeasurementConfig
from slim_fg.observation import Detection, Observation
from slim_fg.search.resting import CELL_MISS, ObservableResting
from slim_fg.search.world import SearchWorld


@pytest.fixture(scope="module")
def world() -> SearchWorld:
    from slim_fg.scene.scene_file import load_scene

    return SearchWorld(load_scene("tests/data/scenes/small.yaml"))


def _half_plane(limit: float):  # type: ignore[no-untyped-def]
    def in_region(points: np.ndarray, class_name: str) -> np.ndarray:
        return points[:, 0] < limit

    return in_region


def test_a_negative_view_marks_what_it_saw(world: SearchWorld) -> None:
    resting = ObservableResting(world, "cup", MeasurementConfig.for_detector(0.9, 0.01))
    resting.add_view(Observation(np.eye(4), (), _half_plane(1.0)))
    seen = (resting.points[:, 0] < 1.0) & resting.observable
    ratio = np.log(0.1 / 0.99)
    assert np.allclose(resting.log_map[seen], ratio)
    assert np.all(resting.log_map[~seen] == 0.0)
    # a second view of the same place adds again; a view with a cup detection adds nothing
    resting.add_view(Observation(np.eye(4), (), _half_plane(1.0)))
    resting.add_view(Observation(np.eye(4), (Detection("cup", np.zeros(3)),), _half_plane(5.0)))
    assert np.allclose(resting.log_map[seen], 2 * ratio)
    assert np.all(resting.log_map[~seen] == 0.0)
    # a particle takes the value of its nearest lattice point within 0.3 m, else 0
    inside = resting.points[np.flatnonzero(seen)[0]]
    assert resting.log_evidence(np.array([inside + np.array([0.05, 0.0, 0.0]), [50.0, 50.0, 0.0]])).tolist() == [
        pytest.approx(2 * ratio),
        0.0,
    ]


def test_the_perfect_detector_still_leaves_a_seen_cell_its_cell_miss_share(world: SearchWorld) -> None:
    resting = ObservableResting(world, "cup", MeasurementConfig.for_detector(1.0, 0.0))
    resting.add_view(Observation(np.eye(4), (), _half_plane(1.0)))
    seen = (resting.points[:, 0] < 1.0) & resting.observable
    assert np.allclose(resting.log_map[seen], np.log(CELL_MISS))
    assert 0.0 < resting.cleared_share() < 1.0


def test_samples_and_snaps_are_observable_points_at_the_cup_centre_height(world: SearchWorld) -> None:
    resting = ObservableResting(world, "cup", MeasurementConfig())
    observable = world.observable_points("cup")
    drawn = resting.sample(500, np.random.default_rng(0))
    assert np.all(np.min(np.linalg.norm(drawn[:, None] - observable[None], axis=2), axis=1) == 0.0)
    floor_height = world.resting_points("cup")[0, 2]
    assert floor_height == pytest.approx(world.scene.bounds_min[2] + 0.11 / 2)  # cup 11 cm tall
    snapped, ok = resting.snap(drawn + np.array([0.04, -0.03, 0.02]))
    assert ok.all() and np.allclose(snapped, drawn)


def test_spread_keeps_each_particles_mass_on_its_own_surface_and_off_seen_cells(world: SearchWorld) -> None:
    resting = ObservableResting(world, "cup", MeasurementConfig.for_detector(1.0, 0.0))
    points = resting.points[resting.observable]
    n_floor = int(resting.observable[: world.floor_points.shape[0]].sum())
    top, floor = points[n_floor], points[0]  # one furniture-top point, one floor point
    assert top[2] - floor[2] > 0.3
    cloud, mass = resting.spread(np.array([top, floor]), np.array([0.7, 0.3]), 0.5, 0.0)
    assert cloud.shape == points.shape and mass.sum() == pytest.approx(1.0)
    on_top = cloud[:, 2] > floor[2] + 0.2
    assert mass[on_top].sum() == pytest.approx(0.7)  # the top particle's mass stays on tops
    near = np.linalg.norm(cloud[:, :2] - top[:2], axis=1) <= 1.0
    assert mass[on_top & ~near].sum() == 0.0  # ... within 2 bandwidths of it
    # a view that saw the floor particle's neighbourhood moves its mass to unseen floor cells
    resting.add_view(Observation(np.eye(4), (), _half_plane(float(floor[0]) + 0.25)))
    _, after = resting.spread(np.array([top, floor]), np.array([0.7, 0.3]), 0.5, 0.0)
    seen = cloud[:, 0] < float(floor[0]) + 0.25
    moved = (mass > 0) & ~on_top
    ratio = after[moved] / mass[moved]  # per point: seen cells keep CELL_MISS of the unseen ones' gain
    assert (moved & seen).any() and (moved & ~seen).any()
    assert np.allclose(ratio[seen[moved]], CELL_MISS * ratio[~seen[moved]][0])
    assert after[~on_top].sum() == pytest.approx(0.3)  # the particle keeps its mass
    # the uniform share, like the prior: top_share of it spread evenly over the unseen tops, the
    # rest evenly over the unseen floor
    _, uniform = resting.spread(np.array([top]), np.array([1.0]), 0.5, 1.0)
    far = ~near & ~seen
    for kind in (on_top, ~on_top):
        part = uniform[far & kind]
        assert part.size and np.allclose(part, part[0]) and part[0] > 0.0


def test_spread_uniform_share_goes_to_tops_in_top_share(world: SearchWorld) -> None:
    points = world.resting_points("cup")[world.observable_mask("cup")]
    on_top = np.flatnonzero(world.observable_mask("cup")) >= world.floor_points.shape[0]
    for top_share in (0.5, 0.98):
        resting = ObservableResting(world, "cup", MeasurementConfig.for_detector(1.0, 0.0), top_share)
        # all the mass uniform (share 1 against a particle of weight ~0): tops get top_share of it
        _, mass = resting.spread(points[:1], np.array([1.0]), 0.5, 1e6)
        assert mass[on_top].sum() == pytest.approx(top_share, abs=1e-4)
        drawn = resting.sample(4000, np.random.default_rng(5))
        share = np.mean(drawn[:, 2] > points[~on_top][0, 2] + 0.2)
        assert abs(share - top_share) < 4 * np.sqrt(top_share * (1 - top_share) / 4000) + 1e-9
    with pytest.raises(ValueError, match="top_share"):
        ObservableResting(world, "cup", MeasurementConfig(), 1.5)


def test_spread_pooled_into_cells_keeps_the_mass_and_its_place(world: SearchWorld) -> None:
    resting = ObservableResting(world, "cup", MeasurementConfig())
    points = resting.points[resting.observable]
    particles = points[[0, len(points) // 2, -1]]
    fine_xyz, fine = resting.spread(particles, np.array([0.5, 0.3, 0.2]), 0.5, 0.02)
    cells_xyz, cells = resting.spread(particles, np.array([0.5, 0.3, 0.2]), 0.5, 0.02, cell_m=0.4)
    assert cells.sum() == pytest.approx(1.0) and cells_xyz.shape[0] < 0.5 * fine_xyz.shape[0]
    # the mass-weighted mean position is the same (a cell's centroid is its points' mean)
    assert np.allclose(cells @ cells_xyz, fine @ fine_xyz, atol=0.1)
    # cells never mix surfaces of different heights
    assert set(np.round(cells_xyz[:, 2], 3)) <= set(np.round(fine_xyz[:, 2], 3))
