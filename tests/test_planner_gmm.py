"""Location GMMs (slim_fg.location_gmm): weights, covariances, model selection, degenerate clouds."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.location_gmm import GMMConfig, LocationGMM, fit_location_gmm, systematic_resample


def _two_clusters(rng: np.random.Generator, n: int = 100) -> np.ndarray:
    """70 % of the points around (0, 0, 0.75), 30 % around (4, 3, 0.4) [m]."""
    n_a = round(0.7 * n)
    return np.vstack(
        [
            rng.normal([0.0, 0.0, 0.75], [0.2, 0.2, 0.02], size=(n_a, 3)),
            rng.normal([4.0, 3.0, 0.40], [0.3, 0.3, 0.02], size=(n - n_a, 3)),
        ]
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_clusters_equal_weights(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = _two_clusters(rng)
    gmm = fit_location_gmm(points, np.zeros(100), rng=rng)
    assert gmm.n_components == 2
    np.testing.assert_allclose(gmm.weights, [0.7, 0.3], atol=0.03)
    np.testing.assert_allclose(gmm.means[0], [0.0, 0.0, 0.75], atol=0.1)
    np.testing.assert_allclose(gmm.means[1], [4.0, 3.0, 0.40], atol=0.15)
    assert gmm.weights.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.linalg.eigvalsh(gmm.covariances) > 0.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bayesian_mass_per_cluster(seed: int) -> None:
    """The Dirichlet-process fit may split a cluster, but the mass near each cluster is right."""
    rng = np.random.default_rng(seed)
    points = _two_clusters(rng)
    gmm = fit_location_gmm(points, np.zeros(100), GMMConfig(criterion="bayesian"), rng=rng)
    assert gmm.criterion == "bayesian"
    assert 2 <= gmm.n_components <= 4
    near_b = np.linalg.norm(gmm.means[:, :2] - [4.0, 3.0], axis=1) < 1.0
    assert gmm.weights[~near_b].sum() == pytest.approx(0.7, abs=0.03)
    assert gmm.weights[near_b].sum() == pytest.approx(0.3, abs=0.03)
    assert np.all(gmm.weights >= GMMConfig().prune_weight)
    assert np.all(np.linalg.eigvalsh(gmm.covariances) > 0.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_clusters_by_log_weights(seed: int) -> None:
    """50 particles per cluster, weighted 0.7 / 0.3: the resampling turns weights into counts."""
    rng = np.random.default_rng(seed)
    points = np.vstack(
        [
            rng.normal([1.0, 1.0, 0.75], 0.15, size=(50, 3)),
            rng.normal([-3.0, 2.0, 0.75], 0.15, size=(50, 3)),
        ]
    )
    log_w = np.log(np.r_[np.full(50, 0.7 / 50), np.full(50, 0.3 / 50)]) + 5.0  # unnormalised
    gmm = fit_location_gmm(points, log_w, rng=rng)
    assert gmm.n_components == 2
    np.testing.assert_allclose(gmm.weights, [0.7, 0.3], atol=0.02)
    np.testing.assert_allclose(gmm.means[:, :2], [[1.0, 1.0], [-3.0, 2.0]], atol=0.1)


def test_tight_cloud_skips_the_sweep() -> None:
    rng = np.random.default_rng(12)
    points = rng.normal([2.0, -1.0, 0.9], 0.05, size=(100, 3))
    gmm = fit_location_gmm(points, np.zeros(100), rng=rng)
    assert gmm.n_components == 1 and gmm.criterion == "single" and not gmm.scores
    swept = fit_location_gmm(points, np.zeros(100), GMMConfig(single_below_std_m=0.0), rng=rng)
    assert swept.criterion == "bic" and swept.n_components == 1
    np.testing.assert_allclose(swept.means, gmm.means, atol=1e-12)


def test_single_cluster_gives_one_component_and_bic_scores() -> None:
    rng = np.random.default_rng(3)
    points = rng.normal([2.0, -1.0, 0.9], 0.2, size=(100, 3))
    gmm = fit_location_gmm(points, np.zeros(100), rng=rng)
    assert gmm.n_components == 1
    assert gmm.criterion == "bic"
    assert set(gmm.scores) == {1, 2}  # the sweep stopped as soon as the BIC rose
    assert gmm.scores[1] < gmm.scores[2]


def test_closed_form_bic_matches_sklearn() -> None:
    """Our k = 1 BIC (no sklearn call) must equal GaussianMixture(1).bic on the same points."""
    from sklearn.mixture import GaussianMixture

    from slim_fg.location_gmm import _single_bic, _single_gaussian

    rng = np.random.default_rng(4)
    points = rng.normal(size=(80, 3)) * [0.5, 0.2, 0.05]
    mean, cov = _single_gaussian(points, 1e-3)
    reference = GaussianMixture(1, reg_covar=1e-3, tol=1e-12, random_state=0).fit(points)
    np.testing.assert_allclose(mean[0], reference.means_[0], atol=1e-12)
    np.testing.assert_allclose(cov[0], reference.covariances_[0], atol=1e-12)
    assert _single_bic(points, mean[0], cov[0]) == pytest.approx(reference.bic(points), rel=1e-10)


def test_collapsed_cloud_gives_reg_covar_gaussian() -> None:
    rng = np.random.default_rng(5)
    points = np.tile([1.5, 2.5, 0.75], (100, 1))
    gmm = fit_location_gmm(points, rng.normal(size=100), GMMConfig(reg_covar=1e-3), rng=rng)
    assert gmm.n_components == 1
    np.testing.assert_allclose(gmm.means, [[1.5, 2.5, 0.75]], atol=1e-12)
    np.testing.assert_allclose(gmm.covariances[0], 1e-3 * np.eye(3), atol=1e-15)
    np.testing.assert_array_equal(gmm.weights, [1.0])


@pytest.mark.parametrize("criterion", ["bic", "bayesian"])
def test_tiny_particle_sets(criterion: str) -> None:
    rng = np.random.default_rng(6)
    cfg = GMMConfig(criterion=criterion, max_components=5)
    for m in (1, 2, 3):
        points = rng.normal(size=(m, 3))
        gmm = fit_location_gmm(points, np.zeros(m), cfg, rng=rng)
        assert gmm.n_components == 1
        # 100 systematic draws of m equal-weight particles: counts differ by at most one
        np.testing.assert_allclose(gmm.means[0], points.mean(axis=0), atol=0.05)
        assert np.all(np.isfinite(gmm.covariances))
        assert np.all(np.linalg.eigvalsh(gmm.covariances) > 0.0)


def test_two_distinct_points_many_copies() -> None:
    """Two particles only (M=2 < K): no crash, one or two components, weights sum to 1."""
    rng = np.random.default_rng(7)
    points = np.array([[0.0, 0.0, 0.5], [3.0, 0.0, 0.5]])
    gmm = fit_location_gmm(
        points, np.log([0.8, 0.2]), GMMConfig(min_points_per_component=1), rng=rng
    )
    assert gmm.weights.sum() == pytest.approx(1.0)
    assert np.all(np.linalg.eigvalsh(gmm.covariances) > 0.0)
    assert gmm.n_components == 2
    np.testing.assert_allclose(gmm.weights, [0.8, 0.2], atol=0.02)


def test_minus_inf_weights_are_never_used() -> None:
    rng = np.random.default_rng(8)
    points = np.vstack([rng.normal([0, 0, 0.7], 0.1, size=(50, 3)), np.full((50, 3), 100.0)])
    log_w = np.r_[np.zeros(50), np.full(50, -np.inf)]
    gmm = fit_location_gmm(points, log_w, rng=rng)
    assert gmm.n_components == 1
    assert np.all(np.abs(gmm.means) < 1.0)


def test_same_seed_same_gmm() -> None:
    points = _two_clusters(np.random.default_rng(9))
    a = fit_location_gmm(points, np.zeros(100), rng=np.random.default_rng(10))
    b = fit_location_gmm(points, np.zeros(100), rng=np.random.default_rng(10))
    np.testing.assert_array_equal(a.means, b.means)
    np.testing.assert_array_equal(a.weights, b.weights)


def test_systematic_resample_keeps_expected_counts() -> None:
    rng = np.random.default_rng(11)
    idx = systematic_resample(np.log([0.5, 0.25, 0.125, 0.125]), 8, rng=rng)
    np.testing.assert_array_equal(np.bincount(idx, minlength=4), [4, 2, 1, 1])


@pytest.mark.parametrize(
    ("positions", "log_weights", "match"),
    [
        (np.zeros((4, 2)), np.zeros(4), r"shape \(M, 3\)"),
        (np.zeros((4, 3)), np.zeros(3), r"log_weights must have shape \(4,\)"),
        (np.full((4, 3), np.nan), np.zeros(4), "finite"),
        (np.zeros((4, 3)), np.full(4, -np.inf), "all -inf"),
        (np.zeros((4, 3)), np.array([0.0, np.nan, 0.0, 0.0]), "NaN"),
    ],
)
def test_bad_particles_raise(positions: np.ndarray, log_weights: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        fit_location_gmm(positions, log_weights, rng=np.random.default_rng(0))


def test_bad_config_and_gmm_raise() -> None:
    with pytest.raises(ValueError, match="criterion"):
        GMMConfig(criterion="aic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="reg_covar"):
        GMMConfig(reg_covar=0.0)
    with pytest.raises(ValueError, match="sum to 1"):
        LocationGMM(
            means=np.zeros((2, 3)), covariances=np.tile(np.eye(3), (2, 1, 1)), weights=[0.5, 0.6]
        )
