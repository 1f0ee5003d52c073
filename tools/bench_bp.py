#!/usr/bin/env python3
"""Benchmark slim-fg's loopy BP against libDAI's recorded times on SLiM-shaped graphs.

For each size N the graph is the benchmark family of ``bench/bp/make_graphs.py`` (seed 0,
eps 1e-6), built in-process with ``CompiledFactorGraph.from_groups`` (the construction the
relation builder uses; build time is printed separately and is not part of the BP time, as
libDAI's ``run_s`` excludes construction). Each configuration is run ``--repeats`` times in this
process after one warm-up run; the median and minimum wall times are reported (time.perf_counter
around ``run_loopy_bp``: engine set-up + iterations). Peak memory is measured in one extra run
with ``tracemalloc`` (numpy reports its buffers to it) and the process's peak RSS is printed.

libDAI's times (2-core x86_64 VM, g++ -O3, medians of 3-7 runs) are copied below from the
project's BP benchmark README; if that benchmark's ``results/`` folder exists (``--results``),
its ``run_s_median`` values and marginals are used instead, and the max-abs difference of our
parity run against libDAI's ``BP_PARALL_damp0.5`` marginals is printed.

Timings on this VM drift by up to 40 % between days and depend on other load: compare ratios,
and read the load average printed at the start.

Usage: .venv/bin/python tools/bench_bp.py [--sizes 13 20 30 50] [--repeats 7] [--exact]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import resource
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slim_fg.relation_graph.compiled import CompiledFactorGraph  # noqa: E402
from slim_fg.relation_graph.loopy_bp import PARITY_CONFIG, BPConfig, run_loopy_bp  # noqa: E402

TABLE = ROOT / "tests" / "data" / "bp" / "consistency_table.json"
LOCAL_REF = ROOT / "tests" / "data" / "bp" / "libdai_reference.json"
DEFAULT_RESULTS = ROOT.parent / "shared" / "bench" / "bp" / "results"

#: libDAI init+run medians [s] and iterations (bench/bp README); NC = not converged.
LIBDAI = {
    5: {"SEQRND": (0.0014, 28), "SEQFIX": (0.0008, 22), "PARALL": (0.0016, 43),
        "PARALL_damp0.5": (0.0050, 91), "JTREE": (0.052, 1)},
    13: {"SEQRND": (0.21, 160), "SEQFIX": (0.16, 128), "PARALL": (0.53, 354),
         "PARALL_damp0.5": (0.83, 468)},
    20: {"SEQRND": (0.25, 35), "SEQFIX": (0.19, 31), "PARALL": (7.0, None),
         "PARALL_damp0.5": (0.90, 111)},
    30: {"SEQRND": (0.69, 15), "SEQFIX": (1.09, 31), "PARALL": (39.0, None),
         "PARALL_damp0.5": (2.0, 50)},
    50: {"SEQRND": (3.0, 7), "SEQFIX": (6.3, 31), "PARALL": (275.0, None),
         "PARALL_damp0.5": (9.8, 33)},
}
#: pgmpy VariableElimination, N=5, recorded with libDAI's numbers [s].
PGMPY_VE_N5 = 0.074


def slim_graph(n: int, seed: int = 0, eps: float = 1e-6) -> tuple[CompiledFactorGraph, list[str]]:
    """The bench graph family: Dirichlet unaries + one shared 6x6x6 consistency table."""
    rng = np.random.default_rng([seed, n])
    pairs = list(itertools.combinations(range(n), 2))
    index = {p: i for i, p in enumerate(pairs)}
    unary = rng.dirichlet(np.ones(6), size=len(pairs)) + 1e-3
    unary /= unary.sum(1, keepdims=True)
    triples = np.array([[index[(i, j)], index[(i, k)], index[(j, k)]]
                        for i, j, k in itertools.combinations(range(n), 3)], dtype=np.int64)
    table = np.asarray(json.loads(TABLE.read_text())["table"], dtype=float)
    table = np.where(table > 0, 1.0, eps)
    names = [f"R_{i}_{j}" for i, j in pairs]
    graph = CompiledFactorGraph.from_groups(
        names, [6] * len(pairs), [(np.arange(len(pairs))[:, None], unary), (triples, table)]
    )
    return graph, names


def libdai_numbers(n: int, results: Path | None) -> tuple[dict, dict | None]:
    """(method -> (seconds, iterations or None)), and libDAI's damped marginals if available."""
    numbers = dict(LIBDAI.get(n, {}))
    ref = None
    path = results / f"libdai_N{n}.json" if results else None
    if path is not None and path.exists():
        methods = json.loads(path.read_text())["methods"]
        for key, m in methods.items():
            if "run_s_median" in m:
                numbers[key.removeprefix("BP_")] = (
                    m["run_s_median"], m["iterations"] if m["converged"] else None)
        ref = methods.get("BP_PARALL_damp0.5", {}).get("marginals")
    elif LOCAL_REF.exists():  # the trimmed copy the tests use (N <= 30)
        local = json.loads(LOCAL_REF.read_text()).get(str(n))
        if local is not None:
            ref = dict(zip(local["var_names"], local["BP_PARALL_damp0.5"]["marginals"]))
    return numbers, ref


