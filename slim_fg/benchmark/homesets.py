"""A sweep's results per home set: means over homes with bootstrap intervals, and per home.

A *home set* is the folder holding the scene files (``homes/dev/*.yaml`` -> ``dev``), unless a
``--home-set NAME=GLOB`` rule names it (:func:`home_set_of`). Per home set and method:

- per home ``h``, the mean of each metric over the home's episodes of that method (all its
  targets and trials; SPL and TE over those with a finite oracle path);
- the set's mean is the mean over homes, each home weighing the same, with a 95 % percentile
  bootstrap interval over homes (:func:`~slim_fg.benchmark.intervals.bootstrap_interval`,
  seed :data:`BOOTSTRAP_SEED`, :data:`BOOTSTRAP_RESAMPLES` resamples), cut to the metric's
  range; a home without a value (no finite oracle) is left out of that metric;
- ``Time / UDS``: ``mean_h T_m / mean_h T_uds`` over the homes with both, its interval from the
  same bootstrap resampling homes in pairs.

Written (:func:`write_home_set_tables`) when some set holds two homes or more:
``homesets.md`` (per set, the means and then the per-home table), ``homesets.csv`` (set x
method) and ``homes.csv`` (home x method).
"""

from __future__ import annotations

import fnmatch
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.benchmark.config import METHODS, BenchmarkError
from slim_fg.benchmark.intervals import Interval, bootstrap_interval, bootstrap_means
from slim_fg.benchmark.metrics import (
    METRIC_LABELS,
    METRIC_RANGES,
    spl_values,
    time_efficiency_values,
)
from slim_fg.benchmark.tables import (
    BOLD_RULE,
    DECIMALS,
    clear_best,
    csv_number,
    format_interval,
    interval_fieldnames,
    interval_fields,
    method_label,
    skipped_note,
    write_csv,
    write_markdown,
)

#: Metrics averaged per home, in table order.
HOME_METRICS: tuple[str, ...] = (
    "views",
    "search_time_s",
    "path_length_m",
    "success_rate",
    "spl",
    "time_efficiency",
)

BOOTSTRAP_SEED = 0
BOOTSTRAP_RESAMPLES = 10_000

#: The method informed methods are compared with (``Time / UDS``, ``homes.png``).
REFERENCE_METHOD = "uds"


def parse_home_set(text: str) -> tuple[str, str]:
    """``"NAME=GLOB"`` -> ``(name, glob)`` (BenchmarkError naming the option otherwise)."""
    name, sep, pattern = text.partition("=")
    if not sep or not name.strip() or not pattern.strip():
        raise BenchmarkError(f"--home-set {text!r}: expected NAME=GLOB, e.g. dev='homes/dev/*'")
    return name.strip(), pattern.strip()


def home_set_of(scene_path: str, rules: Sequence[tuple[str, str]] = ()) -> str:
    """The home set of a scene file: the first rule ``(name, glob)`` whose glob matches the
    path as given (or its file name, for a glob without ``/``), else the name of the folder
    holding the file (``.`` resolved)."""
    path = Path(scene_path)
    for name, pattern in rules:
        target = path.name if "/" not in pattern else str(path)
        if fnmatch.fnmatchcase(target, pattern) or fnmatch.fnmatchcase(str(path), pattern):
            return name
    return path.parent.name or path.resolve().parent.name


@dataclass(frozen=True)
class HomeValues:
    """One home's means for one method (``values[metric]``, NaN where undefined)."""

    home_set: str
    home: str
    method: str
    n: int
    values: Mapping[str, float]


@dataclass(frozen=True)
class HomeSetSummary:
    """One home set's means over homes for one method.

    Attributes
    ----------
    home_set, method : the row.
    n_homes : homes with episodes of the method.
    metrics : ``{metric: Interval}`` over homes (``n`` the homes with a value).
    time_vs_reference : ``mean T / mean T_uds`` over the homes with both (None for UDS itself
        or without UDS).
    """

    home_set: str
    method: str
    n_homes: int
    metrics: Mapping[str, Interval]
    time_vs_reference: Interval | None = None
    homes: tuple[HomeValues, ...] = field(default=(), repr=False)


