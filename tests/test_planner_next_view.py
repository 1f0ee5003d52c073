"""One planning step (slim_fg.view_planning.next_view.select_next_view)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slim_fg.location_gmm import LocationGMM
from slim_fg.view_planning import (
    NoFeasibleViewError,
    PlannerConfig,
    ViewConfig,
    camera_poses,
)
from slim_fg.view_planning import select_next_view as _select_next_view


def _paper(config: PlannerConfig | None) -> PlannerConfig:
    cfg = config or PlannerConfig()
    return replace(cfg, omega="component-weight", utility=replace(cfg.utility, form="paper"))


def select_next_view(*args, **kwargs):  # type: ignore[no-untyped-def]
    """The paper's form (omega_n = component weight, eq. 6/7 as printed): GMMs, no particles."""
    args = list(args)
    if len(args) >= 8:
        args[7] = _paper(args[7])
    else:
        kwargs["config"] = _paper(kwargs.get("config"))
    return _select_next_view(*args, **kwargs)


def _gmm(means, weights) -> LocationGMM:
    k = len(weights)
    return LocationGMM(
        means=means, covariances=np.tile(0.02 * np.eye(3), (k, 1, 1)), weights=weights
    )


def free(xy: np.ndarray) -> np.ndarray:
    return np.full(len(xy), 5.0)


def test_picks_the_heavier_nearer_component() -> None:
    target = _gmm([[-6.0, 0.0, 0.75], [2.0, 0.0, 0.75]], [0.3, 0.7])
    choice = select_next_view(
        target, {}, {}, np.zeros(2), None, free, None, target_class="cup", method="direct"
    )
    assert choice.component == 1
    # the best candidate is the one on the robot's side of the heavy component
    np.testing.assert_allclose(choice.pose_xyyaw, [0.8, 0.0, 0.0], atol=1e-6)
    # the head tilts toward the component mean 1.2 m ahead and 0.25 m below the camera
    pitch = np.arctan2(1.0 - 0.75, 1.2)
    np.testing.assert_allclose(choice.T_world_camera, camera_poses(choice.pose_xyyaw, 1.0, pitch))
    assert choice.utility == pytest.approx(0.7 + 0.1 / np.arctan(0.5 * 0.8))
    assert np.all(choice.feasible)
    assert choice.utility == np.max(choice.utilities)
    assert set(choice.timings_s) == {
        "candidates",
        "optimization",
        "navigation",
        "landmarks",
        "utility",
        "total",
    }
    assert len(choice.candidates) == 16


def test_nav_distance_callable_is_used_and_unreachable_poses_are_dropped() -> None:
    target = _gmm([[2.0, 0.0, 0.75], [-6.0, 0.0, 0.75]], [0.7, 0.3])
    calls = []

    def nav(goals: np.ndarray) -> np.ndarray:
        calls.append(goals.shape)
        d = np.linalg.norm(goals, axis=1)
        return np.where(goals[:, 0] > 0.0, np.inf, d)  # the east half is unreachable

    choice = select_next_view(
        target, {}, {}, np.zeros(2), nav, free, None, target_class="cup", method="direct"
    )
    assert calls == [(16, 2)]  # one call for all feasible candidates
    assert choice.component == 1
    assert choice.pose_xyyaw[0] <= 0.0
    assert np.all(choice.utilities[~choice.feasible] == -np.inf)
    assert np.all(np.isfinite(choice.utilities[choice.feasible]))


def test_hybrid_prefers_the_side_where_a_cooccurring_landmark_is() -> None:
    """Two equal-distance components, 0.55 / 0.45; a table (CoOccur 0.9) sits under the lighter."""
    target = _gmm([[3.0, 0.0, 0.75], [-3.0, 0.0, 0.75]], [0.55, 0.45])
    table = _gmm([[-3.0, 0.0, 0.7]], [1.0])
    sofa = _gmm([[3.0, 0.0, 0.7]], [1.0])  # sits under the heavier, but never co-occurs
    args = (
        target,
        {"table": table, "sofa": sofa},
        {"table": 0.9, "sofa": 0.0},
        np.zeros(2),
        None,
        free,
        None,
    )
    direct = select_next_view(*args, target_class="cup", method="direct")
    hybrid = select_next_view(*args, target_class="cup", method="hybrid")
    assert direct.component == 0
    assert hybrid.component == 1
    assert np.all(hybrid.utilities >= direct.utilities)
    assert hybrid.landmark_bonus[hybrid.index] == pytest.approx(0.9)
    assert np.all(hybrid.landmark_bonus[hybrid.candidates.component == 0] == 0.0)
    assert np.all(direct.landmark_bonus == 0.0)


def test_region_callable_gets_the_class_names() -> None:
    seen: set[str] = set()

    def region(T: np.ndarray, points: np.ndarray, class_name: str) -> np.ndarray:
        seen.add(class_name)
        return np.ones(len(points), dtype=bool)

    target = _gmm([[1.0, 1.0, 0.75]], [1.0])
    select_next_view(
        target,
        {"table": _gmm([[1.0, 1.0, 0.4]], [1.0])},
        {"table": 0.5},
        np.zeros(2),
        None,
        free,
        region,
        target_class="cup",
    )
    assert seen == {"cup", "table"}


