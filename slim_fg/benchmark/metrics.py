"""Metrics of the benchmark: per (scene, target, method) means with 95 % intervals.

Input: episode records (dicts of ``episodes.jsonl``). Output: :class:`CellSummary` per cell.

Definitions (the paper, Sec. "Simulation Experiments": "the number of view poses, search time,
distance travelled by the robot, and search success rate averaged across all trials"):

- **views**, **search time** [s], **path length** [m]: the mean over *all* trials of the cell,
  failed ones included (a failed trial counts with the views, time and distance it spent before
  it stopped, e.g. at the 5-minute limit). Interval: Student-t,
  ``mean +- t_{(1+c)/2, n-1} * s / sqrt(n)`` (``scipy.stats.t.interval``), ``s`` the sample
  standard deviation (ddof 1), cut to the metric's range (:data:`METRIC_RANGES`: no interval
  below 0 views). Undefined (NaN) for one trial; zero width if all trials agree.
- **success rate**: successes / trials. Interval: Wilson score interval
  (``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``), which stays inside [0, 1]
  and is not degenerate at 0 or 1 successes.
- **oracle ratio** (beyond the paper): per episode ``path_length_m / oracle_path_length_m``, the
  oracle being the shortest path from the start to the first pose that sees the target; mean and
  t-interval over the trials that carry an oracle length > 0 (all trials, failed ones included,
  as above). Absent when no record carries ``oracle_path_length_m``.
- **SPL** (beyond the paper; Anderson et al. 2018, "On Evaluation of Embodied Navigation
  Agents", as Habitat computes it): per episode ``S * l / max(l, p)`` with ``S`` 1 for a success
  and 0 otherwise, ``l`` the oracle path length and ``p`` the path driven; ``l = p = 0`` gives
  ``S`` (found from the start pose). Mean and t-interval over the trials of the cell that carry a
  finite oracle length (failed trials included, with SPL 0). A record whose oracle length is
  missing, ``None`` (an "unsearchable" episode: no pose can detect the target, see
  :func:`slim_fg.benchmark.harness.make_record`) or not finite is left out of the SPL mean, as an
  episode without a shortest path is not a navigation episode; ``n_unsearchable`` counts the
  unsearchable ones. Absent when no record has a finite oracle length.
- **time efficiency** (TE, beyond the paper): per episode ``S * T* / max(T*, T)``, ``T`` the
  search time, ``T* = oracle_path_length_m / speed + look`` (speed and look time from the
  record's robot fields, else the defaults 1 m/s and 10 s; :func:`robot_time_model`). Mean and
  t-interval (cut to [0, 1]) over the trials with a finite oracle length, as SPL; a record
  without one has TE NaN, counted in ``n_no_oracle`` and named in the table, never a silent 0.
- **intervals over homes**: :func:`slim_fg.benchmark.intervals.bootstrap_interval`, a percentile bootstrap with a fixed
  seed (used by :mod:`slim_fg.benchmark.homesets`), cut to the metric's range.
- **rows**: a cell's target is the record's ``target``, suffixed
  :data:`~slim_fg.benchmark.config.ADDED_SUFFIX` (``"cup (added)"``) for the episodes on added
  placements (``placement_origin: "added"``, ``slim-fg bench --placements all``), which are
  never mixed with the home's own (:func:`record_row`).
- **planning time** (beyond the paper): when records carry ``planning_times_s`` (seconds per
  planning step), the median over all planning steps of all the cell's episodes, in
  milliseconds (a point value, no interval: step times are not independent trials). Absent when
  no record carries a step time.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slim_fg.benchmark.config import METHODS, row_target
from slim_fg.benchmark.intervals import (  # re-exported: they lived here
    DEFAULT_CONFIDENCE,
    Interval,
    mean_interval,
    wilson_interval,
)

#: Metrics of a cell, in table order.
METRICS: tuple[str, ...] = (
    "views",
    "search_time_s",
    "path_length_m",
    "success_rate",
    "oracle_ratio",
    "spl",
    "time_efficiency",
    "planning_ms_median",
)

#: Row labels as in the paper's Table I.
METRIC_LABELS: Mapping[str, str] = {
    "views": "Views",
    "search_time_s": "Search Time (s)",
    "path_length_m": "Search Path (m)",
    "success_rate": "Success Rate",
    "oracle_ratio": "Path / Oracle",
    "spl": "SPL",
    "time_efficiency": "Time Efficiency",
    "planning_ms_median": "Planning (ms, median)",
}

#: True where a larger value is better (used to mark the best method).
HIGHER_IS_BETTER: Mapping[str, bool] = {
    "views": False,
    "search_time_s": False,
    "path_length_m": False,
    "success_rate": True,
    "oracle_ratio": False,
    "spl": True,
    "time_efficiency": True,
    "planning_ms_median": False,
}

#: The range each metric's value lies in; intervals are cut to it (a mean of counts cannot be
#: negative, a rate cannot pass 1). Cutting loses no coverage: the true mean lies in the range.
METRIC_RANGES: Mapping[str, tuple[float, float]] = {
    "views": (0.0, math.inf),
    "search_time_s": (0.0, math.inf),
    "path_length_m": (0.0, math.inf),
    "success_rate": (0.0, 1.0),
    "oracle_path_length_m": (0.0, math.inf),
    "oracle_ratio": (0.0, math.inf),
    "spl": (0.0, 1.0),
    "time_efficiency": (0.0, 1.0),
    "planning_ms_median": (0.0, math.inf),
}

#: ``termination`` of an episode recorded although no reachable pose can detect its target.
UNSEARCHABLE = "unsearchable"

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
    spl : mean SPL over the trials with a finite oracle length (None without any).
    time_efficiency : mean TE over the trials with a finite oracle length
        (:func:`time_efficiency_value`); NaN mean (``n == 0``) when none has one, never None.
    planning_ms_median : median planning step time [ms] as an Interval with NaN bounds (``n``:
        the number of steps); None when no record carries ``planning_times_s``.
    n_unsearchable : trials recorded as unsearchable (``termination == "unsearchable"``).
    n_no_oracle : trials whose record lacks a finite ``oracle_path_length_m`` although they are
        not unsearchable (older records): TE and SPL are undefined for them.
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
    spl: Interval | None = None
    planning_ms_median: Interval | None = None
    n_unsearchable: int = 0
    time_efficiency: Interval | None = None
    n_no_oracle: int = 0

    def metric(self, name: str) -> Interval | None:
        """The interval of metric ``name`` (one of :data:`METRICS`)."""
        if name not in METRICS:
            raise KeyError(f"unknown metric {name!r}; valid: {', '.join(METRICS)}")
        value: Interval | None = getattr(self, name)
        return value


def oracle_ratios(records: Iterable[Mapping[str, Any]]) -> np.ndarray:
    """(k,) ``path_length_m / oracle_path_length_m`` of the records with a finite oracle > 0."""
    ratios = [
        float(r["path_length_m"]) / oracle
        for r in records
        if (oracle := _finite_oracle(r)) is not None and oracle > 0.0
    ]
    return np.asarray(ratios, dtype=np.float64)


def _finite_oracle(record: Mapping[str, Any]) -> float | None:
    """The record's oracle length [m] if it is a finite number >= 0, else None."""
    value = record.get("oracle_path_length_m")
    if value is None or isinstance(value, bool):
        return None
    oracle = float(value)
    return oracle if math.isfinite(oracle) and oracle >= 0.0 else None


