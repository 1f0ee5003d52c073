"""The ``slim-fg`` console script: one parser, one subcommand module per stage.

Each module in :data:`SUBCOMMAND_MODULES` exposes ``register(subparsers)``, which adds its
subcommand(s) and sets ``func`` (``argparse.Namespace -> int``) on each parser. Modules import heavy
libraries inside ``func`` only, so ``slim-fg --help`` stays fast.

The exit-code contract (:data:`EXIT_CODES`, shown in ``slim-fg --help``; each subcommand's help
ends with an example and a one-line summary) is kept here, in one place:
:func:`main` turns every exception into one line on stderr and its status. Bad input of any kind
(a :class:`~slim_fg.errors.SlimError`, an ``OSError`` on a path the user named, an undecodable or
truncated file) is 2; anything else is an internal error, 3, with the traceback only under ``-v``.
A closed stdout (``slim-fg kb show | head -1``) ends quietly.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import signal
import sys
import traceback
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, nullcontext
from typing import Any, NoReturn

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

#: Exit statuses of every subcommand.
EXIT_OK = 0
EXIT_NOT_FOUND = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141

#: The contract, as printed at the end of every ``--help``.
EXIT_CODES = """\
exit status:
  0    done (search: the target was found)
  1    search ended without the target (bench: some episodes failed, rerun to retry them)
  2    bad input or usage: a file you named cannot be read or written, an invalid value;
       one line on stderr, no output file left behind
  3    internal error: one line asking for a report (the traceback with slim-fg -v)
  130  interrupted (Ctrl-C or kill); no half-written output file
  141  stdout was closed early (e.g. piped into head); nothing on stderr"""

#: What a subcommand's ``--help`` ends with instead of the whole table (``slim-fg --help``).
EXIT_CODES_SHORT = (
    "exit status: 0 done, 1 search not found / bench episodes failed, 2 bad input, "
    "3 internal error, 130 interrupted, 141 stdout closed (slim-fg --help explains them)"
)

#: One or two example lines per command, shown at the end of its ``--help``.
EXAMPLES: dict[str, tuple[str, ...]] = {
    "kb": ("slim-fg kb show --pair cup table", "slim-fg kb build --out out/my_kb.json"),
    "kb build": ("slim-fg kb build --out out/my_kb.json",
                 "slim-fg kb build --sources captions --out out/captions.json"),
    "kb show": ("slim-fg kb show --pair mug table --json",),
    "kb eval": ("slim-fg kb eval --scene maps/apartment.yaml --json out/eval.json",),
    "kb marginals": ("slim-fg kb marginals --target cup --plot out/marginals.png",
                     "slim-fg kb marginals --target cup --explain desk"),
    "fg": ("slim-fg fg solve graph.fg --method bp --out out/marginals.json",),
    "fg solve": ("slim-fg fg solve graph.fg --method bp --out out/marginals.json",),
    "scene": ("slim-fg scene list", "slim-fg scene check apartment"),
    "scene import": (
        "slim-fg scene import maps/ros/sample_map.yaml --format occupancy --out out/my_map.yaml",
    ),
    "scene render": ("slim-fg scene render apartment --out out/apartment.png",),
    "scene check": ("slim-fg scene check virtualhome/TestScene1",),
    "scene list": ("slim-fg scene list",),
    "search": (
        "slim-fg search --scene apartment --target cup --seed 1 --plot out/path.png "
        "--gif out/beliefs.gif",
    ),
    "bench": ("slim-fg bench --trials 6 --jobs 2 --out out/runs/apartment",),
    "demo": ("slim-fg demo --out demo_out",),
    "serve": ("slim-fg serve --simulate apartment",),
}

REPORT_TO = "the slim-fg issue tracker"

#: Commands whose output files are all-or-nothing (:func:`slim_fg.io_utils.all_or_nothing`).
#: ``bench`` is not: it appends each finished episode at once, so that a sweep can resume.
#: ``demo`` runs other commands and removes their files itself if a later step fails.
ALL_OR_NOTHING: frozenset[str] = frozenset({"kb", "fg", "scene", "search"})


class ExitStatus(Exception):
    """Raised by a command that has already printed its message: end with ``status``.

    Unlike returning the status, raising it rolls back the command's output files.
    """

    def __init__(self, status: int) -> None:
        super().__init__(status)
        self.status = status


class _ArgumentParser(argparse.ArgumentParser):
    """argparse parser whose usage errors exit with status 2 (argparse's own convention)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        """One line on stderr (not the usage block), exit status 2."""
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {_one_line(message)} "
                                  f"(see {self.prog} --help)\n")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Paragraphs wrap; text with line breaks (the exit-code epilog) keeps them."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        paragraphs = []
        for paragraph in text.strip("\n").split("\n\n"):
            if "\n" in paragraph:  # a table or an example: lines kept
                paragraphs.append("\n".join(indent + line for line in paragraph.splitlines()))
            else:
                paragraphs.append(super()._fill_text(paragraph, width, indent))
        return "\n\n".join(paragraphs)

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if "default" in text or action.default in (None, False, argparse.SUPPRESS, []):
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog="slim-fg",
        description="Semantic Linking Maps: commonsense-informed active object search.",
        epilog=EXIT_CODES,
    )
    parser.add_argument("--version", action="version", version=f"slim-fg {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="store_true",
        help="log progress at INFO level; print the traceback of an internal error",
    )
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=_ArgumentParser
    )
    subparsers.required = True
    for module_name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue  # subcommand not built yet
            raise
        module.register(subparsers)
    _add_examples(parser)
    return parser