def test_fallback_radius_then_error() -> None:
    target = _gmm([[0.0, 0.0, 0.75]], [1.0])

    # free only in a ring 1.6-2.0 m from the mean, flat (no gradient to follow) inside it: the
    # 1.2 m and 0.84 m circles fail, the 1.8 m fallback works
    def ring(xy: np.ndarray) -> np.ndarray:
        r = np.linalg.norm(xy, axis=1)
        return np.where(r < 1.6, -1.0, 0.2 - np.abs(r - 1.8))

    cfg = PlannerConfig(view=ViewConfig(radius_m=1.2, n_candidates=8))
    choice = select_next_view(
        target, {}, {}, np.array([3.0, 0.0]), None, ring, None, cfg, target_class="cup"
    )
    assert choice.radius_m == pytest.approx(1.8)
    assert np.all(ring(choice.candidates.poses_xyyaw[choice.feasible, :2]) > 0.0)
    walls = lambda xy: np.full(len(xy), -1.0)  # noqa: E731
    with pytest.raises(NoFeasibleViewError, match="no feasible view pose for 'cup'"):
        select_next_view(target, {}, {}, np.zeros(2), None, walls, None, target_class="cup")


def test_bad_input_raises() -> None:
    target = _gmm([[0.0, 0.0, 0.75]], [1.0])
    with pytest.raises(ValueError, match="method must be"):
        select_next_view(
            target, {}, {}, np.zeros(2), None, free, None, target_class="cup", method="x"
        )  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="robot_xy"):
        select_next_view(target, {}, {}, np.zeros(3), None, free, None, target_class="cup")
    with pytest.raises(ValueError, match=r"cooccurrence lacks landmarks \['table'\]"):
        select_next_view(
            target, {"table": target}, {}, np.zeros(2), None, free, None, target_class="cup"
        )


def test_planner_config_from_sensor_config() -> None:
    from types import SimpleNamespace

    sensor = SimpleNamespace(
        hfov_rad=1.0,
        vfov_rad=0.8,
        min_range_m=0.3,
        camera_height_m=1.1,
        range_by_size_m={"small": 2.5, "mid": 4.0, "large": 5.0},
    )
    cfg = PlannerConfig.from_sensor_config(sensor, "large", view=ViewConfig(radius_m=2.0))
    assert cfg.view.camera_height_m == 1.1 and cfg.view.radius_m == 2.0
    assert cfg.sensor.max_range_m == 5.0 and cfg.sensor.vfov_rad == 0.8


def test_landmark_mass_term_uses_the_cloud_class_and_cooccurrence() -> None:
    from slim_fg.view_planning.next_view import ParticleCloud, _landmark_mass_terms

    calls = []

    def many(T, points, class_name):  # type: ignore[no-untyped-def]
        calls.append(class_name)
        return np.array([[True, False], [True, True]])  # pose 0 sees particle 0, pose 1 both

    clouds = {
        "table": ParticleCloud(np.zeros((2, 3)), np.array([0.25, 0.75]), "cup"),
        "sofa": ParticleCloud(np.zeros((2, 3)), np.array([0.5, 0.5])),
        "bed": ParticleCloud(np.zeros((2, 3)), np.array([0.5, 0.5])),
    }
    score, visible = _landmark_mass_terms(np.zeros((2, 4, 4)), clouds, {"table": 0.8, "sofa": 0.5, "bed": 0.0}, many)
    assert calls == ["cup", "sofa"]  # the table's points in the cup's E; bed (CoOccur 0) skipped
    np.testing.assert_allclose(score, [1.0, 1.0])
    np.testing.assert_allclose(visible, [[0.8 * 0.25, 0.5 * 0.5], [0.8, 0.5]])


def _visible_mass_planner(exact_mass, rerank: int = 8):  # type: ignore[no-untyped-def]
    """Two heavy spots 4 m apart; the first pass sees 0.6 at the east one, 0.4 at the west one."""
    from slim_fg.view_planning.next_view import ParticleCloud

    points = np.array([[3.0, 0.0, 0.75], [-3.0, 0.0, 0.75]])
    cloud = ParticleCloud(points, np.array([0.6, 0.4]))
    target = _gmm(points.tolist(), [0.6, 0.4])
    cfg = replace(PlannerConfig(), particle_anchors=0, rerank_candidates=rerank)
    return _select_next_view(
        target, {}, {}, np.zeros(2), None, free, None, cfg, target_class="cup", method="direct",
        target_particles=cloud, exact_mass=exact_mass,
    )


def test_rerank_uses_the_exact_mass_of_the_best_candidates() -> None:
    # The update will remove only 0.1 at the east spot (E cuts its cells; the rest is already
    # seen): the planner must go west, and report the mass it will really see there.
    def exact(T):  # type: ignore[no-untyped-def]
        return np.where(T[:, 0, 3] > 0.0, 0.1, 0.4)

    calls: list[int] = []

    def counted(T):  # type: ignore[no-untyped-def]
        calls.append(T.shape[0])
        return exact(T)

    choice = _visible_mass_planner(counted)
    assert choice.pose_xyyaw[0] < 0.0
    assert choice.visible_mass[choice.index] == pytest.approx(0.4)
    assert calls and max(calls) <= 8  # a few poses at a time, not every candidate
    assert np.isfinite(choice.utility) and choice.utility == np.max(choice.utilities)
    # without re-scoring, the first pass's 0.6 wins
    assert _visible_mass_planner(counted, rerank=0).pose_xyyaw[0] > 0.0


def test_rerank_drops_a_candidate_that_sees_too_little() -> None:
    def exact(T):  # type: ignore[no-untyped-def]
        return np.where(T[:, 0, 3] > 0.0, 0.0, 0.4)  # the east spot is already seen

    choice = _visible_mass_planner(exact)
    assert choice.pose_xyyaw[0] < 0.0
    east = choice.candidates.poses_xyyaw[:, 0] > 0.0
    assert not np.any(choice.feasible[east & np.isfinite(choice.visible_mass) & (choice.visible_mass == 0.0)])
