"""Table I of a sweep as Markdown and CSV (``table.md``, ``table.csv``).

- ``table.md``: per scene, the layout of the paper's Table I: one row per (target, metric), one
  column per method, each entry ``mean [low, high]`` (95 % intervals, see
  :mod:`slim_fg.benchmark.metrics`). Bold marks a row's best mean only where its interval lies
  clear of every other method's in the row (the caption says so); otherwise nothing is bold.
  Episodes on added placements (``--placements all``) have rows of their own, ``Cup (added)``
  (``cup (added)`` in ``table.csv``). Pairs of (home, target) the plan skipped are counted at
  the top.
- ``table.csv``: one row per (scene, target, method) with ``n``, ``n_success`` and
  ``<metric>_mean``, ``<metric>_low``, ``<metric>_high`` for every metric (empty where
  undefined), full float precision, then ``n_unsearchable``, ``planning_ms_median`` (empty
  without step times) and ``n_no_oracle``.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from slim_fg.benchmark.config import METHOD_LABELS
from slim_fg.benchmark.intervals import Interval
from slim_fg.benchmark.metrics import HIGHER_IS_BETTER, METRIC_LABELS, METRICS, CellSummary
from slim_fg.io_utils import atomic_write

#: Decimals per metric in ``table.md`` (the paper's: views 2, time 0, path 2, success 2).
DECIMALS: Mapping[str, int] = {
    "views": 2,
    "search_time_s": 1,
    "path_length_m": 2,
    "success_rate": 2,
    "oracle_path_length_m": 2,
    "oracle_ratio": 2,
    "spl": 2,
    "time_efficiency": 2,
    "planning_ms_median": 1,
}

CSV_METRICS: tuple[str, ...] = (
    "views",
    "search_time_s",
    "path_length_m",
    "success_rate",
    "oracle_path_length_m",
    "oracle_ratio",
    "spl",
    "time_efficiency",
)

#: Single-value columns of ``table.csv`` after the interval columns.
CSV_EXTRA: tuple[str, ...] = ("n_unsearchable", "planning_ms_median", "n_no_oracle")

#: The caption's rule for bold entries (every table that bolds states it).
BOLD_RULE = (
    "Bold: the best mean of a row, only where its 95 % interval lies clear of (does not "
    "overlap) every other method's interval in the row; otherwise nothing is bold."
)


def target_label(target: str) -> str:
    """``"coffee machine"`` -> ``"Coffee Machine"`` (the paper's row labels)."""
    return " ".join(word.capitalize() for word in target.replace("_", " ").split())


def method_label(method: str) -> str:
    """Display name of a method (the method itself if unknown)."""
    return METHOD_LABELS.get(method, method)


def _fmt(value: float, decimals: int) -> str:
    return "–" if math.isnan(value) else f"{value:.{decimals}f}"


def format_interval(interval: Interval | None, decimals: int, bold: bool = False) -> str:
    """``"mean [low, high]"`` (``"–"`` for a missing value or bound)."""
    if interval is None:
        return "–"
    mean = _fmt(interval.mean, decimals)
    if bold:
        mean = f"**{mean}**"
    if math.isnan(interval.low):
        return mean
    return f"{mean} [{_fmt(interval.low, decimals)}, {_fmt(interval.high, decimals)}]"


def group_cells(
    summaries: Iterable[CellSummary],
) -> dict[str, dict[str, dict[str, CellSummary]]]:
    """``{scene: {target: {method: summary}}}``, keeping the order of ``summaries``."""
    grouped: dict[str, dict[str, dict[str, CellSummary]]] = {}
    for cell in summaries:
        grouped.setdefault(cell.scene, {}).setdefault(cell.target, {})[cell.method] = cell
    return grouped


def clear_best(intervals: Mapping[str, Interval | None], metric: str) -> str | None:
    """The key of ``intervals`` to print bold for ``metric`` (:data:`BOLD_RULE`), or None.

    The best mean (highest or lowest by :data:`~slim_fg.benchmark.metrics.HIGHER_IS_BETTER`)
    whose interval lies strictly beyond every other entry's interval; None with fewer than two
    entries, an entry without interval bounds, a tie, or an overlap.
    """
    entries = {
        key: iv for key, iv in intervals.items() if iv is not None and not math.isnan(iv.mean)
    }
    if len(entries) < 2 or any(math.isnan(iv.low) or math.isnan(iv.high) for iv in entries.values()):
        return None
    higher = HIGHER_IS_BETTER[metric]
    best = (max if higher else min)(entries, key=lambda key: entries[key].mean)
    others = [iv for key, iv in entries.items() if key != best]
    if higher:
        clear = all(entries[best].low > iv.high for iv in others)
    else:
        clear = all(entries[best].high < iv.low for iv in others)
    return best if clear else None


def skipped_note(skipped: Sequence[tuple[str, str]]) -> str:
    """One line counting the (home, target) pairs the plan skipped (the home has no target of
    the class), naming them; empty without any."""
    if not skipped:
        return ""
    shown = "; ".join(f"{scene}: {target}" for scene, target in skipped[:20])
    more = f"; and {len(skipped) - 20} more" if len(skipped) > 20 else ""
    return (
        f"Skipped (home, target) pairs: {len(skipped)} (the home has no target of the class, or "
        f"'(no target)': none at all): "
        f"{shown}{more}.\n\n"
    )


def markdown_table(
    summaries: Sequence[CellSummary], skipped: Sequence[tuple[str, str]] = ()
) -> str:
    """Table I as Markdown, one section per scene (see the module docstring)."""
    out = io.StringIO()
    out.write(skipped_note(skipped))
    for scene, by_target in group_cells(summaries).items():
        methods = list(dict.fromkeys(m for by_method in by_target.values() for m in by_method))
        cells_all = [c for by_method in by_target.values() for c in by_method.values()]
        trials = ", ".join(map(str, sorted({c.n for c in cells_all})))
        out.write(f"## Scene `{scene}`\n\n")
        out.write(
            f"Trials per cell: {trials}. Entries: mean [95 % interval]; views, time and path "
            "are means over all trials (failed ones included), with t-intervals cut at 0; "
            "success rate with its Wilson interval; SPL and time efficiency over the trials "
            "with a finite oracle path (t-intervals cut to [0, 1]); planning: the median step "
            f"time, no interval. {BOLD_RULE}\n\n"
        )
        missing = sum(c.n_no_oracle for c in cells_all)
        if missing:
            out.write(
                f"{missing} trial(s) lack `oracle_path_length_m` (older records): their SPL and "
                "time efficiency are undefined and left out of the means ('–' where none "
                "remains).\n\n"
            )
        out.write("| Target | Metric | " + " | ".join(method_label(m) for m in methods) + " |\n")
        out.write("|---|---|" + "---:|" * len(methods) + "\n")
        for target, by_method in by_target.items():
            cells = [by_method[m] for m in methods if m in by_method]
            shown = [m for m in METRICS if any(c.metric(m) is not None for c in cells)]
            for row, metric in enumerate(shown):
                bold = clear_best({c.method: c.metric(metric) for c in cells}, metric)
                entries = []
                for method in methods:
                    cell = by_method.get(method)
                    interval = cell.metric(metric) if cell is not None else None
                    entries.append(format_interval(interval, DECIMALS[metric], method == bold))
                label = target_label(target) if row == 0 else ""
                out.write(f"| {label} | {METRIC_LABELS[metric]} | " + " | ".join(entries) + " |\n")
        out.write("\n")
    return out.getvalue()


def csv_number(value: float) -> str:
    """A CSV field: full precision, empty for NaN."""
    return "" if math.isnan(value) else repr(float(value))


def csv_rows(summaries: Sequence[CellSummary]) -> list[dict[str, Any]]:
    """The rows of ``table.csv`` (see the module docstring)."""
    rows = []
    for cell in summaries:
        row: dict[str, Any] = {
            "scene": cell.scene,
            "target": cell.target,
            "method": cell.method,
            "n": cell.n,
            "n_success": cell.n_success,
        }
        for metric in CSV_METRICS:
            row.update(interval_fields(metric, getattr(cell, metric)))
        row["n_unsearchable"] = cell.n_unsearchable
        planning = cell.planning_ms_median
        row["planning_ms_median"] = csv_number(planning.mean) if planning is not None else ""
        row["n_no_oracle"] = cell.n_no_oracle
        rows.append(row)
    return rows


def interval_fields(name: str, interval: Interval | None) -> dict[str, str]:
    """``{name_mean, name_low, name_high}`` CSV fields of an interval (empty where undefined)."""
    parts = ("mean", "low", "high")
    return {
        f"{name}_{p}": csv_number(getattr(interval, p)) if interval is not None else ""
        for p in parts
    }


def interval_fieldnames(names: Iterable[str]) -> list[str]:
    """The CSV column names of :func:`interval_fields` for every name."""
    return [f"{name}_{part}" for name in names for part in ("mean", "low", "high")]


def write_markdown(path: Path, title: str, body: str) -> Path:
    """Write ``# title`` and ``body`` to ``path`` atomically."""
    with atomic_write(path) as handle:
        handle.write(f"# {title}\n\n")
        handle.write(body)
    return path


def write_csv(path: Path, fieldnames: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write ``rows`` as CSV to ``path`` atomically."""
    with atomic_write(path) as handle:
        writer = csv.DictWriter(handle, fieldnames=list(fieldnames), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return path


def write_tables(
    summaries: Sequence[CellSummary],
    out_dir: str | os.PathLike[str],
    skipped: Sequence[tuple[str, str]] = (),
) -> list[Path]:
    """Write ``table.md`` and ``table.csv`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    title = "Benchmark results (layout of the paper's Table I)"
    md_path = write_markdown(out / "table.md", title, markdown_table(summaries, skipped))
    fieldnames = [
        "scene", "target", "method", "n", "n_success", *interval_fieldnames(CSV_METRICS),
        *CSV_EXTRA,
    ]
    return [md_path, write_csv(out / "table.csv", fieldnames, csv_rows(summaries))]
