"""``slim-fg scene``: import, render and check scene files.

Subcommands::

    slim-fg scene import GRAPH.json --format virtualhome --out SCENE.yaml [--targets a,b] [--seed S]
                         [--add-placements N] [--keep-undetectable]
    slim-fg scene import MAP.yaml --format occupancy --out SCENE.yaml
    slim-fg scene render SCENE.yaml --out scene.png [--map MAP.yaml] [--placement TARGET=K ...]
    slim-fg scene check SCENE.yaml
    slim-fg scene list

SCENE is a file or a bundled scene's name (``apartment``, ``virtualhome/TestScene1``: ``scene
list``).

Exit status 0 on success, 2 on bad input (message on stderr, no output file written). ``check``
also exits 2, with one line per placement, when a target placement not marked
``searchable: false`` cannot be detected from any free pose reachable from the start
(:func:`slim_fg.sim.sanity.placement_detectability`). ``import`` prints one line on stderr per
target placement it drops (or, with ``--keep-undetectable``, keeps marked unsearchable), per
target class it leaves out, per placement it adds (``--add-placements``) and per change to the
graph's geometry (a corner counter split into its arms).
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from typing import Any

from slim_fg.cli.options import bounded_int, seed
from slim_fg.errors import SceneError

#: ``scene render --dpi`` range: below 10 nothing is legible, above 1200 a 10 m scene is a
#: gigapixel image.
DPI_RANGE = (10, 1200)


def register(subparsers: Any) -> None:
    """Add ``scene`` and its subcommands to the top-level parser."""
    parser = subparsers.add_parser(
        "scene", help="import, render and check scene files (maps/*.yaml)",
        description="Scene files (schema: maps/README.md): 'check' validates one and prints a "
        "summary, 'render' draws it, 'import' converts a VirtualHome graph or a ROS map.",
    )
    sub = parser.add_subparsers(dest="scene_command", metavar="SUBCOMMAND")
    sub.required = True

    p_import = sub.add_parser(
        "import", help="convert a VirtualHome graph or a ROS map into a scene file",
        description="Convert a VirtualHome environment graph (*_graph.json: rooms, furniture, "
        "target placements) or a ROS map_server map (.yaml + image: walls only) into a scene "
        "file. Dropped target placements are listed on stderr, one line each.",
    )
    p_import.add_argument(
        "source", help="VirtualHome *_graph.json, a ROS map_server .yaml, or ProcTHOR houses "
        "(.json, .jsonl, .jsonl.gz)"
    )
    p_import.add_argument(
        "--format", choices=("virtualhome", "occupancy", "procthor"), default="virtualhome",
        help="what SOURCE is: a VirtualHome graph (default), a ROS occupancy map (its walls "
        "become obstacles; add rooms and objects to the written YAML), or ProcTHOR houses",
    )
    p_import.add_argument("--out", default=None, help="scene .yaml to write (not with --all)")
    p_import.add_argument(
        "--index", type=bounded_int(0, None), default=None, metavar="K",
        help="procthor: import house K (0-based) of a .jsonl(.gz) file of houses",
    )
    p_import.add_argument(
        "--all", action="store_true",
        help="procthor: import every house of the file to OUT_DIR/<stem>-<K>.yaml and print "
        "one summary line (skipped houses below it, with their reasons)",
    )
    p_import.add_argument("--out-dir", default=None, help="procthor --all: folder to write into")
    p_import.add_argument(
        "--jobs", type=bounded_int(1, 64), default=1,
        help="procthor --all: houses imported in parallel processes (default: 1)",
    )
    p_import.add_argument(
        "--targets",
        default=None,
        help="comma-separated target classes (default: coffee machine, laptop, cup)",
    )
    p_import.add_argument(
        "--seed", type=seed, default=0,
        help="seed for the start pose and added placements (default: 0)"
    )
    p_import.add_argument("--name", default=None, help="scene name (default: from the file name)")
    p_import.add_argument(
        "--add-placements",
        type=bounded_int(0, 20),
        default=0,
        metavar="N",
        help="also put each target on up to N typical supports that the graph does not give "
        "(marked 'origin: added' and printed; the benchmark and 'kb eval' leave them out unless "
        "asked); default 0: the graph's own instances only, and a target class without one "
        "is left out",
    )
    p_import.add_argument(
        "--keep-undetectable",
        action="store_true",
        help="keep target placements no reachable pose can detect, marked 'searchable: false' "
        "(the benchmark skips them); default: drop them",
    )
    p_import.set_defaults(func=_cmd_import)

    p_render = sub.add_parser(
        "render", help="draw a top-down picture of a scene (PNG)",
        description="Draw a scene from above: walls, rooms, landmarks and the target placements "
        "(ids and room names as labels that do not overlap), optionally over a ROS map.",
    )
    p_render.add_argument("scene", help="scene .yaml")
    p_render.add_argument(
        "--out", required=True, help="picture to write (format by suffix: .png, .jpg, .pdf, .svg)"
    )
    p_render.add_argument("--map", default=None, help="ROS map .yaml to draw underneath")
    p_render.add_argument(
        "--dpi", type=bounded_int(*DPI_RANGE), default=120,
        help=f"resolution of the PNG, {DPI_RANGE[0]}..{DPI_RANGE[1]} dots per inch "
        "(default: 120; the picture is about 1 inch per metre)",
    )
    p_render.add_argument("--no-labels", action="store_true", help="leave out ids and room names")
    p_render.add_argument(
        "--placement",
        action="append",
        default=[],
        metavar="TARGET=K",
        help="show target TARGET at placement K (repeatable)",
    )
    p_render.set_defaults(func=_cmd_render)

    p_check = sub.add_parser(
        "check", help="validate a scene file and print a summary",
        description="Validate a scene file (schema, geometry, unique ids, supports, sizes) and "
        "check that every searchable target placement can be detected from a reachable pose; "
        "print a summary. A scene that passes can be searched.",
    )
    p_check.add_argument("scene", help="scene .yaml")
    p_check.set_defaults(func=_cmd_check)

    p_list = sub.add_parser(
        "list", help="list the bundled scenes (names every --scene accepts)",
        description="List the scenes bundled under maps/ by name, with their files: every "
        "command's --scene (and 'scene check' / 'scene render') takes a name or a path.",
        epilog="example: slim-fg scene list; slim-fg search --scene virtualhome/TestScene1",
    )
    p_list.set_defaults(func=_cmd_list)


def _cmd_list(args: argparse.Namespace) -> int:
    from slim_fg.scene.catalog import bundled_scenes

    scenes = bundled_scenes()
    width = max(len(n) for n in scenes) if scenes else 0
    print("\n".join(f"{name:<{width}}  {path}" for name, path in scenes.items()))
    return 0


def _cmd_import(args: argparse.Namespace) -> int:
    from slim_fg.io_utils import check_input_file, check_output_path
    from slim_fg.scene.scene_file import save_scene

    check_input_file(args.source)
    if args.format == "procthor":
        return _import_procthor(args)
    if args.out is None:
        raise SceneError("--out: required (the scene .yaml to write)")
    if args.all or args.index is not None or args.out_dir is not None:
        raise SceneError("--index, --all and --out-dir are for --format procthor")
    check_output_path(args.out, "--out")

    targets = None
    if args.targets:
        targets = [t.strip() for t in args.targets.split(",") if t.strip()]
    flags = ""
    dropped: list[str] = []
    if args.format == "virtualhome":
        from slim_fg.scene.virtualhome import import_virtualhome
        from slim_fg.sim.sanity import placement_reasons

        result = import_virtualhome(
            args.source,
            targets=targets,
            seed=args.seed,
            name=args.name,
            placement_test=placement_reasons,
            keep_undetectable=args.keep_undetectable,
            add_placements=args.add_placements,
        )
        scene = result.scene
        dropped = (
            list(result.notes)
            + [d.describe() for d in result.dropped]
            + list(result.dropped_targets)
            + [a.describe() for a in result.added]
        )
        if args.add_placements:
            flags += f" --add-placements {args.add_placements}"
        if args.keep_undetectable:
            flags += " --keep-undetectable"
    else:
        from slim_fg.scene.occupancy import scene_from_occupancy_map

        if targets:
            raise SceneError(
                "--targets needs objects; an occupancy map has none (add them to the YAML)"
            )
        scene = scene_from_occupancy_map(args.source, name=args.name)
    header = (
        f"Imported by `slim-fg scene import {args.source} --format {args.format} --seed {args.seed}"
        f"{flags}`.\n"
        "Schema: maps/README.md. Units: metres, radians; z up; position = bottom centre."
    )
    save_scene(scene, args.out, header=header)
    for line in dropped:  # after the write: a failed write stays a one-line error
        print(line, file=sys.stderr)
    summary = _summary_line(scene)
    if args.format == "virtualhome":
        origins = Counter(p.origin for t in scene.targets() for p in t.placements)
        summary += f" ({origins['graph']} placements from the graph, {origins['added']} added)"
    print(f"wrote {args.out}: {summary}")
    return 0


def _import_procthor(args: argparse.Namespace) -> int:
    """``scene import --format procthor``: one house (.json, or --index K) or --all."""
    from slim_fg.io_utils import check_output_path
    from slim_fg.scene.procthor_batch import import_house_file, summary_lines
    from slim_fg.sim.sanity import placement_reasons as test  # the ray-cast detector's

    targets = [t.strip() for t in args.targets.split(",") if t.strip()] if args.targets else None
    if args.add_placements or args.keep_undetectable or args.name:
        raise SceneError(
            "--add-placements, --keep-undetectable and --name are not for --format procthor "
            "(a house's own objects only; names are <stem>-<K>)"
        )
    if args.all:
        if args.out_dir is None or args.out is not None or args.index is not None:
            raise SceneError("--all needs --out-dir DIR (and neither --out nor --index)")
        check_output_path(args.out_dir, "--out-dir", directory=True)
        outcomes = import_house_file(
            args.source, out_dir=args.out_dir, jobs=args.jobs, targets=targets, placement_test=test
        )
        lines = summary_lines(outcomes, args.out_dir)
        print(lines[0])
        for line in lines[1:]:
            print(line, file=sys.stderr)
        return 0
    if args.out is None or args.out_dir is not None:
        raise SceneError("--format procthor: give --out FILE (one house) or --all --out-dir DIR")
    check_output_path(args.out, "--out")
    multi = not args.source.lower().endswith((".json", ".json.gz"))
    if multi and args.index is None:
        raise SceneError(f"{args.source}: a file of houses: give --index K or --all --out-dir DIR")
    (outcome,) = import_house_file(
        args.source, out=args.out, index=args.index or 0, targets=targets, placement_test=test
    )
    if outcome.error is not None:
        raise SceneError(outcome.error)
    for line in outcome.dropped:
        print(line, file=sys.stderr)
    print(f"wrote {args.out}: {outcome.summary} ({outcome.n_placements} placements)")
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    from slim_fg.figures import figure_format
    from slim_fg.io_utils import check_input_file, check_output_path
    from slim_fg.scene.catalog import resolve_scene
    from slim_fg.scene.render import render_scene
    from slim_fg.scene.scene_file import load_scene

    check_output_path(args.out, "--out")
    figure_format(args.out, "--out")  # .jpg writes JPEG; a suffix with no writer: exit 2 now
    scene = load_scene(resolve_scene(args.scene))
    if args.map is not None:
        from slim_fg.scene.occupancy import read_occupancy_map

        check_input_file(args.map, "--map")
        read_occupancy_map(args.map)  # a bad map fails before any drawing
    if args.placement:
        chosen = {}
        for item in args.placement:
            target, sep, index = item.partition("=")
            if not sep or not index.strip().isdigit():
                raise SceneError(f"--placement: expected TARGET=K, got {item!r}")
            chosen[target.strip()] = int(index)
        try:
            scene = scene.with_placements(chosen)
        except (KeyError, ValueError) as exc:
            raise SceneError(f"--placement: {exc}") from None
    render_scene(
        scene, args.out, dpi=args.dpi, show_labels=not args.no_labels, background_map=args.map
    )
    print(f"wrote {args.out}")
    return 0


def _summary_line(scene: Any) -> str:
    return (
        f"{len(scene.rooms)} rooms, {len(scene.obstacles)} obstacles, "
        f"{len(scene.landmarks())} landmarks, {len(scene.targets())} targets"
    )


def _cmd_check(args: argparse.Namespace) -> int:
    from slim_fg.scene.catalog import resolve_scene
    from slim_fg.scene.scene_file import load_scene
    from slim_fg.sim.sanity import placement_detectability

    scene = load_scene(resolve_scene(args.scene))
    detectability = {(d.target_id, d.placement_index): d for d in placement_detectability(scene)}
    bad = [
        d
        for t in scene.targets()
        for k, p in enumerate(t.placements)
        if p.searchable and not (d := detectability[(t.id, k)]).ok
    ]
    if bad:
        for d in bad:
            print(
                f"slim-fg scene: error: {args.scene}: {d.describe()}; mark it "
                "'searchable: false' or move it",
                file=sys.stderr,
            )
        return 2
    lo, hi = scene.bounds_min, scene.bounds_max
    lines = [
        f"{args.scene}: OK  ({scene.name})",
        f"bounds: [{lo[0]:.2f}, {lo[1]:.2f}, {lo[2]:.2f}] .. [{hi[0]:.2f}, {hi[1]:.2f}, {hi[2]:.2f}] m "
        f"({hi[0] - lo[0]:.2f} x {hi[1] - lo[1]:.2f} m)",
        f"start pose: x={scene.start_pose[0]:.3f} y={scene.start_pose[1]:.3f} yaw={scene.start_pose[2]:.3f}",
        f"rooms ({len(scene.rooms)}): "
        + ", ".join(f"{r.id} [{r.class_name}, {r.area_m2:.1f} m2]" for r in scene.rooms),
    ]
    kinds = Counter(o.kind for o in scene.obstacles)
    lines.append(
        f"obstacles ({len(scene.obstacles)}): "
        + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))
    )
    classes = Counter(o.class_name for o in scene.landmarks())
    lines.append(
        f"landmarks ({len(scene.landmarks())}): "
        + ", ".join(f"{k} {v}" for k, v in sorted(classes.items()))
    )
    lines.append(f"targets ({len(scene.targets())}):")
    for target in scene.targets():
        lines.append(f"  {target.id} [{target.class_name}]: {len(target.placements)} placements")
        for k, p in enumerate(target.placements):
            room = scene.room_at(p.center[None, :])[0]
            room_id = scene.rooms[room].id if room >= 0 else "-"
            bottom = p.center[2] - target.box.size[2] / 2
            d = detectability[(target.id, k)]
            seen = f"path {d.best_path_m:.2f} m" if d.ok else f"not detectable: {d.reason}"
            mark = ("" if p.searchable else ", searchable: false") + (
                ", origin: added" if p.added else ""
            )
            lines.append(
                f"    {k}: position ({p.center[0]:.3f}, {p.center[1]:.3f}, {bottom:.3f}) "
                f"on {p.support or '-'} in {room_id} ({seen}{mark})"
            )
    print("\n".join(lines))
    return 0
