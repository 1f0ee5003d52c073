#!/usr/bin/env python3
"""Benchmark slim-fg's loopy BP schedules against libDAI's stored runs and a previous revision.

For each size N the graph is the benchmark family of ``bench/bp/make_graphs.py`` (seed 0,
eps 1e-6), built in-process with ``CompiledFactorGraph.from_groups`` (build time not counted, as
libDAI's ``run_s`` excludes construction). Every measurement runs in a **fresh process** (this
script with ``--worker``), which times its first ``run_loopy_bp`` call (imports done; for the
compiled schedules this includes numba's import and start-up), then ``--repeats`` warm calls
(median), then the first call on the same graph rebuilt as a new object (what a warm process
pays for a graph it has not seen: every set-up is per call, nothing is cached per graph). The revisions alternate process by process (``--rounds`` rounds; medians over rounds),
so the current tree and the ``--baseline`` revision (a ``git worktree``; default: the revision
before the compiled sweeps) see the same load. Read the load average printed first.

libDAI's times are the stored medians of ``../shared/bench/bp/results/libdai_N*.json`` (2-core
x86_64 VM, g++ -O3; init + run); "fastest" is its fastest converging method. issue 32 measured
libDAI again side by side (``ISSUE_LIBDAI``, also N=10, not stored); both ratios are printed.
Each run's marginals are compared with every stored libDAI method: ``fp`` names the closest
one and its max-abs difference (several BP fixed points exist: docs/bp_engine.md).

Usage: .venv/bin/python tools/bench_bp.py [--sizes 5 6 7 8 10 13 20 30 50] [--rounds 3]
       [--repeats 9] [--baseline REV] [--json out.json]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "tests" / "data" / "bp" / "consistency_table.json"
RESULTS = ROOT.parent / "shared" / "bench" / "bp" / "results"
LOCAL_REF = ROOT / "tests" / "data" / "bp" / "libdai_reference.json"

#: issue 32's side-by-side libDAI figures: fastest converging method, seconds, iterations.
ISSUE_LIBDAI = {5: ("SEQFIX", 0.00091, 22), 6: ("SEQFIX", 0.00157, 25), 7: ("SEQFIX", 0.00716, 68),
                8: ("SEQFIX", 0.00612, 35), 10: ("SEQFIX", 0.0206, 55), 13: ("SEQFIX", 0.119, 128),
                20: ("SEQFIX", 0.164, 31), 30: ("SEQRND", 0.542, 15), 50: ("SEQRND", 2.55, 7)}
#: issue 32's slim-fg default (damped parallel) on the same quiet machine as ISSUE_LIBDAI [s]:
#: with the previous revision's default measured here back to back, it rescales our times to
#: that machine state (``calibrated`` ratios), since this VM's load changes times 2-4x.
ISSUE_SLIM_DEFAULT = {5: 0.00346, 6: 0.0035, 7: 0.0182, 8: 0.0069, 10: 0.0133, 13: 0.0458,
                      20: 0.0468, 30: 0.051, 50: 0.231}
#: issue 32's aims: libDAI fastest / slim-fg at least this.
AIM = {5: 1.0, 6: 1.0, 7: 1.0, 8: 1.0, 10: 5.0, 13: 5.0, 20: 5.0, 30: 20.0, 50: 20.0}
SCHEDULES = {"parallel": 0.5, "sequential": 0.0, "seqfix": 0.0, "auto": 0.0}
OLD_SCHEDULES = ("parallel", "sequential")  # what the baseline revision has


def slim_graph(n: int, seed: int = 0, eps: float = 1e-6) -> tuple[Any, list[str]]:
    """The bench graph family: Dirichlet unaries + one shared 6x6x6 consistency table."""
    from slim_fg.relation_graph.compiled import CompiledFactorGraph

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


def libdai_runs(n: int) -> dict[str, dict[str, Any]]:
    """Stored libDAI methods at N: spec -> {run_s, iterations, converged, marginals (V, 6)}."""
    path = RESULTS / f"libdai_N{n}.json"
    if path.exists():
        methods = json.loads(path.read_text())["methods"]
        out = {}
        for key, m in methods.items():
            if "marginals" in m:
                names = sorted(m["marginals"], key=lambda s: tuple(map(int, s.split("_")[1:])))
                out[key] = {"run_s": m.get("run_s_median"), "iterations": m["iterations"],
                            "converged": m["converged"],
                            "marginals": np.array([m["marginals"][k] for k in names])}
        return out
    local = json.loads(LOCAL_REF.read_text()).get(str(n)) if LOCAL_REF.exists() else None
    if local is None:
        return {}
    return {k: {"run_s": None, "iterations": v["iterations"], "converged": v["converged"],
                "marginals": np.array(v["marginals"])}
            for k, v in local.items() if k.startswith("BP_")}


# --------------------------------------------------------------------------------- worker
def worker(root: Path, n: int, schedule: str, repeats: int) -> dict[str, Any]:
    """Runs in a fresh process with ``root``'s slim_fg first on sys.path."""
    sys.path.insert(0, str(root))
    import slim_fg
    from slim_fg.relation_graph.loopy_bp import BPConfig, run_loopy_bp

    assert Path(slim_fg.__file__).resolve().is_relative_to(root.resolve()), slim_fg.__file__
    graph, _ = slim_graph(n)
    cfg = BPConfig(schedule=schedule, damping=SCHEDULES[schedule])  # type: ignore[arg-type]
    t0 = time.perf_counter()
    res = run_loopy_bp(graph, cfg)
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = run_loopy_bp(graph, cfg)
        times.append(time.perf_counter() - t0)
    other, _ = slim_graph(n)  # the same graph rebuilt: a new object, so no per-graph cache
    t0 = time.perf_counter()
    run_loopy_bp(other, cfg)
    first_other = time.perf_counter() - t0
    return {"first_s": first, "warm_s": statistics.median(times), "min_s": min(times),
            "first_other_s": first_other,
            "iterations": res.iterations, "converged": bool(res.converged),
            "used": getattr(res, "schedule", schedule), "marginals": res.stacked().tolist()}