def _mean_or_nan(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else math.nan


def home_values(
    records: Iterable[Mapping[str, Any]], home_sets: Mapping[str, str]
) -> list[HomeValues]:
    """Per (home, method), the means of :data:`HOME_METRICS` over the home's episodes, in the
    order of first appearance (homes) and :data:`~slim_fg.benchmark.config.METHODS`."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for record in records:
        groups.setdefault((str(record["scene"]), str(record["method"])), []).append(record)
    homes = list(dict.fromkeys(scene for scene, _ in groups))

    def order(key: tuple[str, str]) -> tuple[int, int, str]:
        rank = METHODS.index(key[1]) if key[1] in METHODS else len(METHODS)
        return homes.index(key[0]), rank, key[1]

    out = []
    for home, method in sorted(groups, key=order):
        group = groups[(home, method)]
        spl = spl_values(group)
        values = {
            "views": float(np.mean([r["views"] for r in group])),
            "search_time_s": float(np.mean([r["search_time_s"] for r in group])),
            "path_length_m": float(np.mean([r["path_length_m"] for r in group])),
            "success_rate": float(np.mean([bool(r["success"]) for r in group])),
            "spl": float(spl.mean()) if spl.size else math.nan,
            "time_efficiency": _mean_or_nan(time_efficiency_values(group)),
        }
        out.append(HomeValues(home_sets.get(home, home), home, method, len(group), values))
    return out


def ratio_interval(
    numerator: np.ndarray, denominator: np.ndarray, confidence: float = 0.95
) -> Interval | None:
    """``mean(numerator) / mean(denominator)`` over paired homes with a paired percentile
    bootstrap interval (same seed and resamples as the means), cut at 0; None if the
    denominator's mean is 0 or no pair exists."""
    if numerator.size == 0 or float(denominator.mean()) <= 0.0:
        return None
    ratio = float(numerator.mean() / denominator.mean())
    if numerator.size == 1:
        return Interval(ratio, math.nan, math.nan, 1, confidence)
    means = bootstrap_means(np.stack([numerator, denominator]), BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = means[0] / means[1]
    ratios = ratios[np.isfinite(ratios)]
    tail = 0.5 * (1.0 - confidence)
    low, high = (float(q) for q in np.quantile(ratios, [tail, 1.0 - tail]))
    return Interval(ratio, max(0.0, low), high, int(numerator.size), confidence)


def summarize_home_sets(values: Sequence[HomeValues]) -> list[HomeSetSummary]:
    """One :class:`HomeSetSummary` per (home set, method) of ``values``."""
    groups: dict[tuple[str, str], list[HomeValues]] = {}
    for value in values:
        groups.setdefault((value.home_set, value.method), []).append(value)
    out = []
    for (home_set, method), homes in groups.items():
        metrics = {}
        for metric in HOME_METRICS:
            data = np.asarray([h.values[metric] for h in homes], dtype=np.float64)
            data = data[np.isfinite(data)]
            metrics[metric] = (
                bootstrap_interval(
                    data,
                    bounds=METRIC_RANGES[metric],
                    n_resamples=BOOTSTRAP_RESAMPLES,
                    seed=BOOTSTRAP_SEED,
                )
                if data.size
                else Interval(math.nan, math.nan, math.nan, 0)
            )
        ratio = None
        reference = {h.home: h for h in groups.get((home_set, REFERENCE_METHOD), [])}
        if method != REFERENCE_METHOD and reference:
            pairs = [(h.values["search_time_s"], reference[h.home].values["search_time_s"])
                     for h in homes if h.home in reference]
            if pairs:
                num, den = (np.asarray(side, dtype=np.float64) for side in zip(*pairs))
                ratio = ratio_interval(num, den)
        out.append(HomeSetSummary(home_set, method, len(homes), metrics, ratio, tuple(homes)))
    return out


def has_home_sets(values: Sequence[HomeValues]) -> bool:
    """True if some home set holds two homes or more (then the home-set report is written)."""
    sets: dict[str, set[str]] = {}
    for value in values:
        sets.setdefault(value.home_set, set()).add(value.home)
    return any(len(homes) >= 2 for homes in sets.values())


def home_sets_markdown(
    summaries: Sequence[HomeSetSummary], skipped: Sequence[tuple[str, str]] = ()
) -> str:
    """``homesets.md``: per home set, the means over homes, then the per-home table."""
    out = io.StringIO()
    out.write(skipped_note(skipped))
    by_set: dict[str, dict[str, HomeSetSummary]] = {}
    for summary in summaries:
        by_set.setdefault(summary.home_set, {})[summary.method] = summary
    for home_set, by_method in by_set.items():
        methods = list(by_method)
        n_homes = max(s.n_homes for s in by_method.values())
        out.write(f"## Home set `{home_set}` ({n_homes} homes)\n\n")
        out.write(
            "Entries: mean over homes of each home's mean over its episodes (all its targets "
            "and trials, failed ones included), each home weighing the same, [95 % percentile "
            f"bootstrap interval over homes, seed {BOOTSTRAP_SEED}, {BOOTSTRAP_RESAMPLES} "
            "resamples, cut to the metric's range]; SPL and time efficiency over the homes "
            "with a finite oracle path. Time / UDS: mean time over mean UDS time on the same "
            f"homes, homes resampled in pairs. {BOLD_RULE}\n\n"
        )
        out.write("| Metric | " + " | ".join(method_label(m) for m in methods) + " |\n")
        out.write("|---|" + "---:|" * len(methods) + "\n")
        for metric in HOME_METRICS:
            bold = clear_best({m: by_method[m].metrics[metric] for m in methods}, metric)
            entries = [
                format_interval(by_method[m].metrics[metric], DECIMALS[metric], m == bold)
                for m in methods
            ]
            out.write(f"| {METRIC_LABELS[metric]} | " + " | ".join(entries) + " |\n")
        if any(s.time_vs_reference is not None for s in by_method.values()):
            entries = [format_interval(by_method[m].time_vs_reference, 2) for m in methods]
            out.write(f"| Time / {method_label(REFERENCE_METHOD)} | " + " | ".join(entries) + " |\n")
        out.write("| Homes | " + " | ".join(str(by_method[m].n_homes) for m in methods) + " |\n\n")
        out.write(
            "Per home: success rate / mean search time (s) / time efficiency over the home's "
            "episodes of each method.\n\n"
        )
        out.write("| Home | " + " | ".join(method_label(m) for m in methods) + " |\n")
        out.write("|---|" + "---:|" * len(methods) + "\n")
        homes = list(dict.fromkeys(h.home for s in by_method.values() for h in s.homes))
        cells = {(h.home, h.method): h for s in by_method.values() for h in s.homes}
        for home in homes:
            entries = []
            for method in methods:
                value = cells.get((home, method))
                if value is None:
                    entries.append("–")
                    continue
                v = value.values
                te = "–" if math.isnan(v["time_efficiency"]) else f"{v['time_efficiency']:.2f}"
                entries.append(f"{v['success_rate']:.2f} / {v['search_time_s']:.0f} / {te}")
            out.write(f"| `{home}` | " + " | ".join(entries) + " |\n")
        out.write("\n")
    return out.getvalue()


def write_home_set_tables(
    summaries: Sequence[HomeSetSummary],
    out_dir: str | os.PathLike[str],
    skipped: Sequence[tuple[str, str]] = (),
) -> list[Path]:
    """Write ``homesets.md``, ``homesets.csv`` and ``homes.csv``; return their paths."""
    out = Path(out_dir)
    md = write_markdown(
        out / "homesets.md", "Benchmark results per home set", home_sets_markdown(summaries, skipped)
    )
    set_rows = []
    for s in summaries:
        row: dict[str, Any] = {"home_set": s.home_set, "method": s.method, "n_homes": s.n_homes}
        for metric in HOME_METRICS:
            row.update(interval_fields(metric, s.metrics[metric]))
        set_rows.append(row | interval_fields("time_vs_uds", s.time_vs_reference))
    set_fields = ["home_set", "method", "n_homes", *interval_fieldnames((*HOME_METRICS, "time_vs_uds"))]
    home_rows = [
        {"home_set": h.home_set, "home": h.home, "method": h.method, "n": h.n}
        | {m: csv_number(h.values[m]) for m in HOME_METRICS}
        for s in summaries
        for h in s.homes
    ]
    home_fields = ["home_set", "home", "method", "n", *HOME_METRICS]
    return [
        md,
        write_csv(out / "homesets.csv", set_fields, set_rows),
        write_csv(out / "homes.csv", home_fields, home_rows),
    ]
