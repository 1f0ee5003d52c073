"""Exact inference speed: the junction tree against pgmpy's VariableElimination, back to back.

    .venv/bin/python tools/bench_exact.py [--repeats 3]

Prints, per graph (libDAI's ALARM and testfast, the 5-entity SLiM graph), the median seconds of
``junction_tree`` and of ``pgmpy_marginals`` (one query per variable), their ratio and the
largest marginal difference.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.exact import pgmpy_marginals
from slim_fg.relation_graph.fileio import read_factor_graph
from slim_fg.relation_graph.junction_tree import junction_tree

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
GRAPHS = (DATA / "libdai" / "alarm.fg", DATA / "libdai" / "testfast.fg", DATA / "bp" / "slim_N5.fg")


def _median_seconds(fn: Callable[[], list[NDArray[np.float64]]], repeats: int) -> tuple[float, list[NDArray[np.float64]]]:
    times, out = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    warnings.simplefilter("ignore", FutureWarning)
    print(f"{'graph':<14} {'junction tree s':>15} {'pgmpy VE s':>11} {'ratio':>7} {'max |diff|':>10}")
    for path in GRAPHS:
        graph = read_factor_graph(path)
        pgmpy_marginals(graph)  # warm-up: pgmpy's first query imports its inference modules
        t_jt, jt = _median_seconds(partial(lambda g: junction_tree(g).marginals, graph), args.repeats)
        t_pg, pg = _median_seconds(partial(pgmpy_marginals, graph), args.repeats)
        diff = max(float(np.abs(a - b).max()) for a, b in zip(jt, pg))
        print(f"{path.name:<14} {t_jt:>15.4f} {t_pg:>11.3f} {t_pg / t_jt:>6.0f}x {diff:>10.1e}")


if __name__ == "__main__":
    main()
