"""README.md runs: every fenced ``bash`` and ``python`` block is executed here, or marked.

A block preceded by ``<!-- readme-test: not run: REASON -->`` is skipped (the set-up commands,
the benchmark sweeps). Bash blocks may hold only ``slim-fg`` command lines (comments allowed);
each runs in-process via ``slim_fg.cli.main.main`` and must exit 0 (``search``: 0 or 1). Every
block runs in a scratch folder that links the repository's ``maps``, ``knowledge`` and ``tests``,
so the README's relative paths hold and its outputs land in the scratch folder.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from doc_blocks import LINKED, commands, fenced_blocks, run_command, scratch_repo

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
BLOCKS = fenced_blocks(README)


def test_readme_has_blocks_and_marks_say_why():
    assert sum(lang == "python" for _l, lang, _b, _m in BLOCKS) >= 2
    for line, _lang, _body, mark in BLOCKS:
        if mark:
            assert re.match(r"not run: \S", mark), f"README.md:{line}: a mark must give its reason"


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    return scratch_repo(tmp_path, monkeypatch)


PYTHON = [(line, body) for line, lang, body, mark in BLOCKS if not mark and lang == "python"]
#: Bash lines one by one (they do not depend on each other), so that test workers share them.
BASH = [(line, argv) for line, lang, body, mark in BLOCKS if not mark and lang == "bash"
        for argv in commands(body)]


@pytest.mark.parametrize(("line", "body"), PYTHON, ids=[f"README.md:{b[0]}" for b in PYTHON])
def test_readme_python_block_runs(scratch, line, body):
    exec(compile(body, f"README.md:{line}", "exec"), {"__name__": "__readme__"})


@pytest.mark.parametrize(("line", "argv"), BASH, ids=[" ".join(a[1:3]) for _l, a in BASH])
def test_readme_command_runs(scratch, capsys, line, argv):
    code = run_command(argv, f"README.md:{line}")
    allowed = (0, 1) if argv[1] == "search" else (0,)
    assert code in allowed, f"{shlex.join(argv)}: exit {code}\n{capsys.readouterr().err}"
    # a user running the README's lines in a clone gets their outputs under out/ (ignored by git)
    left = sorted(p.name for p in scratch.iterdir() if p.name not in LINKED)
    assert left in ([], ["out"]), f"README.md:{line}: writes outside out/: {left}"


def test_readme_names_only_files_that_exist():
    text = README.read_text(encoding="utf-8")
    written = set()
    for _l, lang, body, _m in BLOCKS:
        if lang == "bash":
            for argv in commands(body):
                for flag in ("--out", "--json", "--plot", "--gif"):
                    k = argv.index(flag) if flag in argv else -1
                    if 0 <= k < len(argv) - 1:
                        written.add(argv[k + 1])
    names = set(re.findall(r"[\w./-]+\.(?:fg|uai|json|yaml|csv|tsv|gz|pgm|png|gif|md|txt)\b", text))
    missing = sorted(
        n for n in names
        if not (ROOT / n).exists() and n not in written
        and not n.startswith(("/", "OUT/"))  # "tests/data/*/README.md"; a benchmark's outputs
    )
    assert missing == []


#: A comment that prints figures: ``"name": 0.76`` pairs (the values to two decimals).
_FIGURE = re.compile(r'"([^"]+)": (-?\d+\.\d+)')


def _figure_lines(body: str) -> list[tuple[int, str, dict[str, float]]]:
    out = []
    for k, raw in enumerate(body.splitlines()):
        code, _, comment = raw.partition("#")
        figures = {name: float(v) for name, v in _FIGURE.findall(comment)}
        if code.strip() and figures:
            out.append((k, code.strip(), figures))
    return out


FIGURES = [(line, body) for line, body in PYTHON if _figure_lines(body)]


@pytest.mark.parametrize(("line", "body"), FIGURES, ids=[f"README.md:{b[0]}" for b in FIGURES])
def test_readme_printed_figures_hold(scratch, line, body):
    """Each commented figure (``expr  # ...: {"kitchen": 0.76, ...}``) is what ``expr`` gives."""
    lines = body.splitlines()
    namespace: dict[str, object] = {"__name__": "__readme__"}
    done = 0
    for k, code, figures in _figure_lines(body):
        exec(compile("\n".join(lines[done:k]), f"README.md:{line + done}", "exec"), namespace)
        done = k + 1
        value = eval(code, namespace)
        got = {name: round(float(value[name]), 2) for name in figures}
        assert got == figures, f"README.md:{line + k + 1}: {code} gives {got}"


def test_readme_says_how_to_install_and_names_no_missing_paths():
    import tomllib

    text = README.read_text(encoding="utf-8")
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert "pip install slim-fg" not in text  # not on PyPI
    assert "`pip install .`" in text and f"slim_fg-{version}-py3-none-any.whl" in text
    for doc in (README, ROOT / "maps" / "README.md"):  # a user's clone has no ../shared
        assert "../shared" not in doc.read_text(encoding="utf-8"), doc
