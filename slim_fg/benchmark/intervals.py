"""Confidence intervals of the benchmark's means and rates, each cut to the metric's range.

- :func:`mean_interval`: Student t over trials (``scipy.stats.t.interval``);
- :func:`bootstrap_interval`: percentile bootstrap with a fixed seed (over homes);
- :func:`wilson_interval`: Wilson score interval of a success rate (``scipy.stats.binomtest``).

Imports nothing of the benchmark package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

DEFAULT_CONFIDENCE = 0.95


@dataclass(frozen=True)
class Interval:
    """A mean (or proportion) with a two-sided confidence interval.

    Attributes
    ----------
    mean : point estimate (for ``planning_ms_median``, the median, with NaN bounds).
    low, high : interval bounds (NaN where undefined, e.g. a t-interval from one value).
    n : number of values.
    confidence : coverage, e.g. 0.95.
    """

    mean: float
    low: float
    high: float
    n: int
    confidence: float = DEFAULT_CONFIDENCE

    @property
    def half_width(self) -> float:
        """``(high - low) / 2`` (NaN if undefined)."""
        return 0.5 * (self.high - self.low)


def _check_confidence(confidence: float) -> float:
    value = float(confidence)
    if not 0.0 < value < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return value


def _finite_values(values: ArrayLike, who: str) -> np.ndarray:
    """``values`` as a flat float array; ValueError if empty or not all finite."""
    data = np.asarray(values, dtype=np.float64).reshape(-1)
    if data.size == 0:
        raise ValueError(f"{who} needs at least one value")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"{who} needs finite values, got {data.tolist()}")
    return data


def mean_interval(
    values: ArrayLike,
    confidence: float = DEFAULT_CONFIDENCE,
    bounds: tuple[float, float] = (-math.inf, math.inf),
) -> Interval:
    """Mean of ``values`` with its Student-t confidence interval, cut to ``bounds``.

    Parameters
    ----------
    values : (n,) finite numbers, n >= 1.
    confidence : coverage in (0, 1).
    bounds : ``(low, high)``, the range the metric lies in
        (:data:`slim_fg.benchmark.metrics.METRIC_RANGES`); the
        interval is intersected with it (the true mean lies inside, so coverage is unchanged).

    Returns
    -------
    Interval; ``low == high == mean`` if all values are equal, NaN bounds if ``n == 1``.
    """
    from scipy import stats

    confidence = _check_confidence(confidence)
    data = _finite_values(values, "mean_interval")
    mean = float(data.mean())
    n = int(data.size)
    if n == 1:
        return Interval(mean, math.nan, math.nan, n, confidence)
    sem = float(data.std(ddof=1)) / math.sqrt(n)
    if sem == 0.0:
        return Interval(mean, mean, mean, n, confidence)
    low, high = stats.t.interval(confidence, df=n - 1, loc=mean, scale=sem)
    return Interval(mean, max(float(low), bounds[0]), min(float(high), bounds[1]), n, confidence)


def bootstrap_means(data: np.ndarray, n_resamples: int = 10_000, seed: int = 0) -> np.ndarray:
    """Bootstrap means of ``data`` (k, n): ``n_resamples`` resamples of the ``n`` columns
    (with replacement), the same resampled columns for every row (a paired resample).

    Returns (k, n_resamples) means. Indices from ``numpy.random.default_rng(seed)``.
    """
    n = data.shape[1]
    indices = np.random.default_rng(seed).integers(0, n, size=(n_resamples, n))
    return np.stack([row[indices].mean(axis=1) for row in data])


def bootstrap_interval(
    values: ArrayLike,
    confidence: float = DEFAULT_CONFIDENCE,
    bounds: tuple[float, float] = (-math.inf, math.inf),
    n_resamples: int = 10_000,
    seed: int = 0,
) -> Interval:
    """Mean of ``values`` with its percentile bootstrap interval, cut to ``bounds``.

    ``n_resamples`` resamples of ``n`` values drawn with replacement (indices from
    ``numpy.random.default_rng(seed)``); the interval is the ``(1 -+ confidence) / 2`` quantiles
    of their means (:func:`bootstrap_means`). Written out rather than ``scipy.stats.bootstrap``
    so that the same values give the same interval under every scipy the project allows.

    Parameters
    ----------
    values : (n,) finite numbers, n >= 1 (e.g. one per-home mean per home).
    confidence : coverage in (0, 1).
    bounds : the metric's range (:data:`slim_fg.benchmark.metrics.METRIC_RANGES`).
    n_resamples : bootstrap resamples.
    seed : seed of the resampling.

    Returns
    -------
    Interval; NaN bounds for one value, ``low == high == mean`` if all values are equal.
    """
    confidence = _check_confidence(confidence)
    data = _finite_values(values, "bootstrap_interval")
    mean, n = float(data.mean()), int(data.size)
    if n == 1:
        return Interval(mean, math.nan, math.nan, n, confidence)
    if np.all(data == data[0]):
        return Interval(mean, mean, mean, n, confidence)
    means = bootstrap_means(data[None, :], n_resamples, seed)[0]
    tail = 0.5 * (1.0 - confidence)
    low, high = (float(q) for q in np.quantile(means, [tail, 1.0 - tail]))
    return Interval(mean, max(low, bounds[0]), min(high, bounds[1]), n, confidence)


def wilson_interval(successes: int, n: int, confidence: float = DEFAULT_CONFIDENCE) -> Interval:
    """Success rate ``successes / n`` with its Wilson score interval.

    Parameters
    ----------
    successes : 0 <= successes <= n.
    n : trials, >= 1.
    confidence : coverage in (0, 1).
    """
    from scipy import stats

    confidence = _check_confidence(confidence)
    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n >= 1, got {successes} of {n}")
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(
        confidence_level=confidence, method="wilson"
    )
    return Interval(successes / n, float(ci.low), float(ci.high), int(n), confidence)
