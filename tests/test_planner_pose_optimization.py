"""gtsam view-pose optimisation (slim_fg.view_planning.pose_optimization): Jacobians and results."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest
from gtsam.utils.numerical_derivative import numericalDerivative11

from slim_fg.location_gmm import LocationGMM
from slim_fg.view_planning import (
    PoseOptimizationConfig,
    SensorGeometry,
    ViewConfig,
    clearance_residual,
    generate_view_candidates,
    optimize_view_poses,
    view_residual,
)

SENSOR = SensorGeometry(hfov_rad=1.0472, vfov_rad=0.785, min_range_m=0.3, max_range_m=2.5)
CFG = PoseOptimizationConfig()
HEIGHT = 1.0


def box_sdf(lo: tuple[float, float], hi: tuple[float, float]):
    """Exact signed distance [m] to an axis-aligned rectangle (positive outside)."""
    lo_a, hi_a = np.asarray(lo), np.asarray(hi)
    centre, half = (lo_a + hi_a) / 2, (hi_a - lo_a) / 2

    def sdf(xy: np.ndarray) -> np.ndarray:
        q = np.abs(np.asarray(xy, dtype=float) - centre) - half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(np.max(q, axis=1), 0.0)
        return outside + inside

    return sdf


def _xyyaw(pose: gtsam.Pose2) -> np.ndarray:
    return np.array([pose.x(), pose.y(), pose.theta()])


# (pose x, y, yaw; target x, y, z; which residual is active besides the bearing)
VIEW_CASES = [
    ((0.0, 0.0, 0.3), (1.2, 0.2, 0.75), "none"),
    ((0.0, 0.0, -0.2), (3.5, 1.0, 0.75), "range (far)"),
    ((0.0, 0.0, 0.1), (0.25, 0.05, 1.0), "range (near)"),
    ((0.0, 0.0, 1.2), (1.5, 0.3, 0.75), "hfov"),
    ((0.0, 0.0, 0.0), (0.8, -0.1, 0.1), "vfov"),
    ((0.0, 0.0, 0.0), (3.0, 2.5, 0.75), "several"),
]


@pytest.mark.parametrize(("pose", "target", "case"), VIEW_CASES)
def test_view_jacobian_matches_numerical_derivative(pose, target, case) -> None:
    x0 = gtsam.Pose2(*pose)
    tgt = np.asarray(target)

    def h(p: gtsam.Pose2) -> np.ndarray:
        return view_residual(_xyyaw(p), tgt, HEIGHT, SENSOR, CFG)[0]

    r, J = view_residual(_xyyaw(x0), tgt, HEIGHT, SENSOR, CFG)
    numerical = numericalDerivative11(h, x0, 1e-6)
    np.testing.assert_allclose(J, numerical, atol=1e-6)
    active = {"none": [], "range (far)": [1], "range (near)": [1], "hfov": [2], "vfov": [3]}
    for k in active.get(case, []):
        assert r[k] > 0.0, f"{case}: residual {k} should be active, r = {r}"
    if case == "several":
        assert np.count_nonzero(r[1:]) >= 2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_view_jacobian_random_poses(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(10):
        pose = gtsam.Pose2(*rng.uniform([-3, -3, -np.pi], [3, 3, np.pi]))
        tgt = rng.uniform([-3, -3, 0.0], [3, 3, 1.5])

        def h(p: gtsam.Pose2, tgt: np.ndarray = tgt) -> np.ndarray:
            return view_residual(_xyyaw(p), tgt, HEIGHT, SENSOR, CFG)[0]

        J = view_residual(_xyyaw(pose), tgt, HEIGHT, SENSOR, CFG)[1]
        np.testing.assert_allclose(J, numericalDerivative11(h, pose, 1e-6), atol=1e-5)


@pytest.mark.parametrize(
    ("sdf", "pose", "tol"),
    [
        (
            lambda xy: 1.0 - np.asarray(xy)[:, 0] + 0.5 * np.asarray(xy)[:, 1],
            (0.95, 0.0, 0.7),
            1e-6,
        ),
        (
            lambda xy: np.linalg.norm(np.asarray(xy) - [2.0, 1.0], axis=1) - 0.5,
            (1.55, 0.9, -2.0),
            2e-3,
        ),
        (box_sdf((0.9, -3.0), (3.0, 3.0)), (1.2, 0.4, 2.8), 1e-6),
    ],
)
def test_clearance_jacobian_matches_numerical_derivative(sdf, pose, tol) -> None:
    x0 = gtsam.Pose2(*pose)
    r, J = clearance_residual(_xyyaw(x0), sdf, CFG)
    assert r[0] > 0.0  # the hinge is active in every case
    numerical = numericalDerivative11(
        lambda p: clearance_residual(_xyyaw(p), sdf, CFG)[0], x0, 1e-6
    )
    np.testing.assert_allclose(J, numerical, atol=tol)
    assert J[0, 2] == 0.0  # yaw does not move the camera


def test_custom_factor_linearisation_is_the_whitened_jacobian() -> None:
    """The gtsam plumbing: CustomFactor.linearize gives J / sigma with our residuals."""
    x0 = gtsam.Pose2(0.0, 0.0, 1.2)
    tgt = np.array([1.5, 0.3, 0.75])
    sigmas = np.array(
        [CFG.lookat_sigma_rad, CFG.range_sigma_m, CFG.fov_sigma_rad, CFG.fov_sigma_rad]
    )

    def error(this, values, jacobians):
        r, J = view_residual(_xyyaw(values.atPose2(this.keys()[0])), tgt, HEIGHT, SENSOR, CFG)
        if jacobians is not None:
            jacobians[0] = J
        return r

    factor = gtsam.CustomFactor(gtsam.noiseModel.Diagonal.Sigmas(sigmas), [0], error)
    values = gtsam.Values()
    values.insert(0, x0)
    A, b = factor.linearize(values).jacobian()
    r, J = view_residual(_xyyaw(x0), tgt, HEIGHT, SENSOR, CFG)
    np.testing.assert_allclose(A, J / sigmas[:, None], atol=1e-9)
    np.testing.assert_allclose(b, -r / sigmas, atol=1e-9)


def test_optimised_poses_are_collision_free_and_look_at_the_mean() -> None:
    """A wall fills x in [0.7, 3]: the three candidates east of the cup start inside it."""
    sdf = box_sdf((0.7, -3.0), (3.0, 3.0))
    gmm = LocationGMM(means=[[0.0, 0.0, 0.9]], covariances=[0.01 * np.eye(3)], weights=[1.0])
    cands = generate_view_candidates(gmm, ViewConfig(radius_m=1.2, n_candidates=8))
    assert np.count_nonzero(sdf(cands.poses_xyyaw[:, :2]) <= 0.0) == 3
    result = optimize_view_poses(cands, sdf, SENSOR, CFG)
    assert np.all(result.feasible)
    assert np.all(result.clearance_m > 0.0)
    np.testing.assert_allclose(result.clearance_m[[0, 1, 7]], CFG.clearance_margin_m, atol=1e-3)
    assert np.all(result.bearing_error_rad < 1e-3)
    # candidates that were already free and looking at the mean do not move
    np.testing.assert_allclose(
        result.candidates.poses_xyyaw[2:7], cands.poses_xyyaw[2:7], atol=1e-6
    )
    dist = np.linalg.norm(result.candidates.poses_xyyaw[:, :2], axis=1)
    assert np.all((dist > SENSOR.min_range_m) & (dist < SENSOR.max_range_m))
    assert np.all(result.iterations <= CFG.max_iterations)
    # the five free candidates were already optimal and skipped the solver
    np.testing.assert_array_equal(result.iterations[2:7], 0)
    assert np.all(result.iterations[[0, 1, 7]] >= 1)


def test_settled_shortcut_equals_solving() -> None:
    """A free candidate that skips the solver is where Levenberg-Marquardt would leave it."""
    gmm = LocationGMM(means=[[0.0, 0.0, 0.9]], covariances=[0.01 * np.eye(3)], weights=[1.0])
    cands = generate_view_candidates(gmm, ViewConfig(radius_m=1.2, n_candidates=4))
    free = lambda xy: np.full(len(xy), 5.0)  # noqa: E731
    skipped = optimize_view_poses(cands, free, SENSOR, CFG)
    nudged = cands.with_poses(cands.poses_xyyaw + np.array([0.0, 0.0, 1e-3]))  # no shortcut
    solved = optimize_view_poses(nudged, free, SENSOR, CFG)
    np.testing.assert_array_equal(skipped.iterations, 0)
    assert np.all(solved.iterations >= 1)
    np.testing.assert_allclose(
        solved.candidates.poses_xyyaw, skipped.candidates.poses_xyyaw, atol=1e-4
    )


def test_impossible_candidates_are_dropped() -> None:
    """A cup 0.5 m from a wall on its east: from the east side, no pose sees it within the vfov."""
    sdf = box_sdf((1.0, -3.0), (3.0, 3.0))
    gmm = LocationGMM(means=[[0.5, 0.0, 0.75]], covariances=[0.01 * np.eye(3)], weights=[1.0])
    cands = generate_view_candidates(gmm, ViewConfig(radius_m=1.2, n_candidates=8))
    result = optimize_view_poses(cands, sdf, SENSOR, CFG)
    assert not result.feasible[0]  # pushed out of the wall, but then too close for the vfov
    assert result.clearance_m[0] > 0.0 and not result.target_in_region[0]
    assert np.all(result.feasible[2:7])
    # whatever the optimiser does, a feasible pose is never in collision and always sees the mean
    assert np.all(result.clearance_m[result.feasible] > 0.0)
    for pose, target in zip(
        result.candidates.T_world_camera[result.feasible], cands.targets[result.feasible]
    ):
        assert SENSOR.contains(pose, target[None])[0]


def test_region_callable_decides_feasibility() -> None:
    """The caller's region test (e.g. with occlusion) overrides the frustum."""
    gmm = LocationGMM(means=[[0.0, 0.0, 0.75]], covariances=[0.01 * np.eye(3)], weights=[1.0])
    cands = generate_view_candidates(gmm, ViewConfig(n_candidates=4))
    free = lambda xy: np.full(len(xy), 5.0)  # noqa: E731
    north_blocked = lambda T, pts: np.array([T[1, 3] < 0.5] * len(pts))  # noqa: E731
    result = optimize_view_poses(cands, free, SENSOR, CFG, in_region=north_blocked)
    np.testing.assert_array_equal(result.feasible, [True, False, True, True])


