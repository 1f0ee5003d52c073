"""Stage 4: weighted particles of one object -> a Gaussian mixture over its location (paper, eq. 4).

Input: the particles of one object, positions ``(M, 3)`` [m, world frame] and log weights ``(M,)``.
Output: :class:`LocationGMM` with means ``(K, 3)`` [m], covariances ``(K, 3, 3)`` [m^2] and
weights ``omega_n`` ``(K,)`` summing to 1.

The paper fits the GMM by EM with an automatic number of components (Figueiredo and Jain, 2002).
We use scikit-learn's mixtures instead of a hand-written EM, with one of two selection rules:

``'bic'`` (default)
    :class:`sklearn.mixture.GaussianMixture` for ``k = 1 .. max_components``, keeping the model with
    the lowest Bayesian information criterion. The sweep stops early once the BIC has risen
    ``bic_patience`` times in a row (a unimodal cloud costs two fits, not ``max_components``). The
    ``k = 1`` model is the closed-form maximum-likelihood Gaussian (sample mean and covariance),
    which is what EM converges to in one step.
``'bayesian'``
    :class:`sklearn.mixture.BayesianGaussianMixture` with a Dirichlet-process prior on the
    weights, started with ``max_components`` components; components whose weight falls below
    ``prune_weight`` are dropped and the rest renormalised. This is the closer relative of
    Figueiredo-Jain (start large, annihilate), but several times slower.

``GaussianMixture.fit`` takes no sample weights, so the particles are first resampled to equal
weight (systematic resampling, ``n_resample`` draws). ``reg_covar`` [m^2] is added to every
covariance diagonal, so a cloud that collapsed to one point still gives positive-definite
covariances; such a cloud (or one with fewer than ``min_points_per_component`` points per extra
component) is returned as a single Gaussian without calling scikit-learn at all.

The fit is in 3-D: particles of one object at different heights (a cup on a table versus on the
floor) need different view poses, and ``reg_covar`` keeps the nearly-flat z spread of an object
resting on one surface well conditioned.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.special import logsumexp

from slim_fg.seeding import sklearn_seed

__all__ = [
    "GMMConfig",
    "LocationGMM",
    "fit_location_gmm",
    "systematic_resample",
]

Criterion = Literal["bic", "bayesian"]

#: Two resampled points closer than this [m] count as the same point when deciding whether a
#: cloud has collapsed (particles are float64 positions in metres; 1e-9 m is far below any noise).
_SAME_POINT_M = 1e-9


@dataclass(frozen=True)
class GMMConfig:
    """Settings of :func:`fit_location_gmm`.

    Attributes
    ----------
    max_components : largest number of Gaussians K tried (>= 1).
    criterion : ``'bic'`` (GaussianMixture + BIC over k = 1..K) or ``'bayesian'``
        (BayesianGaussianMixture with a Dirichlet-process prior and weight pruning).
    reg_covar : added to each covariance diagonal [m^2]; 1e-3 m^2 is a 3 cm standard deviation.
    n_resample : number of equal-weight points drawn from the particles before fitting.
    min_points_per_component : at most ``n_resample // min_points_per_component`` components.
    max_iter : EM iterations per fit.
    tol : EM convergence threshold on the per-sample log-likelihood gain.
    bic_patience : ``'bic'`` stops after this many consecutive BIC increases (>= 1).
    bic_min_improvement : ``'bic'`` takes a larger k only if it lowers the best BIC by more than
        this (>= 0; 10 is Kass and Raftery's "very strong" evidence). It keeps resampled
        duplicates from splitting one cluster into two nearly identical components.
    single_below_std_m : a cloud whose largest standard deviation (square root of the largest
        eigenvalue of its sample covariance) is below this [m] is one Gaussian without a sweep:
        components closer than that would give the same view poses (0 disables).
    prune_weight : ``'bayesian'`` drops components lighter than this (in [0, 1)).
    weight_concentration_prior : Dirichlet-process concentration for ``'bayesian'`` (> 0);
        small values favour few components.
    """

    max_components: int = 4
    criterion: Criterion = "bic"
    reg_covar: float = 1e-3
    n_resample: int = 100
    min_points_per_component: int = 5
    max_iter: int = 30
    tol: float = 1e-2
    bic_patience: int = 1
    bic_min_improvement: float = 10.0
    single_below_std_m: float = 0.15
    prune_weight: float = 0.02
    weight_concentration_prior: float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.max_components, int | np.integer) or self.max_components < 1:
            raise ValueError(
                f"GMMConfig.max_components must be an int >= 1, got {self.max_components!r}"
            )
        if self.criterion not in ("bic", "bayesian"):
            raise ValueError(
                f"GMMConfig.criterion must be 'bic' or 'bayesian', got {self.criterion!r}"
            )
        if not float(self.reg_covar) > 0.0:
            raise ValueError(f"GMMConfig.reg_covar must be > 0 [m^2], got {self.reg_covar!r}")
        for name in ("n_resample", "min_points_per_component", "max_iter", "bic_patience"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"GMMConfig.{name} must be an int >= 1, got {value!r}")
        if not float(self.tol) > 0.0:
            raise ValueError(f"GMMConfig.tol must be > 0, got {self.tol!r}")
        if not 0.0 <= float(self.prune_weight) < 1.0:
            raise ValueError(f"GMMConfig.prune_weight must be in [0, 1), got {self.prune_weight!r}")
        if not float(self.weight_concentration_prior) > 0.0:
            raise ValueError(
                "GMMConfig.weight_concentration_prior must be > 0, "
                f"got {self.weight_concentration_prior!r}"
            )


@dataclass(frozen=True)
class LocationGMM:
    """A Gaussian mixture over one object's 3-D location (paper, eq. 4).

    Attributes
    ----------
    means : (K, 3) component means x_n [m], world frame (:func:`fit_location_gmm` sorts the
        components by decreasing weight).
    covariances : (K, 3, 3) component covariances Sigma_n [m^2], symmetric positive definite.
    weights : (K,) component weights omega_n, > 0, summing to 1.
    criterion : how K was chosen: ``'bic'``, ``'bayesian'`` or ``'single'`` (collapsed or tiny
        cloud, or a hand-made mixture).
    scores : ``{k: BIC}`` for every k the ``'bic'`` sweep fitted (empty otherwise).
    converged : False if any scikit-learn fit stopped at ``max_iter``.
    """

    means: NDArray[np.float64]
    covariances: NDArray[np.float64]
    weights: NDArray[np.float64]
    criterion: str = "single"
    scores: Mapping[int, float] = field(default_factory=dict)
    converged: bool = True

    def __post_init__(self) -> None:
        means = np.array(self.means, dtype=np.float64, ndmin=2)
        covariances = np.array(self.covariances, dtype=np.float64)
        weights = np.array(self.weights, dtype=np.float64).reshape(-1)
        k = means.shape[0]
        if means.shape != (k, 3) or k < 1:
            raise ValueError(f"LocationGMM.means must have shape (K, 3), K >= 1, got {means.shape}")
        if covariances.shape != (k, 3, 3):
            raise ValueError(
                f"LocationGMM.covariances must have shape ({k}, 3, 3), got {covariances.shape}"
            )
        if weights.shape != (k,):
            raise ValueError(f"LocationGMM.weights must have shape ({k},), got {weights.shape}")
        if not (np.all(np.isfinite(means)) and np.all(np.isfinite(covariances))):
            raise ValueError("LocationGMM.means and covariances must be finite")
        if np.any(weights < 0.0) or not np.isclose(weights.sum(), 1.0, atol=1e-9):
            raise ValueError(
                f"LocationGMM.weights must be >= 0 and sum to 1, got {weights} (sum {weights.sum()})"
            )
        for name, value in (("means", means), ("covariances", covariances), ("weights", weights)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "scores", MappingProxyType(dict(self.scores)))

    @property
    def n_components(self) -> int:
        """Number of components K."""
        return int(self.means.shape[0])


@cache
def _threadpools() -> Any:
    """One cached ``threadpoolctl.ThreadpoolController`` (building one scans the loaded libraries)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def systematic_resample(
    log_weights: NDArray[np.float64], n: int, *, rng: np.random.Generator
) -> NDArray[np.intp]:
    """Draw ``n`` indices with probability proportional to ``exp(log_weights)`` (systematic scheme).

    Parameters
    ----------
    log_weights : (M,) unnormalised log weights; ``-inf`` entries are never drawn.
    n : number of indices to draw.
    rng : random generator (one uniform draw).

    Returns
    -------
    (n,) indices into the particles, sorted ascending.
    """
    log_w = np.asarray(log_weights, dtype=np.float64).reshape(-1)
    weights = np.exp(log_w - logsumexp(log_w))
    cdf = np.cumsum(weights)
    cdf[-1] = 1.0  # guard against round-off so that every u < 1 finds an index
    u = (rng.random() + np.arange(n)) / n
    return np.searchsorted(cdf, u, side="right").clip(0, log_w.size - 1)


def _check_particles(
    positions: NDArray[np.float64], log_weights: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    pos = np.asarray(positions, dtype=np.float64)
    log_w = np.asarray(log_weights, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 1:
        raise ValueError(f"positions must have shape (M, 3) with M >= 1, got {pos.shape}")
    if log_w.shape != (pos.shape[0],):
        raise ValueError(
            f"log_weights must have shape ({pos.shape[0]},) to match positions, got {log_w.shape}"
        )
    if not np.all(np.isfinite(pos)):
        raise ValueError("positions must be finite; got NaN or inf entries")
    if np.any(np.isnan(log_w)) or np.any(log_w == np.inf):
        raise ValueError("log_weights must not contain NaN or +inf")
    if not np.any(np.isfinite(log_w)):
        raise ValueError(
            "log_weights are all -inf (every particle has zero weight); reinvigorate the particles"
            " before fitting a GMM"
        )
    return pos, log_w


def _single_gaussian(
    points: NDArray[np.float64], reg_covar: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Maximum-likelihood Gaussian of ``points`` (n, 3) plus ``reg_covar`` on the diagonal."""
    mean = points.mean(axis=0)
    centred = points - mean
    cov = centred.T @ centred / points.shape[0] + reg_covar * np.eye(3)
    return mean[None, :], cov[None, :, :]


def _single_bic(
    points: NDArray[np.float64], mean: NDArray[np.float64], cov: NDArray[np.float64]
) -> float:
    """BIC of a one-component full-covariance model, as ``GaussianMixture.bic`` counts it."""
    n, d = points.shape
    chol = np.linalg.cholesky(cov)
    z = np.linalg.solve(chol, (points - mean).T)
    log_det = 2.0 * np.log(np.diag(chol)).sum()
    log_lik = -0.5 * (np.sum(z * z) + n * (d * np.log(2.0 * np.pi) + log_det))
    n_parameters = d + d * (d + 1) / 2.0
    return float(-2.0 * log_lik + n_parameters * np.log(n))


def _finish(
    means: NDArray[np.float64],
    covariances: NDArray[np.float64],
    weights: NDArray[np.float64],
    criterion: str,
    scores: Mapping[int, float],
    converged: bool,
) -> LocationGMM:
    keep = weights > 0.0
    means, covariances, weights = means[keep], covariances[keep], weights[keep]
    order = np.argsort(-weights, kind="stable")
    covariances = 0.5 * (covariances + np.swapaxes(covariances, 1, 2))
    return LocationGMM(
        means=means[order],
        covariances=covariances[order],
        weights=weights[order] / weights.sum(),
        criterion=criterion,
        scores=scores,
        converged=converged,
    )


def fit_location_gmm(
    positions: NDArray[np.float64],
    log_weights: NDArray[np.float64],
    config: GMMConfig | None = None,
    *,
    rng: np.random.Generator,
) -> LocationGMM:
    """Fit a Gaussian mixture with an automatic number of components to weighted particles.

    Parameters
    ----------
    positions : (M, 3) particle positions [m], world frame; finite.
    log_weights : (M,) unnormalised log weights (``-inf`` allowed, not all of them).
    config : fitting settings (default :class:`GMMConfig`).
    rng : random generator for the resampling and the scikit-learn seed.

    Returns
    -------
    LocationGMM
        Means, positive-definite covariances and weights summing to 1, sorted by weight.

    Raises
    ------
    ValueError
        1. ``positions`` is not (M, 3) with M >= 1, or has NaN/inf entries.
        2. ``log_weights`` does not match, has NaN/+inf, or is all ``-inf``.
    """
    cfg = config if config is not None else GMMConfig()
    pos, log_w = _check_particles(positions, log_weights)
    # Systematic resampling: with M = n_resample equal weights every particle is drawn once;
    # duplicates (unequal weights) are what bic_min_improvement guards against.
    points = pos[systematic_resample(log_w, cfg.n_resample, rng=rng)]

    n_distinct = np.unique(np.round(points / _SAME_POINT_M), axis=0).shape[0]
    k_max = int(min(cfg.max_components, max(1, n_distinct // cfg.min_points_per_component)))

    if k_max == 1:
        mean, cov = _single_gaussian(points, cfg.reg_covar)
        return _finish(mean, cov, np.ones(1), "single", {}, True)
    if cfg.single_below_std_m > 0.0:
        mean, cov = _single_gaussian(points, cfg.reg_covar)
        spread = np.linalg.eigvalsh(cov[0] - cfg.reg_covar * np.eye(3))[-1]
        if spread < cfg.single_below_std_m**2:
            return _finish(mean, cov, np.ones(1), "single", {}, True)

    # Fits of 100 points gain nothing from threads; with OpenMP/BLAS pools on a busy machine
    # (other processes, pytest-xdist) they lose a lot: 770 ms instead of 30 ms per fit measured
    # at load 8 on 2 cores. So run scikit-learn single-threaded here.
    with _threadpools().limit(limits=1):
        return _fit_sklearn(points, k_max, cfg, sklearn_seed(rng))


def _fit_sklearn(points: NDArray[np.float64], k_max: int, cfg: GMMConfig, seed: int) -> LocationGMM:
    """The scikit-learn part of :func:`fit_location_gmm` (``k_max >= 2``)."""
    from sklearn.exceptions import ConvergenceWarning as SklearnConvergenceWarning

    if cfg.criterion == "bayesian":
        from sklearn.mixture import BayesianGaussianMixture

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SklearnConvergenceWarning)
            model = BayesianGaussianMixture(
                n_components=k_max,
                covariance_type="full",
                weight_concentration_prior_type="dirichlet_process",
                weight_concentration_prior=cfg.weight_concentration_prior,
                reg_covar=cfg.reg_covar,
                max_iter=cfg.max_iter * 4,
                tol=cfg.tol,
                init_params="k-means++",
                random_state=seed,
            ).fit(points)
        converged = bool(model.converged_)
        weights = np.asarray(model.weights_, dtype=np.float64)
        weights = np.where(weights >= cfg.prune_weight, weights, 0.0)
        if not np.any(weights > 0.0):
            weights = (np.arange(weights.size) == np.argmax(model.weights_)).astype(np.float64)
        return _finish(
            np.asarray(model.means_),
            np.asarray(model.covariances_),
            weights,
            "bayesian",
            {},
            converged,
        )

    from sklearn.mixture import GaussianMixture

    mean1, cov1 = _single_gaussian(points, cfg.reg_covar)
    best: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] = (
        mean1,
        cov1,
        np.ones(1),
    )
    best_bic = _single_bic(points, mean1[0], cov1[0])
    scores: dict[int, float] = {1: best_bic}
    previous_bic, rises, converged = best_bic, 0, True
    for k in range(2, k_max + 1):
        with warnings.catch_warnings():
            # Non-convergence is reported through LocationGMM.converged, not as a warning.
            warnings.simplefilter("ignore", SklearnConvergenceWarning)
            model = GaussianMixture(
                n_components=k,
                covariance_type="full",
                reg_covar=cfg.reg_covar,
                max_iter=cfg.max_iter,
                tol=cfg.tol,
                init_params="k-means++",
                random_state=seed,
            ).fit(points)
        converged = converged and bool(model.converged_)
        bic = float(model.bic(points))
        scores[k] = bic
        if bic < best_bic - cfg.bic_min_improvement:
            best_bic = bic
            best = (
                np.asarray(model.means_),
                np.asarray(model.covariances_),
                np.asarray(model.weights_),
            )
        rises = rises + 1 if bic >= previous_bic else 0
        previous_bic = bic
        if rises >= cfg.bic_patience:
            break
    return _finish(best[0], best[1], best[2], "bic", scores, converged)
