"""``slim-fg demo``: the whole pipeline once, on the bundled data.

1. the knowledge base: the bundled one, or rebuilt from the bundled corpus with ``--build-kb``;
2. the relation marginals of the paper's 13 entities, printed for the target, and a heatmap;
3. one search in the bundled apartment (IHS-Unknown by default), with the search path (PNG),
   an animation of the beliefs (GIF), the scene picture and the episode as JSON.

Everything goes to ``--out`` (default ``demo_out/``).
"""

from __future__ import annotations

import argparse
from typing import Any

from slim_fg.cli.options import seed


def register(subparsers: Any) -> None:
    """Add ``demo`` to the top-level parser."""
    parser = subparsers.add_parser(
        "demo", help="run the pipeline once on the bundled data",
        description="Run the whole pipeline once on the bundled data: the knowledge base "
        "(bundled, or rebuilt with --build-kb), the relation marginals of the paper's 13 entities "
        "(table and heatmap), a picture of the apartment, and one search with its path, a belief "
        "animation and the episode as JSON, all in --out. If a step fails, the files of the "
        "earlier steps are removed again.",
    )
    parser.add_argument("--out", default="demo_out", help="output folder (default: demo_out)")
    parser.add_argument("--target", default="cup", help="target class (default: cup)")
    parser.add_argument(
        "--method", default="ihs-unknown",
        help="search method: uds, ids-known-static, ids-known-dynamic, ids-unknown, ihs-unknown "
        "(default: ihs-unknown)",
    )
    parser.add_argument("--seed", type=seed, default=0, help="random seed (default: 0)")
    parser.add_argument(
        "--build-kb", action="store_true",
        help="rebuild the KB from the bundled corpus (about a minute) instead of the bundled one",
    )
    parser.add_argument("--no-gif", action="store_true", help="skip the belief animation")
    parser.set_defaults(func=_cmd_demo)


def _cmd_demo(args: argparse.Namespace) -> int:
    from slim_fg.cli.main import EXIT_NOT_FOUND, ExitStatus, main
    from slim_fg.io_utils import check_output_path
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.paths import default_kb_path, default_scene_path
    from slim_fg.search.methods import get_method
    from slim_fg.search.trial import resolve_target

    out = check_output_path(args.out, "--out", directory=True)
    get_method(args.method)  # a bad --method or --target fails before anything is written
    from slim_fg.scene.scene_file import load_scene

    resolve_target(load_scene(default_scene_path()), args.target)
    kb = str(default_kb_path())
    load_knowledge_base(kb)
    outputs = ["marginals.png", "marginals.json", "scene.png", "search.json", "search_path.png"]
    outputs += [] if args.no_gif else ["beliefs.gif"]
    steps: list[tuple[str, list[str]]] = []
    if args.build_kb:
        kb = str(out / "kb.json")
        outputs.append("kb.json")
        steps.append(
            ("building the knowledge base from the bundled corpus", ["kb", "build", "--out", kb])
        )
    steps += [
        (
            f"relation marginals of the paper's 13 entities (rows with {args.target})",
            [
                "kb",
                "marginals",
                kb,
                "--target",
                args.target,
                "--plot",
                str(out / "marginals.png"),
                "--json",
                str(out / "marginals.json"),
            ],
        ),
        (
            "the apartment",
            ["scene", "render", str(default_scene_path()), "--out", str(out / "scene.png")],
        ),
        (
            f"searching for the {args.target} with {args.method}",
            [
                "search",
                "--target",
                args.target,
                "--method",
                args.method,
                "--seed",
                str(args.seed),
                "--kb",
                kb,
                "--oracle",
                "--json",
                str(out / "search.json"),
                "--plot",
                str(out / "search_path.png"),
            ]
            + ([] if args.no_gif else ["--gif", str(out / "beliefs.gif")]),
        ),
    ]
    created = [p for p in [out, *out.parents] if not p.exists()]
    existed = {name for name in outputs if (out / name).exists()}
    try:
        for title, argv in steps:
            print(f"\n== {title}\n$ slim-fg {' '.join(argv)}", flush=True)
            code = main(argv)  # prints its own message on failure
            if code not in (0, EXIT_NOT_FOUND):
                raise ExitStatus(code)
    except BaseException:
        for name in set(outputs) - existed:  # no half-finished demo folder
            (out / name).unlink(missing_ok=True)
        for folder in created:
            try:
                folder.rmdir()
            except OSError:
                pass
        raise
    print(f"\npictures and JSON in {out}/: " + ", ".join(sorted(outputs)))
    return 0
