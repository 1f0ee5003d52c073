"""Side-by-side tables of several benchmark runs (an ablation, a KB comparison) for docs/results.md.

Usage::

    python tools/compare_runs.py LABEL=RUN_DIR [LABEL=RUN_DIR ...] [--method ihs-unknown]
        [--metrics success_rate,views,spl] [--unobservable]

Each RUN_DIR is a ``slim-fg bench --out`` folder (its ``episodes.jsonl``; older folders, whose
records carry no ``config_hash``, are read as they are; a folder whose records carry more than
one hash mixes configurations and is refused). Prints one markdown row
per run label and one column group per (scene, target): success rate, mean views and mean SPL of
the chosen method (or of every method, one row each, without ``--method``). ``--unobservable``
adds, per run, the mean target mass that no reachable pose could see after the first view.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from slim_fg.benchmark.metrics import CellSummary, summarize
from slim_fg.benchmark.store import load_records

SHORT = {"success_rate": "succ", "views": "views", "spl": "SPL", "search_time_s": "time (s)"}


def _value(cell: CellSummary, metric: str) -> str:
    interval = cell.metric(metric)
    if interval is None:
        return "-"
    return f"{interval.mean:.2f}" if metric != "views" else f"{interval.mean:.1f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", metavar="LABEL=RUN_DIR")
    parser.add_argument("--method", default=None, help="only this method (default: every method)")
    parser.add_argument("--metrics", default="success_rate,views,spl")
    parser.add_argument("--unobservable", action="store_true")
    args = parser.parse_args(argv)
    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()]
    rows: list[tuple[str, str, dict[tuple[str, str], CellSummary], float]] = []
    columns: list[tuple[str, str]] = []
    for item in args.runs:
        label, _, folder = item.partition("=")
        path = Path(folder) / "episodes.jsonl"
        if not path.is_file():
            print(f"compare_runs: {path}: no episodes file", file=sys.stderr)
            return 2
        records = load_records(path)
        hashes = {r["config_hash"] for r in records if "config_hash" in r}
        if len(hashes) > 1:
            print(
                f"compare_runs: {path}: records of {len(hashes)} configurations "
                f"({', '.join(sorted(hashes))}); compare folders of one configuration each",
                file=sys.stderr,
            )
            return 2
        if args.method:
            records = [r for r in records if r["method"] == args.method]
        methods = sorted({r["method"] for r in records})
        for method in methods:
            cells = {(c.scene, c.target): c for c in summarize([r for r in records if r["method"] == method])}
            for key in cells:
                if key not in columns:
                    columns.append(key)
            after_first = [
                float(r["unobservable_mass"][1]) for r in records
                if r["method"] == method and len(r.get("unobservable_mass", [])) > 1
            ]
            rows.append((label, method, cells, float(np.mean(after_first)) if after_first else float("nan")))
    header = ["run", "method"] + [f"{t} {SHORT.get(m, m)}" for _, t in columns for m in metrics]
    if args.unobservable:
        header.append("unobservable after view 1")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * 2 + "---:|" * (len(header) - 2))
    for label, method, cells, unobservable in rows:
        values = [
            _value(cells[key], m) if key in cells else "-" for key in columns for m in metrics
        ]
        if args.unobservable:
            values.append(f"{unobservable:.3f}")
        print(f"| {label} | {method} | " + " | ".join(values) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
