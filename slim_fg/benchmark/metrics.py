"""Metrics of the benchmark: per (scene, target, method) means with 95 % intervals.

Input: episode records (dicts of ``episodes.jsonl``). Output: :class:`CellSummary` per cell.

Definitions (the paper, Sec. "Simulation Experiments": "the number of view poses, search time,
distance travelled by the robot, and search success rate averaged across all trials"):

- **views**, **search time** [s], **path length** [m]: the mean over *all* trials of the cell,
  failed ones included (a failed trial counts with the views, time and distance it spent before
  it stopped, e.g. at the 5-minute limit). Interval: Student-t,
  ``mean +- t_{(1+c)/2, n-1} * s / sqrt(n)`` (``scipy.stats.t.interval``), ``s`` the sample
  standard deviation (ddof 1). Undefined (NaN) for one trial; zero width if all trials agree.
- **success rate**: successes / trials. Interval: Wilson score interval
  (``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``), which stays inside [0, 1]
  and is not degenerate at 0 or 1 successes.
- **oracle ratio** (beyond the paper): per episode ``path_length_m / oracle_path_length_m``, the
  oracle being the shortest path from the start to the first pose that sees the target; mean and
  t-interval over the trials that carry an oracle length > 0 (all trials, failed ones included,
  as above). Absent when no record carries ``oracle_path_length_m``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

#: Metrics of a cell, in table order.
METRICS: tuple[str, ...] = (
    "views",
    "search_time_s",
    "path_length_m",
    "success_rate",
    "oracle_ratio",
)

#: Row labels as in the paper's Table I.
METRIC_LABELS: Mapping[str, str] = {
    "views": "Views",
    "search_time_s": "Search Time (s)",
    "path_length_m": "Search Path (m)",
    "success_rate": "Success Rate",
    "oracle_ratio": "Path / Oracle",
}

#: True where a larger value is better (used to mark the best method).
HIGHER_IS_BETTER: Mapping[str, bool] = {
    "views": False,
    "search_time_s": False,
    "path_length_m": False,
    "success_rate": True,
    "oracle_ratio": False,
}

DEFAULT_CONFIDENCE = 0.95


@dataclass(frozen=True)
class Interval:
    """A mean (or proportion) with a two-sided confidence interval.

    Attributes
    ----------
    mean : point estimate.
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


def mean_interval(values: ArrayLike, confidence: float = DEFAULT_CONFIDENCE) -> Interval:
    """Mean of ``values`` with its Student-t confidence interval.

    Parameters
    ----------
    values : (n,) finite numbers, n >= 1.
    confidence : coverage in (0, 1).

    Returns
    -------
    Interval; ``low == high == mean`` if all values are equal, NaN bounds if ``n == 1``.
    """
    from scipy import stats

    confidence = _check_confidence(confidence)
    data = np.asarray(values, dtype=np.float64).reshape(-1)
    if data.size == 0:
        raise ValueError("mean_interval needs at least one value")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"mean_interval needs finite values, got {data.tolist()}")
    mean = float(data.mean())
    n = int(data.size)
    if n == 1:
        return Interval(mean, math.nan, math.nan, n, confidence)
    sem = float(data.std(ddof=1)) / math.sqrt(n)
    if sem == 0.0:
        return Interval(mean, mean, mean, n, confidence)
    low, high = stats.t.interval(confidence, df=n - 1, loc=mean, scale=sem)
    return Interval(mean, float(low), float(high), n, confidence)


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


@dataclass(frozen=True)
class CellSummary:
    """The metrics of one (scene, target, method) cell.

    Attributes
    ----------
    scene, target, method : the cell.
    n : trials recorded.
    n_success : successful trials.
    views, search_time_s, path_length_m : means over all trials (failed ones included).
    success_rate : Wilson interval.
    oracle_path_length_m : mean oracle path length [m] (None without oracle data).
    oracle_ratio : mean of ``path_length_m / oracle_path_length_m`` (None without oracle data).
    """

    scene: str
    target: str
    method: str
    n: int
    n_success: int
    views: Interval
    search_time_s: Interval
    path_length_m: Interval
    success_rate: Interval
    oracle_path_length_m: Interval | None = None
    oracle_ratio: Interval | None = None

    def metric(self, name: str) -> Interval | None:
        """The interval of metric ``name`` (one of :data:`METRICS`)."""
        if name not in METRICS:
            raise KeyError(f"unknown metric {name!r}; valid: {', '.join(METRICS)}")
        value: Interval | None = getattr(self, name)
        return value


def oracle_ratios(records: Iterable[Mapping[str, Any]]) -> np.ndarray:
    """(k,) ``path_length_m / oracle_path_length_m`` of the records with an oracle length > 0."""
    ratios = [
        float(r["path_length_m"]) / float(r["oracle_path_length_m"])
        for r in records
        if r.get("oracle_path_length_m") is not None and float(r["oracle_path_length_m"]) > 0.0
    ]
    return np.asarray(ratios, dtype=np.float64)


def summarize_cell(
    records: Sequence[Mapping[str, Any]], confidence: float = DEFAULT_CONFIDENCE
) -> CellSummary:
    """Summarise the records of one cell (all must share scene, target and method)."""
    if not records:
        raise ValueError("summarize_cell needs at least one record")
    first = records[0]
    cell = (first["scene"], first["target"], first["method"])
    for record in records:
        if (record["scene"], record["target"], record["method"]) != cell:
            raise ValueError(f"records of different cells: {cell} and {record.get('key')}")
    successes = int(sum(bool(r["success"]) for r in records))
    oracle = [
        float(r["oracle_path_length_m"])
        for r in records
        if r.get("oracle_path_length_m") is not None
    ]
    ratios = oracle_ratios(records)
    return CellSummary(
        scene=str(cell[0]),
        target=str(cell[1]),
        method=str(cell[2]),
        n=len(records),
        n_success=successes,
        views=mean_interval([r["views"] for r in records], confidence),
        search_time_s=mean_interval([r["search_time_s"] for r in records], confidence),
        path_length_m=mean_interval([r["path_length_m"] for r in records], confidence),
        success_rate=wilson_interval(successes, len(records), confidence),
        oracle_path_length_m=mean_interval(oracle, confidence) if oracle else None,
        oracle_ratio=mean_interval(ratios, confidence) if ratios.size else None,
    )


def summarize(
    records: Iterable[Mapping[str, Any]], confidence: float = DEFAULT_CONFIDENCE
) -> list[CellSummary]:
    """One :class:`CellSummary` per (scene, target, method) present in ``records``.

    Ordered by scene and target in order of first appearance, then by method in the order of
    :data:`slim_fg.benchmark.harness.METHODS` (unknown methods last, by name).
    """
    from slim_fg.benchmark.harness import METHODS

    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    scene_order: dict[str, int] = {}
    target_order: dict[tuple[str, str], int] = {}
    for record in records:
        scene, target = str(record["scene"]), str(record["target"])
        scene_order.setdefault(scene, len(scene_order))
        target_order.setdefault((scene, target), len(target_order))
        groups.setdefault((scene, target, str(record["method"])), []).append(record)

    def order(cell: tuple[str, str, str]) -> tuple[int, int, int, str]:
        scene, target, method = cell
        rank = METHODS.index(method) if method in METHODS else len(METHODS)
        return scene_order[scene], target_order[(scene, target)], rank, method

    return [summarize_cell(groups[cell], confidence) for cell in sorted(groups, key=order)]