def spl_value(success: bool, oracle_m: float, path_m: float) -> float:
    """SPL of one episode: ``success * oracle / max(oracle, path)`` (Anderson et al. 2018).

    Parameters
    ----------
    success : whether the episode found the target.
    oracle_m : shortest path from the start to a pose that detects the target [m], finite >= 0.
    path_m : path driven [m], finite >= 0.

    Returns
    -------
    float in [0, 1]; 0 for a failure; 1 for a success with ``oracle_m == path_m == 0`` (target
    seen from the start pose).
    """
    if not (math.isfinite(oracle_m) and oracle_m >= 0.0 and math.isfinite(path_m) and path_m >= 0.0):
        raise ValueError(
            f"spl_value needs finite lengths >= 0 [m], got oracle {oracle_m}, path {path_m}"
        )
    if not success:
        return 0.0
    longest = max(oracle_m, path_m)
    return 1.0 if longest == 0.0 else oracle_m / longest


def spl_values(records: Iterable[Mapping[str, Any]]) -> np.ndarray:
    """(k,) SPL of the records with a finite oracle length >= 0 (see :func:`spl_value`)."""
    values = [
        spl_value(bool(r["success"]), oracle, float(r["path_length_m"]))
        for r in records
        if (oracle := _finite_oracle(r)) is not None
    ]
    return np.asarray(values, dtype=np.float64)


