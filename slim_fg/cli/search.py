"""``slim-fg search``: run one simulated object search and report it.

::

    slim-fg search [--scene SCENE] [--target CLASS] [--method M] [--seed S] [--kb KB]
                   [--placement K] [--json OUT] [--plot OUT.png] [--gif OUT.gif]

SCENE is a file or a bundled scene's name (:func:`slim_fg.scene.catalog.resolve_scene`). Each
file written is named on stdout (``wrote PATH (...)``). Defaults: the bundled apartment, the cup, ``ihs-unknown``, seed 0, placement 0. Exit status 0
when the target is found, 1 when the search ends without it, 2 on bad input (checked before the
episode: the scene, the KB, every option value and every output path).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from slim_fg.cli.options import add_relations_option, bounded_float, bounded_int, seed


def register(subparsers: Any) -> None:
    """Add ``search`` to the top-level parser."""
    from slim_fg.search.methods import METHOD_NAMES

    parser = subparsers.add_parser(
        "search",
        help="run one simulated object search (SLiM) and report views, time and path",
        description="Run one simulated search episode: belief update, GMMs, view poses, utility, "
        "navigate, observe, until the target is found, its belief converges, or time runs out.",
    )
    parser.add_argument(
        "--scene", default=None,
        help="a scene file or a bundled scene's name (slim-fg scene list: apartment, "
        "kitchen_living, virtualhome/TestScene1, ...; default: apartment)",
    )
    parser.add_argument(
        "--target", default="cup", help="target class, spaces or underscores (default: cup)"
    )
    parser.add_argument(
        "--method",
        default="ihs-unknown",
        help=f"one of {', '.join(METHOD_NAMES)} (default: ihs-unknown)",
    )
    parser.add_argument("--seed", type=seed, default=0,
                        help="random seed, 0 .. 2**63-1 (default: 0)")
    parser.add_argument(
        "--kb", default=None, help="knowledge base .json (default: the bundled one)"
    )
    parser.add_argument(
        "--placement", type=bounded_int(0), default=0,
        help="target placement index, >= 0 (default: 0)"
    )
    parser.add_argument(
        "--max-time", type=bounded_float(0.0, 1e6, low_open=True), default=300.0,
        help="time limit [s], > 0 (default: 300)"
    )
    parser.add_argument(
        "--json", dest="json_out", default=None, help="write the episode as JSON here"
    )
    parser.add_argument(
        "--plot", default=None,
        help="write the search path on the map (format by suffix: .png, .jpg, .pdf, .svg)",
    )
    parser.add_argument("--gif", default=None, help="write an animation of the beliefs (.gif)")
    parser.add_argument(
        "--gif-landmarks", choices=("faded", "off", "full"), default="faded",
        help="the landmarks' particles in the --gif: faded (default), off, or full strength",
    )
    parser.add_argument("--oracle", action="store_true", help="also compute the oracle path length")
    parser.add_argument(
        "--variant",
        default="default",
        help="episode configuration, a comma list as for 'slim-fg bench --variant' (e.g. paper, "
        "noisy; default: ours)",
    )
    add_relations_option(parser)
    parser.set_defaults(func=_cmd_search)


def _cmd_search(args: argparse.Namespace) -> int:
    from slim_fg.errors import SlimError
    from slim_fg.figures import check_gif_path, figure_format
    from slim_fg.io_utils import atomic_write, check_output_path, finite_or_null
    from slim_fg.paths import default_scene_path
    from slim_fg.search.episode import (
        EpisodeConfig,
        instance_marginals,
        load_world,
        resolve_target,
        run_search,
    )
    from slim_fg.search.methods import get_method
    from slim_fg.search.variants import episode_config, with_relations

    for option, path in (("--json", args.json_out), ("--plot", args.plot), ("--gif", args.gif)):
        if path is not None:
            check_output_path(path, option)
    if args.plot is not None:
        figure_format(args.plot, "--plot")
    if args.gif is not None:
        check_gif_path(args.gif, "--gif")
    method = get_method(args.method)
    scene_path = args.scene if args.scene is not None else str(default_scene_path())
    config = episode_config(
        with_relations(args.variant, args.relations),
        EpisodeConfig(max_time_s=args.max_time, record_beliefs=args.gif is not None),
    )
    if args.kb is not None:  # also for methods without context: a bad --kb is an error
        from slim_fg.knowledge_base import load_knowledge_base

        load_knowledge_base(args.kb)
    scene, world = load_world(scene_path, config.world)
    target = resolve_target(scene, args.target)
    if args.placement >= len(target.placements):
        raise SlimError(
            f"--placement {args.placement}: {target.class_name!r} has {len(target.placements)} "
            f"placement(s) in {scene_path} (0..{len(target.placements) - 1})"
        )
    marginals = (
        instance_marginals(scene, target, args.kb, relation_model=config.relation_model)
        if method.use_context else None
    )
    log = run_search(
        scene,
        world,
        target.class_name,
        method,
        marginals,
        seed=args.seed,
        placement=args.placement,
        config=config,
        oracle=args.oracle,
    )
    outcome = "FOUND" if log.success else f"NOT FOUND ({log.termination})"
    print(
        f"{scene.name}: {log.target} with {method.label} (seed {log.seed}, placement {log.placement}): "
        f"{outcome}\n  views: {log.views}\n  search time: {log.search_time_s:.1f} s\n"
        f"  path length: {log.path_length_m:.2f} m"
        + (
            "\n  start: ({:.2f} m, {:.2f} m, {:.2f} rad), drawn from the seed".format(*log.start_pose)
            if config.start == "random"
            else ""
        )
        + (
            f"\n  oracle path length: {log.oracle_path_length_m:.2f} m"
            if log.oracle_path_length_m is not None
            else ""
        )
    )
    wrote: list[str] = []
    if args.json_out:
        data = {"scene": scene_path, **{k: v for k, v in log.to_json().items() if k != "scene"}}
        data["scene_name"] = scene.name
        with atomic_write(args.json_out) as handle:
            json.dump(finite_or_null(data), handle, indent=1, allow_nan=False)  # inf: null
            handle.write("\n")
        wrote.append(f"wrote {args.json_out} (the episode as JSON)")
    if args.plot:
        from slim_fg.search.plots import plot_search

        plot_search(scene, log, args.plot)
        wrote.append(f"wrote {args.plot} (the path and view poses on the map)")
    if args.gif:
        from slim_fg.search.plots import animate_search

        animate_search(scene, log, args.gif, landmarks=args.gif_landmarks)
        wrote.append(f"wrote {args.gif} (the beliefs, one frame per observation)")
    if wrote:  # after every file is in place: a failed write prints no "wrote"
        print("\n".join(wrote))
    sys.stdout.flush()
    return 0 if log.success else 1