def _add_examples(parser: argparse.ArgumentParser, name: str = "") -> None:
    """End each subcommand's ``--help`` with its example (:data:`EXAMPLES`) and the one-line
    exit status; the whole table stays in ``slim-fg --help``. A command's own epilog (``serve``
    says how a service exits) is kept after the example."""
    for action in parser._actions:
        if not isinstance(action, argparse._SubParsersAction):
            continue
        for sub_name, sub in action.choices.items():
            full = f"{name} {sub_name}".strip()
            lines = [f"  {line}" for line in EXAMPLES.get(full, ())]
            parts = ["example:\n" + "\n".join(lines)] if lines else []
            own = sub.epilog or ""
            if own and not own.startswith("example"):
                parts.append(own)
            if "exit status" not in own:
                parts.append(EXIT_CODES_SHORT)
            sub.epilog = "\n\n".join(parts) + "\n"
            _add_examples(sub, full)


def _command_name(args: argparse.Namespace) -> str:
    """``kb build``, ``scene check``, ... for messages."""
    parts = [str(args.command)]
    for key in ("kb_command", "fg_command", "scene_command"):
        value = getattr(args, key, None)
        if value:
            parts.append(str(value))
    return " ".join(parts)


def _oserror_message(exc: OSError) -> str:
    what = exc.strerror or str(exc)
    if exc.filename is not None and exc.filename2 is not None:
        return f"{exc.filename} -> {exc.filename2}: {what}"
    if exc.filename is not None:
        return f"{exc.filename}: {what}"
    return what


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _quiet_stdout() -> None:
    """After a broken pipe: point stdout at devnull so the interpreter's final flush is silent.

    The recipe of the Python docs (signal module, "Note on SIGPIPE").
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # captured stdout (tests): nothing to redirect
        pass


@contextmanager
def _warnings_one_line(prefix: str) -> Iterator[None]:
    """Warnings print as one line ``slim-fg CMD: warning: ...`` (no source line)."""

    def show(message: Any, category: Any, filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        stream = file if file is not None else sys.stderr
        try:
            stream.write(f"{prefix}: warning: {_one_line(str(message))}\n")
        except (OSError, ValueError):
            pass

    saved = warnings.showwarning
    warnings.showwarning = show
    try:
        yield
    finally:
        warnings.showwarning = saved


_MAIN_PID: list[int] = []


#: When the interrupt being handled came (time.monotonic() [s]); later ones wait for its clean-up.
_INTERRUPTED: list[float] = []
#: Seconds a second interrupt is ignored after the first (a stuck clean-up can still be
#: interrupted after this).
GRACE_S = 3.0
#: Seconds after a swallowed interrupt (:func:`_reraise_swallowed`) before it is sent again.
RESEND_DELAY_S = 0.05


def _raise_interrupt(signum: int, frame: Any) -> None:
    """Ctrl-C or SIGTERM in the CLI process: unwind (KeyboardInterrupt) once; a second signal
    within :data:`GRACE_S` of the first is ignored, so the clean-up of half-written files
    finishes and one line is printed. In a forked worker: die as by default."""
    if _MAIN_PID and os.getpid() != _MAIN_PID[0]:
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    import time

    now = time.monotonic()
    if _INTERRUPTED and now - _INTERRUPTED[0] < GRACE_S:
        return
    _INTERRUPTED[:] = [now]
    raise KeyboardInterrupt


def _reraise_swallowed(previous: Any) -> Any:
    """A ``sys.unraisablehook`` for interrupts Python cannot propagate.

    An interrupt that lands in a finaliser or a callback (matplotlib's figure and font
    clean-up run in ``__del__``) would print ``Exception ignored in ...`` with a traceback and
    be lost, the command running on. Instead nothing is printed and the signal is sent again
    to the main thread a moment later, where it unwinds the command as usual.
    """
    import threading

    main_thread = threading.main_thread().ident

    def hook(unraisable: Any) -> None:
        if unraisable.exc_type is None or not issubclass(unraisable.exc_type, KeyboardInterrupt):
            previous(unraisable)
            return
        _INTERRUPTED.clear()
        if main_thread is not None:
            timer = threading.Timer(RESEND_DELAY_S, signal.pthread_kill, (main_thread, signal.SIGINT))
            timer.daemon = True
            timer.start()

    return hook


def _install_signal_handlers() -> None:
    """Ctrl-C and ``kill PID`` unwind the CLI process (temporary files removed), exit 130."""
    _MAIN_PID[:] = [os.getpid()]
    _INTERRUPTED.clear()
    signal.signal(signal.SIGINT, _raise_interrupt)
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, _raise_interrupt)
    if hasattr(signal, "pthread_kill"):
        sys.unraisablehook = _reraise_swallowed(sys.unraisablehook)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``slim-fg`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    if argv is None:  # the console script: the signals are ours from the start
        _install_signal_handlers()
    try:
        status = _main(argv)
    except KeyboardInterrupt:  # while the parser was built, before a command ran
        _error("slim-fg", "interrupted", kind="")
        status = EXIT_INTERRUPTED
    if argv is None:  # done: an interrupt while the interpreter shuts down changes nothing
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if hasattr(signal, "SIGTERM"):
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
    return status


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except SystemExit as exc:  # --help, --version (0) or a usage error (2, message printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    prefix = f"slim-fg {_command_name(args)}"
    try:
        from slim_fg.io_utils import all_or_nothing

        outputs = all_or_nothing() if args.command in ALL_OR_NOTHING else nullcontext()
        with _warnings_one_line(prefix), outputs:
            status = int(args.func(args))
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except ExitStatus as exc:
        return exc.status
    except KeyboardInterrupt:
        _error(prefix, "interrupted", kind="")
        return EXIT_INTERRUPTED
    except SlimError as exc:
        _error(prefix, str(exc))
        return EXIT_BAD_INPUT
    except OSError as exc:  # a path the user named: missing, a folder, read-only, disk full
        _error(prefix, _oserror_message(exc))
        return EXIT_BAD_INPUT
    except (UnicodeDecodeError, EOFError) as exc:  # a reader that did not name its file
        _error(prefix, f"cannot read an input file: {exc}")
        return EXIT_BAD_INPUT
    except MemoryError:
        _error(prefix, "out of memory (internal error: a size limit should have caught this; "
               f"please report it to {REPORT_TO} with the command line)")
        return EXIT_INTERNAL
    except Exception as exc:
        if args.verbose:
            traceback.print_exc(file=sys.stderr)
        where = "" if args.verbose else "; rerun with slim-fg -v for the traceback"
        _error(prefix, f"internal error: {type(exc).__name__}: {exc}; please report it to "
               f"{REPORT_TO} with the command line{where}", kind="")
        return EXIT_INTERNAL


def _error(prefix: str, message: str, kind: str = "error: ") -> None:
    try:
        print(f"{prefix}: {kind}{_one_line(message)}", file=sys.stderr)
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