def test_nan_clearance_is_infeasible() -> None:
    gmm = LocationGMM(means=[[0.0, 0.0, 0.75]], covariances=[0.01 * np.eye(3)], weights=[1.0])
    cands = generate_view_candidates(gmm, ViewConfig(n_candidates=4))
    result = optimize_view_poses(cands, lambda xy: np.full(len(xy), np.nan), SENSOR, CFG)
    assert not np.any(result.feasible)
    assert np.all(result.clearance_m == -np.inf)


def test_pairwise_region_gives_the_per_candidate_answer() -> None:
    """``in_region_pairs`` (one call for all candidates) decides as ``in_region`` pose by pose."""
    gmm = LocationGMM(
        means=[[0.0, 0.0, 0.75], [3.0, 1.0, 0.9]],
        covariances=[0.01 * np.eye(3)] * 2,
        weights=[0.6, 0.4],
    )
    cands = generate_view_candidates(gmm, ViewConfig(n_candidates=6))
    free = lambda xy: np.full(len(xy), 5.0)  # noqa: E731
    # E: the frustum, and nothing north of y = 0.5 (stands for an occluder)
    region = lambda T, pts: SENSOR.contains(T, pts) & (T[1, 3] < 0.5)  # noqa: E731
    calls: list[int] = []

    def pairs(T: np.ndarray, pts: np.ndarray) -> np.ndarray:
        calls.append(len(T))
        return np.array([bool(region(T[k], pts[k : k + 1])[0]) for k in range(len(T))])

    one_by_one = optimize_view_poses(cands, free, SENSOR, CFG, in_region=region)
    batched = optimize_view_poses(cands, free, SENSOR, CFG, in_region=region, in_region_pairs=pairs)
    np.testing.assert_array_equal(batched.feasible, one_by_one.feasible)
    np.testing.assert_array_equal(batched.candidates.poses_xyyaw, one_by_one.candidates.poses_xyyaw)
    assert 0 < one_by_one.feasible.sum() < len(cands)  # both answers occur
    assert calls == [len(cands)]  # one call for every candidate with clearance


def test_clearance_hinge_off_probes_the_pose_only() -> None:
    """With clearance above the margin the residual and Jacobian are 0 and no gradient is probed."""
    probed: list[int] = []

    def sdf(xy: np.ndarray) -> np.ndarray:
        probed.append(len(xy))
        return np.full(len(xy), 1.0)

    r, J = clearance_residual(np.array([0.3, -0.2, 1.0]), sdf, CFG)
    assert r.tolist() == [0.0] and J.tolist() == [[0.0, 0.0, 0.0]]
    assert probed == [1]
