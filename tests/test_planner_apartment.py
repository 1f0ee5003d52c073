"""The planner on the bundled apartment: real navigation grid (clearance, Dijkstra) and ray-cast E."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slim_fg.location_gmm import fit_location_gmm
from slim_fg.view_planning import PlannerConfig, select_next_view


@pytest.fixture(scope="module")
def apartment():
    from slim_fg.scene.navigation import NavigationGrid
    from slim_fg.scene.scene_file import load_scene
    from slim_fg.sim.detector import Detector

    scene = load_scene()
    return scene, NavigationGrid.from_scene(scene), Detector(scene)


def test_next_view_in_the_apartment_sees_the_cup(apartment) -> None:
    scene, grid, detector = apartment
    cup = scene.target("cup")
    rng = np.random.default_rng(0)
    particles = np.vstack(
        [p.center + rng.normal(0.0, [0.2, 0.2, 0.01], size=(33, 3)) for p in cup.placements]
    )
    gmm = fit_location_gmm(particles, np.zeros(len(particles)), rng=rng)
    assert gmm.n_components == 3
    landmarks = {
        o.id: fit_location_gmm(
            o.box.center + rng.normal(0.0, 0.1, size=(100, 3)), np.zeros(100), rng=rng
        )
        for o in scene.landmarks()
        if o.id in ("sink1", "livingroom_table", "sofa")
    }
    class_of = {o.id: o.class_name for o in scene.objects}

    def region(T: np.ndarray, points: np.ndarray, name: str) -> np.ndarray:
        return detector.effective_region(T, points, class_of.get(name, name))

    cfg = PlannerConfig.from_sensor_config(scene.sensor, "small")
    cfg = replace(cfg, omega="component-weight", utility=replace(cfg.utility, form="paper"))
    start = np.asarray(scene.start_pose[:2], dtype=float)
    nav = grid.distances_from(start).at
    choices = {
        method: select_next_view(
            gmm,
            landmarks,
            dict.fromkeys(landmarks, 0.6),
            start,
            nav,
            grid.clearance_m,
            region,
            cfg,
            target_class="cup",
            method=method,
        )
        for method in ("direct", "hybrid")
    }
    direct, hybrid = choices["direct"], choices["hybrid"]
    feasible = direct.feasible
    np.testing.assert_array_equal(hybrid.feasible, feasible)  # same candidates, same solver
    assert 12 <= feasible.sum() < len(direct.candidates) == 24  # some circles cross walls
    assert np.all(grid.clearance_m(direct.candidates.poses_xyyaw[feasible, :2]) > 0.0)
    assert np.all(np.isfinite(direct.nav_distance_m[feasible]))
    assert np.all(direct.optimization.bearing_error_rad[feasible] < 0.01)
    assert np.all(hybrid.utilities[feasible] >= direct.utilities[feasible])
    assert np.any(hybrid.landmark_bonus > 0.0)  # the sink and the table are seen from some poses
    for choice in (direct, hybrid):
        mean = gmm.means[choice.component]
        assert region(choice.T_world_camera, mean[None], "cup")[0]
        assert min(np.linalg.norm(p.center - mean) for p in cup.placements) < 0.2
    # the cup's box stands at placement 0 (kitchen counter); a view of that component detects it
    if np.linalg.norm(gmm.means[direct.component] - cup.placements[0].center) < 0.2:
        ids = [o.id for o in scene.objects]
        assert detector.detectable(direct.T_world_camera)[ids.index("cup")]
