"""``slim-fg bench``: the paper's Table I benchmark over scenes x targets x methods x trials.

Exit codes: 0 every planned episode is recorded; 1 some episodes raised (they are not recorded;
rerunning the same command retries only them); 2 bad arguments or input files, or an ``--out``
folder that holds episodes of another configuration (nothing is run); 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Mapping, Sequence
from typing import Any

from slim_fg.cli.options import add_relations_option


def register(subparsers: Any) -> None:
    """Add the ``bench`` subcommand."""
    parser = subparsers.add_parser(
        "bench",
        help="run the benchmark sweep and write Table I (tables, figures)",
        description=(
            "Run every (scene, target, method, trial) search episode in parallel, appending each "
            "result to OUT/episodes.jsonl as it finishes (a rerun with the same OUT skips the "
            "finished ones, if OUT/config.json shows the same configuration), then write "
            "OUT/table.md, OUT/table.csv, OUT/paths.png and OUT/metrics.png. Trial k uses "
            "target placement k mod n_placements and a seed derived from --seed, the scene, the "
            "target and k (the same for every method). Every input and OUT are checked before "
            "the first episode. Exit status: 0 all episodes recorded, 1 some failed (rerun to "
            "retry them), 2 bad input or an OUT of another configuration, 130 interrupted."
        ),
    )
    parser.add_argument(
        "--scene",
        dest="scenes",
        nargs="+",
        action="extend",
        metavar="S",
        help="scene file(s) (repeatable; default: the bundled apartment)",
    )
    parser.add_argument(
        "--targets",
        default=None,
        help="comma list of target classes, spaces or underscores (default: each home's own "
        "target classes); a home lacking a class skips that (home, target) pair, counted in "
        "the report",
    )
    parser.add_argument(
        "--methods",
        default="all",
        help="'all' or a comma list of uds, ids-known-static, ids-known-dynamic, ids-unknown, "
        "ihs-unknown (default all)",
    )
    parser.add_argument("--trials", type=int, default=6, help="trials per cell (default 6)")
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="parallel episodes (default: the number of CPUs; 1 runs them in this process)",
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    parser.add_argument(
        "--executor",
        choices=("process", "dask"),
        default="process",
        help="local process pool (default) or a Dask cluster",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="Dask scheduler address (with --executor dask; default: a local cluster)",
    )
    parser.add_argument("--kb", default=None, help="knowledge base for every episode")
    parser.add_argument(
        "--variant",
        default="default",
        help="episode configuration: a comma list of default, noisy, confirmed, belief-0.9-0.1, "
        "context-paper, no-resting, reinvigoration-paper, omega-paper, utility-paper, no-anchors, "
        "hybrid-localised, hybrid-centre, paper "
        "(docs/search.md; default: ours)",
    )
    add_relations_option(parser)
    parser.add_argument(
        "--placements",
        choices=("own", "all"),
        default="own",
        help="which target placements trials cycle through: 'own' (default), the home's own "
        "(scene file origin graph or authored); 'all' also runs the placements that "
        "'slim-fg scene import --add-placements' added (origin: added), in table rows of their "
        "own ('Cup (added)')",
    )
    parser.add_argument(
        "--home-set",
        dest="home_sets",
        action="append",
        default=[],
        metavar="NAME=GLOB",
        help="report the scene files matching GLOB (their path, or file name for a GLOB without "
        "'/') as home set NAME (repeatable; first match wins; default: the folder holding each "
        "scene file)",
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument(
        "--force-new",
        action="store_true",
        help="start afresh in DIR: move a previous sweep's files there to DIR/archive/<time>-<hash>/ "
        "(nothing is deleted) instead of resuming it. Without it a rerun resumes, and one with "
        "another configuration (seed, KB, variant, scene files, slim-fg version) is refused",
    )
    # For tests and dry runs: the episode / placements functions as "module:function".
    parser.add_argument("--episode-fn", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--placements-fn", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--targets-fn", default=None, help=argparse.SUPPRESS)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Handle ``slim-fg bench``."""
    from slim_fg.benchmark.config import BenchmarkConfig, parse_methods, parse_targets, scene_label
    from slim_fg.benchmark.harness import load_callable, run_benchmark
    from slim_fg.benchmark.homesets import home_set_of, parse_home_set
    from slim_fg.benchmark.plan import scene_placements, scene_target_classes
    from slim_fg.benchmark.store import CONFIG_FILE, EPISODES_FILE
    from slim_fg.paths import default_scene_path
    from slim_fg.scene.catalog import resolve_scene
    from slim_fg.search.variants import parse_variant, with_relations

    # a path stays as given (sweep folders store it); a name becomes its bundled file
    scenes = tuple(str(resolve_scene(s)) for s in args.scenes) if args.scenes else (
        str(default_scene_path()),
    )
    config = BenchmarkConfig(
        scenes=scenes,
        targets=parse_targets(args.targets) if args.targets is not None else None,
        methods=parse_methods(args.methods),
        trials=args.trials,
        seed=args.seed,
        jobs=args.jobs if args.jobs is not None else (os.cpu_count() or 1),
        executor=args.executor,
        scheduler=args.scheduler,
        kb_path=args.kb,
        variant=with_relations(",".join(parse_variant(args.variant)), args.relations),
        placements=args.placements,
    )
    episode_fn = load_callable(args.episode_fn) if args.episode_fn else None
    placements = load_callable(args.placements_fn) if args.placements_fn else scene_placements
    targets = load_callable(args.targets_fn) if args.targets_fn else scene_target_classes
    rules = [parse_home_set(text) for text in args.home_sets]
    home_sets = {scene_label(path): home_set_of(path, rules) for path in scenes}
    result = run_benchmark(
        config,
        args.out,
        episode_fn=episode_fn,
        n_placements=placements,
        force_new=args.force_new,
        targets_fn=targets,
        home_sets=home_sets,
    )
    if result.archived is not None:
        print(f"moved the previous sweep to {result.archived}")
    if result.extended:
        print(f"extended the sweep in {result.out_dir}: {'; '.join(result.extended)}")
    if result.skipped:
        pairs = ", ".join(f"{scene}: {target}" for scene, target in result.skipped[:5])
        more = f", and {len(result.skipped) - 5} more" if len(result.skipped) > 5 else ""
        print(
            f"skipped {len(result.skipped)} (home, target) pair(s) whose home lacks the class, "
            "or any target object "
            f"({pairs}{more})"
        )
    print(
        f"{len(result.records)} of {result.n_planned} episodes recorded "
        f"({result.n_run} run now, {result.n_skipped} already done) in {result.wall_time_s:.1f} s"
    )
    speed = planning_summary(result.records)
    if speed:
        print(speed)
    if result.n_run:
        print(f"appended {result.n_run} record(s) to {result.out_dir / EPISODES_FILE}")
    print(f"wrote {result.out_dir / CONFIG_FILE}")
    for path in result.outputs:
        print(f"wrote {path}")
    if result.failed:
        for key, message in result.failed.items():
            print(f"slim-fg bench: episode {key} failed: {message}", file=sys.stderr)
        print(
            f"slim-fg bench: {len(result.failed)} episode(s) failed; rerun the same command to "
            "retry them",
            file=sys.stderr,
        )
        return 1
    return 0


def planning_summary(records: Sequence[Mapping[str, Any]]) -> str | None:
    """One line: the median planning step [ms] over all records, then per scene; None without
    step times (records of an older release)."""
    from slim_fg.benchmark.metrics import planning_median_ms

    overall = planning_median_ms(records)
    if overall is None:
        return None
    scenes = sorted({str(r.get("scene")) for r in records})
    per_scene = []
    for scene in scenes:
        median = planning_median_ms([r for r in records if str(r.get("scene")) == scene])
        if median is not None:
            per_scene.append(f"{scene} {median.mean:.0f} ms")
    detail = f" ({', '.join(per_scene)})" if len(per_scene) > 1 else ""
    steps = "step" if overall.n == 1 else "steps"
    return f"planning step median {overall.mean:.0f} ms over {overall.n} {steps}{detail}"
