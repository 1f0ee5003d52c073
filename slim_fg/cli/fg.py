"""``slim-fg fg solve``: marginals of a libDAI ``.fg`` / UAI factor graph by loopy BP or exactly.

Output JSON: ``{"method", "schedule", "schedule_used", "damping", "tol", "max_iter", "iterations",
"converged", "max_change", "seconds", "graph", "version", "marginals": {label: [p0, ...]}}``;
``schedule_used`` is what ran (``auto`` says what it picked). ``seconds`` is the inference time only (engine set-up and iterations; no file parsing, no JSON writing).
Exit status 0 on success (also when BP did not converge: ``"converged": false`` and a warning on
stderr), 2 on bad input (unreadable or malformed graph, bad option values, evidence that cannot
hold: a partition function of 0; a graph too large for ``--method exact``).
"""

from __future__ import annotations

import argparse
from typing import Any

from slim_fg.cli.options import bounded_float, bounded_int

_DESCRIPTION = """\
Compute the marginal of every variable of a discrete factor graph.

GRAPH is a libDAI .fg file or a UAI MARKOV file (.uai), plain or gzipped (detected by content).
Variables are keyed in the output by their label as in the file (.fg: the integer label; UAI: the
variable index).

The default, --schedule parallel --damping 0.5 --tol 1e-9 --max-iter 1000, is libDAI's
BP[updates=PARALL,damping=0.5,tol=1e-9]: same start (uniform messages), geometric damping and
stopping rule (largest change of any variable or factor belief <= tol), so it reaches libDAI's
fixed point (within 1e-6 on the SLiM benchmark graphs). --schedule sequential (Gauss-Seidel
sweeps over colour classes of factors, undamped by default, compiled) converges in fewer sweeps
and runs 2-10x faster once loaded (numba's start-up costs ~1 s per process), but may reach another
BP fixed point on loopy graphs; --schedule seqfix sweeps the factors in file order: libDAI's
BP[updates=SEQFIX], same fixed point. --schedule auto runs sequential and falls back to damped
parallel if it does not converge; the output says which ran ("schedule_used"). --method exact
runs a junction tree (greedy min-fill / min-weight elimination order): limited by the largest
clique table, at most 1e8 entries (libDAI's 37-variable ALARM network: 144; the 5-entity SLiM
graph: 1.7e6); larger graphs are refused at once: use BP.

Factors that contradict each other (no joint state has positive weight) are an error naming
them, for both methods, rather than made-up marginals."""


def register(subparsers: Any) -> None:
    """Add the ``fg`` command group (``fg solve``) to the ``slim-fg`` parser."""
    fg = subparsers.add_parser(
        "fg", help="factor-graph tools (loopy BP on .fg / UAI files)",
        description="Factor-graph tools: 'slim-fg fg solve GRAPH --out M.json' computes the "
        "marginals of a libDAI .fg or UAI file by loopy BP or exactly.",
    )
    sub = fg.add_subparsers(dest="fg_command", metavar="SUBCOMMAND")
    sub.required = True
    p = sub.add_parser(
        "solve", help="marginals of a .fg / UAI factor graph",
        description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("graph", metavar="GRAPH", help=".fg or .uai file, optionally gzipped")
    p.add_argument("--method", choices=("bp", "exact"), default="bp",
                   help="loopy BP (default) or exact inference (junction tree; small treewidth only)")
    p.add_argument("--schedule", choices=("parallel", "sequential", "seqfix", "auto"),
                   default="parallel", help="BP message schedule (default: parallel)")
    p.add_argument("--damping", type=bounded_float(0.0, 1.0, high_open=True), default=None,
                   help="geometric damping in [0, 1): old**d * new**(1-d) (default: 0.5 for "
                        "the parallel schedule, 0 for the sequential ones and auto)")
    p.add_argument("--tol", type=bounded_float(0.0), default=1e-9,
                   help="stop when the largest belief change is <= TOL (default: 1e-9)")
    p.add_argument("--max-iter", type=bounded_int(1), default=1000,
                   help="maximum iterations / sweeps (default: 1000)")
    p.add_argument("--log-domain", action="store_true",
                   help="contract log-potentials (for tables spanning > 1e300; slower)")
    p.add_argument("--out", required=True, metavar="MARG.json", help="output JSON file")
    p.set_defaults(func=_solve)


def _solve(args: argparse.Namespace) -> int:
    import json
    import time
    import warnings

    from slim_fg import __version__
    from slim_fg.errors import ConvergenceWarning, FactorGraphError
    from slim_fg.io_utils import atomic_write, check_input_file, check_output_path
    from slim_fg.relation_graph.fileio import read_factor_graph
    from slim_fg.relation_graph.loopy_bp import BPConfig, run_loopy_bp

    check_input_file(args.graph)
    check_output_path(args.out, "--out")
    try:
        damping = args.damping if args.damping is not None else (
            0.5 if args.schedule == "parallel" else 0.0)
        config = BPConfig(schedule=args.schedule, damping=damping, tol=args.tol,
                          max_iter=args.max_iter, log_domain=args.log_domain)
    except ValueError as exc:
        raise FactorGraphError(f"bad option: {exc}") from None
    graph = read_factor_graph(args.graph)
    result: dict[str, Any] = {"method": args.method, "graph": str(args.graph),
                              "version": __version__}
    if args.method == "exact":
        from slim_fg.relation_graph.exact import check_exact_size, exact_marginals

        check_exact_size(graph)
        t0 = time.perf_counter()
        margs = exact_marginals(graph)
        seconds = time.perf_counter() - t0
        result.update(schedule=None, iterations=0, converged=True, max_change=0.0)
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            t0 = time.perf_counter()
            bp = run_loopy_bp(graph, config)
            seconds = time.perf_counter() - t0
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        margs = list(bp.marginals)
        result.update(schedule=config.schedule, schedule_used=bp.schedule,
                      damping=config.damping, tol=config.tol,
                      max_iter=config.max_iter, iterations=bp.iterations,
                      converged=bp.converged, max_change=bp.max_change)
    result["seconds"] = seconds
    result["marginals"] = {
        name: [float(x) for x in m] for name, m in zip(graph.variable_names, margs)
    }
    with atomic_write(args.out) as handle:
        json.dump(result, handle, indent=1, allow_nan=False)
        handle.write("\n")
    state = (f"{result['schedule_used']}, {result['iterations']} iterations, "
             + ("converged" if result["converged"] else "NOT converged")) if args.method == "bp" else "exact"
    print(f"wrote {args.out}: marginals of {len(margs)} variables ({state}, {seconds:.3g} s)")
    return 0
