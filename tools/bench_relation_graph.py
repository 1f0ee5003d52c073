"""Benchmark: building the SLiM relation graph at 13, 30 and 50 entities.

Times (median of ``--repeats`` runs, ``time.perf_counter``, one process, after one warm-up run):

* ``build``   ``build_relation_graph`` (entities + KB -> F_CS rows, F_LC scopes, compiled graph on
  the ``from_groups`` fast path with one shared triplet table);
* ``pgmpy``   the lazy ``RelationGraph.factor_graph`` (one ``DiscreteFactor`` per factor);
* ``from_pgmpy`` compiling that pgmpy graph back (``CompiledFactorGraph.from_pgmpy``): the
  route a caller without the fast path would take;
* ``bp``      ``run_loopy_bp`` with the engine default (damped parallel, libDAI parity).

Entities: the paper's 13, then the bundled vocabulary's classes in file order up to 30 and 50.
The ratio column is ``(pgmpy + from_pgmpy) / build``. pgmpy's own ``check_model`` (164 s at 50
entities, per issue 3) is not run.

Usage: ``python tools/bench_relation_graph.py [--repeats 5] [--sizes 13 30 50]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import tracemalloc
from collections.abc import Callable
from typing import Any


def _median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    out = fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="+", default=[13, 30, 50])
    args = parser.parse_args(argv)

    from slim_fg.cli.marginals import PAPER_ENTITIES
    from slim_fg.knowledge_base.store import load_knowledge_base
    from slim_fg.relation_graph.build import build_relation_graph
    from slim_fg.relation_graph.compiled import CompiledFactorGraph
    from slim_fg.relation_graph.loopy_bp import run_loopy_bp

    kb = load_knowledge_base()
    pool = list(PAPER_ENTITIES) + [c for c in kb.classes if c not in PAPER_ENTITIES]
    print(f"{'N':>3} {'vars':>5} {'factors':>7} {'build s':>9} {'peak MB':>8} {'pgmpy s':>8} "
          f"{'from_pgmpy s':>12} {'ratio':>7} {'bp s':>7} {'bp it':>5}")
    for n in args.sizes:
        if n > len(pool):
            print(f"{n}: only {len(pool)} classes in the KB", file=sys.stderr)
            continue
        ents = pool[:n]
        t_build, g = _median_time(lambda ents=ents: build_relation_graph(ents, kb), args.repeats)
        tracemalloc.start()
        build_relation_graph(ents, kb)
        peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        reps = max(1, args.repeats // 2)
        t_pg, fg = _median_time(lambda g=g: g.compiled.to_pgmpy(), reps)
        t_back, _ = _median_time(lambda fg=fg: CompiledFactorGraph.from_pgmpy(fg), reps)
        t_bp, res = _median_time(lambda g=g: run_loopy_bp(g.compiled), reps)
        print(f"{n:>3} {g.n_variables:>5} {g.n_factors:>7} {t_build:>9.4f} {peak_mb:>8.1f} "
              f"{t_pg:>8.2f} {t_back:>12.2f} {(t_pg + t_back) / t_build:>7.0f} {t_bp:>7.3f} "
              f"{res.iterations:>5}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
