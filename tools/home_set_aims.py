"""Several sweeps over one set of homes against one UDS: the aims' figures for docs/results.md.

Each sweep folder (``slim-fg bench --out``) holds some methods with one kind of relations; the
baseline folder holds UDS. Per (sweep, method): success, views, search time, TE and SPL as means
over homes (each home the mean of its episodes), with the 95 % percentile bootstrap over homes
(seed 0, 10 000 resamples, as ``homesets.md``), and the mean time over UDS's mean time on the
same homes with its paired bootstrap interval; also success minus UDS's success.

    python tools/home_set_aims.py --uds kb=RUN_KB oracle=RUN_ORACLE misleading=RUN_MIS ...
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.benchmark.homesets import ratio_interval  # noqa: E402
from slim_fg.benchmark.intervals import bootstrap_interval  # noqa: E402
from slim_fg.benchmark.metrics import METRIC_RANGES  # noqa: E402
from slim_fg.benchmark.store import load_records  # noqa: E402

METRICS = ("success_rate", "views", "search_time_s", "time_efficiency", "spl")
NAMES = {"uds": "UDS", "ids-unknown": "IDS-Unknown", "ihs-unknown": "IHS-Unknown"}


def per_home(folder: Path) -> dict[str, dict[str, dict[str, float]]]:
    """method -> home -> metric -> the home's mean."""
    from slim_fg.benchmark.homesets import home_values

    records = load_records(folder / "episodes.jsonl")
    out: dict[str, dict[str, dict[str, float]]] = {}
    for value in home_values(records, {}):
        out.setdefault(value.method, {})[value.home] = dict(value.values)
    return out


def fmt(interval) -> str:  # type: ignore[no-untyped-def]
    return f"{interval.mean:.2f} [{interval.low:.2f}, {interval.high:.2f}]"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweeps", nargs="+", metavar="LABEL=DIR")
    parser.add_argument("--uds", required=True, help="the sweep label holding UDS")
    args = parser.parse_args(argv)
    sweeps = dict(item.split("=", 1) for item in args.sweeps)
    data = {label: per_home(Path(folder)) for label, folder in sweeps.items()}
    uds = data[args.uds]["uds"]
    print("| relations | method | success | views | time (s) | TE | SPL | time / UDS | success - UDS | homes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, methods in data.items():
        for method, homes in methods.items():
            names = sorted(set(homes) & set(uds))
            cells = []
            for metric in METRICS:
                values = np.array([homes[h][metric] for h in names])
                values = values[np.isfinite(values)]
                bounds = METRIC_RANGES.get(metric, (-np.inf, np.inf))
                cells.append(fmt(bootstrap_interval(values, bounds=bounds)))
            time = np.array([homes[h]["search_time_s"] for h in names])
            base = np.array([uds[h]["search_time_s"] for h in names])
            ratio = ratio_interval(time, base)
            gap = np.array([homes[h]["success_rate"] - uds[h]["success_rate"] for h in names])
            ratio_text = "-" if method == "uds" or ratio is None else fmt(ratio)
            gap_text = "-" if method == "uds" else fmt(bootstrap_interval(gap, bounds=(-1.0, 1.0)))
            print(f"| {label} | {NAMES.get(method, method)} | " + " | ".join(cells)
                  + f" | {ratio_text} | {gap_text} | {len(names)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
