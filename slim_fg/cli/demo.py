"""``slim-fg demo``: the whole pipeline once, on the bundled data.

1. the knowledge base: the bundled one, or rebuilt from the bundled corpus with ``--build-kb``;
2. the relation marginals of the paper's 13 entities, printed for the target, and a heatmap;
3. one search in the bundled apartment (IHS-Unknown by default), with the search path (PNG),
   an animation of the beliefs (GIF), the scene picture and the episode as JSON.

Everything goes to ``--out`` (default ``demo_out/``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add ``demo`` to the top-level parser."""
    parser = subparsers.add_parser("demo", help="run the pipeline once on the bundled data")
    parser.add_argument("--out", default="demo_out", help="output folder (default: demo_out)")
    parser.add_argument("--target", default="cup", help="target class (default: cup)")
    parser.add_argument(
        "--method", default="ihs-unknown", help="search method (default: ihs-unknown)"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    parser.add_argument(
        "--build-kb", action="store_true", help="rebuild the KB from the bundled corpus"
    )
    parser.add_argument("--no-gif", action="store_true", help="skip the belief animation")
    parser.set_defaults(func=_cmd_demo)


def _cmd_demo(args: argparse.Namespace) -> int:
    from slim_fg.cli.main import main
    from slim_fg.paths import default_kb_path, default_scene_path

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kb = str(default_kb_path())
    steps: list[tuple[str, list[str]]] = []
    if args.build_kb:
        kb = str(out / "kb.json")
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
    status = 0
    for title, argv in steps:
        print(f"\n== {title}\n$ slim-fg {' '.join(argv)}", flush=True)
        code = main(argv)
        if code == 2:
            return 2
        status = max(status, code)
    print(f"\npictures and JSON in {out}/: " + ", ".join(sorted(p.name for p in out.iterdir())))
    return 0 if status in (0, 1) else status