def run_worker(root: Path, n: int, schedule: str, repeats: int) -> dict[str, Any]:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(root), str(n),
           schedule, str(repeats)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=root)
    if done.returncode != 0:
        raise RuntimeError(f"worker {root} N={n} {schedule} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def baseline_tree(rev: str | None) -> tuple[str, Path, tempfile.TemporaryDirectory[str]]:
    if rev is None:  # the parent of the commit that added the compiled sweeps
        added = subprocess.run(["git", "log", "--diff-filter=A", "--format=%H", "--",
                                "slim_fg/relation_graph/bp_kernels.py"], cwd=ROOT, text=True,
                               capture_output=True, check=True).stdout.split()
        rev = f"{added[-1]}^" if added else "HEAD"
    sha = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, text=True,
                         capture_output=True, check=True).stdout.strip()
    tmp = tempfile.TemporaryDirectory(prefix="bench_bp_")
    path = Path(tmp.name) / sha
    subprocess.run(["git", "worktree", "add", "--detach", "-q", str(path), sha], cwd=ROOT,
                   check=True)
    return sha, path, tmp


def closest(marg: np.ndarray, runs: dict[str, dict[str, Any]]) -> tuple[str, float]:
    gaps = {k.removeprefix("BP_"): float(np.abs(marg - r["marginals"]).max())
            for k, r in runs.items() if r["marginals"].shape == marg.shape}
    if not gaps:
        return "-", float("nan")
    best = min(gaps, key=gaps.__getitem__)
    return best, gaps[best]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5, 6, 7, 8, 10, 13, 20, 30, 50])
    ap.add_argument("--rounds", type=int, default=3, help="fresh processes per measurement")
    ap.add_argument("--repeats", type=int, default=9, help="warm calls per process (N <= 13)")
    ap.add_argument("--baseline", default=None, help="git revision to compare with")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--schedules", nargs="+", default=list(SCHEDULES), choices=list(SCHEDULES))
    ap.add_argument("--json", type=Path, help="write the measured numbers here")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()}; libDAI from {RESULTS if RESULTS.exists() else '-'}")
    trees: list[tuple[str, Path, tuple[str, ...]]] = [("new", ROOT, tuple(args.schedules))]
    keep = None
    if not args.no_baseline:
        sha, path, keep = baseline_tree(args.baseline)
        trees.append((f"old {sha}", path, tuple(s for s in OLD_SCHEDULES if s in args.schedules)))
    rows = []
    try:
        for n in args.sizes:
            reps = args.repeats if n <= 13 else max(3, args.repeats // 3)
            runs = libdai_runs(n)
            got: dict[tuple[str, str], list[dict[str, Any]]] = {}
            for _ in range(args.rounds):  # alternate revisions and schedules, process by process
                for label, root, scheds in trees:
                    for s in scheds:
                        got.setdefault((label, s), []).append(run_worker(root, n, s, reps))
            rows.append(report(n, got, runs))
    finally:
        if keep is not None:
            subprocess.run(["git", "worktree", "remove", "--force", str(trees[1][1])], cwd=ROOT,
                           check=False)
            keep.cleanup()
    if args.json:
        args.json.write_text(json.dumps(_finite(rows), indent=1, allow_nan=False, default=str))
    print(markdown(rows))
    return 0


def markdown(rows: list[dict[str, Any]]) -> str:
    """issue 32's table (docs/bp_engine.md): seconds = median of the processes' warm medians
    (min in brackets); ratios = issue 32's libDAI fastest / auto, raw and calibrated (our time
    times issue 32's default / the previous default measured here)."""
    head = ("| N (vars / factors) | libDAI fastest: issue 32 (stored) s, it | previous default "
            "(s, it) | previous sequential | default = parallel | sequential | seqfix | auto | "
            "libDAI fastest / auto: **calibrated** median (min); raw median (min) | aim | first call / warm: default, auto |")
    lines = [head, "|" + "---|" * 11]

    def cell(run: dict[str, Any] | None) -> str:
        if run is None:
            return "-"
        return f"{run['warm_s']:.3g} ({run['min_s']:.3g}; {run['iterations']})"

    for row in rows:
        n = row["N"]
        runs = row["runs"]
        old = {k.split()[-1]: v for k, v in runs.items() if k.startswith("old")}
        new = {k.split()[-1]: v for k, v in runs.items() if k.startswith("new")}
        auto = new.get("auto")
        lib = row["issue_libdai_s"]
        stored = row["libdai_s"]
        ratio = f"{lib / auto['warm_s']:.2f} ({lib / auto['min_s']:.2f})" if auto and lib else "-"
        base = old.get("parallel")
        if auto and lib and base and n in ISSUE_SLIM_DEFAULT:
            cal = lib / ISSUE_SLIM_DEFAULT[n]
            ratio = (f"**{cal * base['warm_s'] / auto['warm_s']:.1f}** "
                     f"({cal * base['min_s'] / auto['min_s']:.1f}); raw {ratio}")
        first = ", ".join(f"{r['first_s'] / r['warm_s']:.2g}" for r in (new.get("parallel"), auto)
                          if r is not None)
        issue = ISSUE_LIBDAI.get(n)
        lines.append(
            f"| {n} ({n * (n - 1) // 2} / {n * (n - 1) // 2 + n * (n - 1) * (n - 2) // 6}) | "
            f"{issue[0] if issue else '-'} {lib or float('nan'):.3g} "
            f"({stored if stored == stored else float('nan'):.3g}), {issue[2] if issue else '-'} | "
            f"{cell(old.get('parallel'))} | {cell(old.get('sequential'))} | "
            f"{cell(new.get('parallel'))} | {cell(new.get('sequential'))} | "
            f"{cell(new.get('seqfix'))} | {cell(auto)} | {ratio} | >= {AIM.get(n, '-')} | "
            f"{first} |")
    return "\n".join(lines)


def _finite(x: Any) -> Any:
    """NaN / inf -> None, recursively (JSON without non-finite numbers)."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return None if isinstance(x, float) and not np.isfinite(x) else x


def report(n: int, got: dict[tuple[str, str], list[dict[str, Any]]],
           runs: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Print one size's lines and return its row."""
    conv = {k: v for k, v in runs.items() if v["converged"] and v["run_s"] is not None}
    fast = min(conv, key=lambda k: conv[k]["run_s"]) if conv else None
    lib_s = conv[fast]["run_s"] if fast else float("nan")
    issue = ISSUE_LIBDAI.get(n)
    print(f"N={n}: libDAI fastest stored {fast and fast.removeprefix('BP_')} {lib_s:.3g} s "
          f"({conv[fast]['iterations'] if fast else '-'} it); issue 32: "
          f"{issue[0] if issue else '-'} {issue[1] if issue else float('nan'):.3g} s; "
          f"aim >= {AIM.get(n, float('nan'))}")
    row: dict[str, Any] = {"N": n, "libdai_fastest": fast, "libdai_s": lib_s,
                           "issue_libdai_s": issue[1] if issue else None, "runs": {}}
    for (label, s), res in got.items():
        warm = statistics.median(r["warm_s"] for r in res)
        first = statistics.median(r["first_s"] for r in res)
        other = statistics.median(r["first_other_s"] for r in res)
        point, gap = closest(np.array(res[0]["marginals"]), runs)
        entry = {"warm_s": warm, "first_s": first, "first_other_s": other,
                 "min_s": min(r["min_s"] for r in res),
                 "iterations": res[0]["iterations"], "converged": res[0]["converged"],
                 "used": res[0]["used"], "fixed_point": point, "maxabs": gap,
                 "ratio_stored": lib_s / warm, "ratio_issue": issue[1] / warm if issue else None}
        row["runs"][f"{label} {s}"] = entry
        print(f"  {label:12s} {s:10s} {warm:9.5f} s (min {entry['min_s']:.5f}, first "
              f"{first:.4f} = {first / warm:5.1f}x warm; new graph {other / warm:4.2f}x) "
              f"it={entry['iterations']:4d} "
              f"{'conv' if entry['converged'] else 'NOT conv'} | libDAI fastest / this: "
              f"stored {entry['ratio_stored']:5.2f}, issue "
              f"{entry['ratio_issue'] if issue else float('nan'):5.2f} | fp {point} "
              f"{gap:.1e} [{entry['used']}]")
    return row


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[1] == "--worker":
        print(json.dumps(worker(Path(sys.argv[2]), int(sys.argv[3]), sys.argv[4],
                                int(sys.argv[5]))))
        raise SystemExit(0)
    raise SystemExit(main())