def robot_time_model(record: Mapping[str, Any]) -> tuple[float, float]:
    """``(speed [m/s], look [s])`` of the time model behind T* for one record.

    The record's ``robot_max_speed_mps`` and ``robot_observation_time_s`` (the harness copies
    them from the scene's ``RobotConfig``), each where present and valid, else the defaults of
    :class:`slim_fg.scene.model.RobotConfig` (1 m/s, 10 s).
    """
    from slim_fg.scene.model import RobotConfig

    default = RobotConfig()

    def number(name: str, smallest: float, strict: bool) -> float | None:
        value = record.get(name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            return None
        ok = math.isfinite(value) and (value > smallest if strict else value >= smallest)
        return float(value) if ok else None

    speed = number("robot_max_speed_mps", 0.0, strict=True)
    look = number("robot_observation_time_s", 0.0, strict=False)
    return (
        speed if speed is not None else default.max_speed_mps,
        look if look is not None else default.observation_time_s,
    )


def time_efficiency_value(
    success: bool, oracle_m: float, time_s: float, speed_mps: float = 1.0, look_s: float = 10.0
) -> float:
    """Time efficiency of one episode: ``S * T* / max(T*, T)``, ``T* = oracle_m / speed_mps +
    look_s`` (the shortest drive to the nearest detecting pose, then one look).

    Parameters
    ----------
    success : whether the episode found the target (``S``).
    oracle_m : shortest path to a pose that detects the target [m], finite >= 0.
    time_s : the episode's search time ``T`` [s], finite >= 0.
    speed_mps : the robot's top speed [m/s], > 0.
    look_s : time of one look [s], >= 0.

    Returns
    -------
    float in [0, 1]; 0 for a failure; 1 for a success with ``T* == T == 0``.
    """
    if not (math.isfinite(oracle_m) and oracle_m >= 0.0 and math.isfinite(time_s) and time_s >= 0.0):
        raise ValueError(
            f"time_efficiency_value needs a finite oracle [m] and time [s] >= 0, got {oracle_m}, "
            f"{time_s}"
        )
    if not (speed_mps > 0.0 and look_s >= 0.0):
        raise ValueError(f"need speed > 0 and look >= 0, got {speed_mps} m/s, {look_s} s")
    if not success:
        return 0.0
    best = oracle_m / speed_mps + look_s
    longest = max(best, time_s)
    return 1.0 if longest == 0.0 else best / longest


def time_efficiency_values(records: Iterable[Mapping[str, Any]]) -> np.ndarray:
    """(n,) TE of every record (:func:`time_efficiency_value` with :func:`robot_time_model`),
    NaN where the record has no finite ``oracle_path_length_m`` (never a silent 0)."""
    values = []
    for r in records:
        oracle = _finite_oracle(r)
        if oracle is None:
            values.append(math.nan)
            continue
        speed, look = robot_time_model(r)
        values.append(
            time_efficiency_value(bool(r["success"]), oracle, float(r["search_time_s"]), speed, look)
        )
    return np.asarray(values, dtype=np.float64)


def planning_median_ms(records: Iterable[Mapping[str, Any]]) -> Interval | None:
    """Median planning step time [ms] over every ``planning_times_s`` entry of ``records``.

    Returns an :class:`Interval` whose ``mean`` is the median, with NaN bounds and ``n`` the
    number of steps; None when no record carries a step time (old records).
    """
    steps = [
        float(t)
        for r in records
        for t in (r.get("planning_times_s") or ())
    ]
    if not steps:
        return None
    data = np.asarray(steps, dtype=np.float64)
    if not np.all(np.isfinite(data)) or np.any(data < 0.0):
        raise ValueError(f"planning_times_s must be finite and >= 0 [s], got {steps}")
    return Interval(float(np.median(data)) * 1e3, math.nan, math.nan, int(data.size))


def record_row(record: Mapping[str, Any]) -> str:
    """The row (cell target) of a record: its target, suffixed for an added placement."""
    return row_target(str(record["target"]), record.get("placement_origin") == "added")


def summarize_cell(
    records: Sequence[Mapping[str, Any]], confidence: float = DEFAULT_CONFIDENCE
) -> CellSummary:
    """Summarise the records of one cell (all must share scene, target and method)."""
    if not records:
        raise ValueError("summarize_cell needs at least one record")
    first = records[0]
    cell = (first["scene"], record_row(first), first["method"])
    for record in records:
        if (record["scene"], record_row(record), record["method"]) != cell:
            raise ValueError(f"records of different cells: {cell} and {record.get('key')}")
    successes = int(sum(bool(r["success"]) for r in records))
    oracle = [v for r in records if (v := _finite_oracle(r)) is not None]
    ratios = oracle_ratios(records)
    spl = spl_values(records)
    te = time_efficiency_values(records)
    te = te[np.isfinite(te)]
    unsearchable = sum(r.get("termination") == UNSEARCHABLE for r in records)

    def interval(values: Any, metric: str) -> Interval:
        return mean_interval(values, confidence, METRIC_RANGES[metric])

    return CellSummary(
        scene=str(cell[0]),
        target=str(cell[1]),
        method=str(cell[2]),
        n=len(records),
        n_success=successes,
        views=interval([r["views"] for r in records], "views"),
        search_time_s=interval([r["search_time_s"] for r in records], "search_time_s"),
        path_length_m=interval([r["path_length_m"] for r in records], "path_length_m"),
        success_rate=wilson_interval(successes, len(records), confidence),
        oracle_path_length_m=interval(oracle, "oracle_path_length_m") if oracle else None,
        oracle_ratio=interval(ratios, "oracle_ratio") if ratios.size else None,
        spl=interval(spl, "spl") if spl.size else None,
        planning_ms_median=planning_median_ms(records),
        n_unsearchable=unsearchable,
        time_efficiency=(
            interval(te, "time_efficiency")
            if te.size
            else Interval(math.nan, math.nan, math.nan, 0, confidence)
        ),
        n_no_oracle=len(records) - len(oracle) - unsearchable,
    )


def summarize(
    records: Iterable[Mapping[str, Any]], confidence: float = DEFAULT_CONFIDENCE
) -> list[CellSummary]:
    """One :class:`CellSummary` per (scene, target, method) present in ``records``.

    Ordered by scene and target in order of first appearance, then by method in the order of
    :data:`slim_fg.benchmark.config.METHODS` (unknown methods last, by name).
    """
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    scene_order: dict[str, int] = {}
    target_order: dict[tuple[str, str], int] = {}
    for record in records:
        scene, target = str(record["scene"]), record_row(record)
        scene_order.setdefault(scene, len(scene_order))
        target_order.setdefault((scene, target), len(target_order))
        groups.setdefault((scene, target, str(record["method"])), []).append(record)

    def order(cell: tuple[str, str, str]) -> tuple[int, int, int, str]:
        scene, target, method = cell
        rank = METHODS.index(method) if method in METHODS else len(METHODS)
        return scene_order[scene], target_order[(scene, target)], rank, method

    return [summarize_cell(groups[cell], confidence) for cell in sorted(groups, key=order)]
