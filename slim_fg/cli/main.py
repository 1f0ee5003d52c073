"""The ``slim-fg`` console script: one parser, one subcommand module per stage.

Each module in :data:`SUBCOMMAND_MODULES` exposes ``register(subparsers)``, which adds its
subcommand(s) and sets ``func`` (``argparse.Namespace -> int``) on each parser. Modules import heavy
libraries inside ``func`` only, so ``slim-fg --help`` stays fast.

Exit codes: 0 success, 1 a run that finished but failed its goal (documented per command),
2 usage or input error (message on stderr, no output file left behind).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from slim_fg import __version__
from slim_fg.errors import SlimError

SUBCOMMAND_MODULES: tuple[str, ...] = (
    "slim_fg.cli.kb",
    "slim_fg.cli.fg",
    "slim_fg.cli.scene",
    "slim_fg.cli.search",
    "slim_fg.cli.bench",
    "slim_fg.cli.demo",
    "slim_fg.cli.serve",
)


class _ArgumentParser(argparse.ArgumentParser):
    """argparse parser whose usage errors exit with status 2 (argparse's own convention)."""


def build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog="slim-fg",
        description="Semantic Linking Maps: commonsense-informed active object search.",
    )
    parser.add_argument("--version", action="version", version=f"slim-fg {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress at INFO level")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for module_name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue  # subcommand not built yet
            raise
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``slim-fg`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(list(argv) if argv is not None else None)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args))
    except SlimError as exc:
        print(f"slim-fg {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"slim-fg {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"slim-fg {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
