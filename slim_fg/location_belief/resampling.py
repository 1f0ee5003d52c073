"""Resamplers in filterpy style: they take normalised weights and return particle indexes.

Input: weights (M,) that sum to 1. Output: indexes (N,) into the particle array (N = M unless
given), so that ``positions[indexes]`` is an equally weighted sample of the belief.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slim_fg.location_belief.config import RESAMPLERS

__all__ = [
    "multinomial_resample",
    "resample",
    "stratified_resample",
    "systematic_picks",
    "systematic_resample",
]


def _check_weights(weights: ArrayLike) -> NDArray[np.float64]:
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"weights must be a non-empty 1-D array, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and >= 0")
    total = w.sum()
    if total <= 0:
        raise ValueError("weights sum to 0; reinvigorate the particles before resampling")
    return w / total


def _search(cumulative: NDArray[np.float64], positions: NDArray[np.float64]) -> NDArray[np.intp]:
    cumulative = cumulative.copy()
    cumulative[-1] = 1.0  # guard against round-off: every position falls in some bin
    idx: NDArray[np.intp] = np.searchsorted(cumulative, positions, side="right").astype(np.intp)
    return np.minimum(idx, cumulative.size - 1)


def systematic_resample(weights: ArrayLike, *, rng: np.random.Generator, n: int | None = None) -> NDArray[np.intp]:
    """Systematic resampling: one uniform offset, N evenly spaced positions.

    Parameters
    ----------
    weights : array_like, shape (M,)
        Non-negative weights (normalised here).
    rng : numpy.random.Generator
        Draws the single offset.
    n : int, optional
        Number of indexes to draw (default M).

    Returns
    -------
    ndarray of intp, shape (n,)
        Sorted indexes; particle k appears floor(n w_k) or ceil(n w_k) times.
    """
    w = _check_weights(weights)
    count = w.size if n is None else int(n)
    positions = (rng.random() + np.arange(count)) / count
    return _search(np.cumsum(w), positions)


def systematic_picks(weights: NDArray[np.float64], n: int) -> NDArray[np.intp]:
    """``n`` indices by deterministic systematic resampling (offset 1/2): no generator used.

    ``weights`` (M,) >= 0 with a positive sum (unnormalised); returns (n,) sorted indices, the
    heaviest points repeated. Used where a belief must stand for itself by a few points without
    a random draw (the planner's anchors, the posterior's display sample).
    """
    cumulative = np.cumsum(weights)
    cumulative /= cumulative[-1]
    picks = np.searchsorted(cumulative, (np.arange(n) + 0.5) / n)
    return np.minimum(picks, weights.shape[0] - 1).astype(np.intp)


def stratified_resample(weights: ArrayLike, *, rng: np.random.Generator, n: int | None = None) -> NDArray[np.intp]:
    """Stratified resampling: one uniform draw in each of N equal strata of [0, 1).

    Same parameters and returns as :func:`systematic_resample`.
    """
    w = _check_weights(weights)
    count = w.size if n is None else int(n)
    positions = (rng.random(count) + np.arange(count)) / count
    return _search(np.cumsum(w), positions)


def multinomial_resample(weights: ArrayLike, *, rng: np.random.Generator, n: int | None = None) -> NDArray[np.intp]:
    """Multinomial resampling: N independent draws by weight (highest variance; a reference).

    Same parameters and returns as :func:`systematic_resample` (indexes sorted).
    """
    w = _check_weights(weights)
    count = w.size if n is None else int(n)
    return _search(np.cumsum(w), np.sort(rng.random(count)))


def resample(
    weights: ArrayLike, method: str = "systematic", *, rng: np.random.Generator, n: int | None = None
) -> NDArray[np.intp]:
    """Dispatch to the resampler named ``method`` (one of ``RESAMPLERS``)."""
    if method == "systematic":
        return systematic_resample(weights, rng=rng, n=n)
    if method == "stratified":
        return stratified_resample(weights, rng=rng, n=n)
    if method == "multinomial":
        return multinomial_resample(weights, rng=rng, n=n)
    raise ValueError(f"unknown resampler {method!r}; expected one of {', '.join(RESAMPLERS)}")