def time_config(graph: CompiledFactorGraph, cfg: BPConfig, repeats: int):
    run_loopy_bp(graph, cfg)  # warm-up (imports, page faults)
    times = []
    res = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = run_loopy_bp(graph, cfg)
        times.append(time.perf_counter() - t0)
    tracemalloc.start()
    run_loopy_bp(graph, cfg)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return res, statistics.median(times), min(times), peak


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[13, 20, 30, 50])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--results", type=Path, default=DEFAULT_RESULTS,
                    help="libDAI results folder of the BP benchmark, if present")
    ap.add_argument("--exact", action="store_true", help="also time pgmpy VE at N=5")
    ap.add_argument("--json", type=Path, help="write the measured numbers here")
    args = ap.parse_args()
    results = args.results if args.results.exists() else None
    print(f"load average {os.getloadavg()}; libDAI numbers from "
          f"{results or 'the copy in this script'}; {args.repeats} repeats, median (min)")
    configs = {
        "default=parity (parallel, damping 0.5)": PARITY_CONFIG,
        "sequential (damping 0)": BPConfig(schedule="sequential", damping=0.0),
    }
    rows = []
    for n in args.sizes:
        t0 = time.perf_counter()
        graph, names = slim_graph(n)
        build_s = time.perf_counter() - t0
        lib, ref = libdai_numbers(n, results)
        converging = {k: v for k, v in lib.items() if v[1] is not None and k != "JTREE"}
        fastest = min(converging.items(), key=lambda kv: kv[1][0]) if converging else None
        damped = lib.get("PARALL_damp0.5")
        for label, cfg in configs.items():
            reps = args.repeats if n <= 20 else max(3, args.repeats // 2)
            res, med, best, peak = time_config(graph, cfg, reps)
            diff = (float(np.abs(res.stacked() - np.array([ref[k] for k in names])).max())
                    if ref is not None else float("nan"))
            row = {
                "N": n, "config": label, "iterations": res.iterations,
                "converged": res.converged, "median_s": med, "min_s": best,
                "peak_MB": peak / 2**20, "build_s": build_s,
                "maxabs_vs_libdai_damped": diff,
                "libdai_fastest": fastest[0] if fastest else None,
                "libdai_fastest_s": fastest[1][0] if fastest else None,
                "libdai_damped_s": damped[0] if damped else None,
            }
            rows.append(row)
            f_ratio = row["libdai_fastest_s"] / med if fastest else float("nan")
            f_best = row["libdai_fastest_s"] / best if fastest else float("nan")
            d_ratio = row["libdai_damped_s"] / med if damped else float("nan")
            row.update(speedup_vs_fastest_median=f_ratio, speedup_vs_fastest_min=f_best,
                       speedup_vs_damped_median=d_ratio)
            print(
                f"N={n:3d} {label:40s} it={res.iterations:4d} conv={res.converged!s:5s} "
                f"{med:7.4f} s (min {best:.4f})  peak {row['peak_MB']:6.1f} MB  "
                f"build {build_s:.3f} s | libDAI fastest {row['libdai_fastest']} "
                f"{row['libdai_fastest_s']:.3g} s: {f_ratio:4.1f}x faster (min {f_best:4.1f}x); "
                f"damped PARALL {row['libdai_damped_s']:.3g} s: {d_ratio:4.1f}x; "
                f"max|diff| vs damped {diff:.1e}"
            )
    if args.exact:
        from slim_fg.relation_graph.exact import pgmpy_marginals

        graph, _ = slim_graph(5)
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            pgmpy_marginals(graph)
            times.append(time.perf_counter() - t0)
        res, med, best, peak = time_config(graph, PARITY_CONFIG, args.repeats)
        print(f"N=  5 pgmpy VE (exact, all marginals) {statistics.median(times):.4f} s "
              f"(recorded {PGMPY_VE_N5} s); our BP {med:.4f} s -> "
              f"{statistics.median(times) / med:.1f}x; libDAI JTREE {LIBDAI[5]['JTREE'][0]} s")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
