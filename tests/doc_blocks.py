"""Code blocks of Markdown pages, for the tests that run them (test_readme.py, test_walkthrough.py).

A fenced ``bash`` or ``python`` block preceded by ``<!-- readme-test: not run: REASON -->`` is
marked (the caller skips it). Bash blocks may hold only ``slim-fg`` command lines (comments and
``\\`` continuations allowed), run in-process by :func:`run_command`. :func:`scratch_repo` makes a
folder that links the repository's ``maps``, ``knowledge`` and ``tests``, so the pages' relative
paths hold and what they write lands in the scratch folder.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from slim_fg.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
LINKED = ("maps", "knowledge", "tests")

_BLOCK = re.compile(
    r"(?:<!--\s*readme-test:\s*(?P<mark>[^>]*?)\s*-->\s*\n)?```(?P<lang>bash|python)\n(?P<body>.*?)```",
    re.S,
)


def fenced_blocks(path: Path) -> list[tuple[int, str, str, str]]:
    """``(line, lang, body, mark)`` per fenced bash/python block; ``line`` is the body's first
    line, 0-based; ``mark`` is the readme-test mark ("" when unmarked)."""
    text = path.read_text(encoding="utf-8")
    out = []
    for m in _BLOCK.finditer(text):
        line = text.count("\n", 0, m.start("body"))
        out.append((line, m.group("lang"), m.group("body"), m.group("mark") or ""))
    return out


def commands(body: str) -> list[list[str]]:
    """The argv of each command line of a bash block (comments dropped, continuations joined)."""
    argvs = []
    for raw in body.replace("\\\n", " ").splitlines():
        argv = shlex.split(raw, comments=True)
        if argv:
            argvs.append(argv)
    return argvs


def run_command(argv: list[str], where: str) -> int:
    """Run one ``slim-fg`` command line in-process and return its exit status."""
    assert argv[0] == "slim-fg", f"{where}: only slim-fg commands run here: {argv}"
    return main(argv[1:])


def scratch_repo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``tmp_path`` with the repository's data folders linked in, made the working directory."""
    for name in LINKED:
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path
